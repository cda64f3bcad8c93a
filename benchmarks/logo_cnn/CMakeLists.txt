# Speed of the logo CNN's inference (per crop, batch 1 and 5, torch on 1 and 2 threads) against
# the paper's ResNet-18 width as the baseline, in the same run. Needs libtorch.
if(NOT TARGET topspin_logo_cnn_lib)
  return()
endif()
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc)
topspin_add_benchmark(logo_cnn_bench
  SOURCES logo_cnn_bench.cpp
  LIBRARIES topspin_logo_cnn_lib opencv_imgproc)
