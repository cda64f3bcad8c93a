# The spin camera's logo: the ball cropper and the rendered logo set (topspin_logo_lib,
# topspin_logo_dataset_lib), the image processing logo method. See docs/spin.md.
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs)
if(TARGET topspin_logo_dataset_lib)
  file(GLOB _vision_logo_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
  topspin_add_test(vision_logo_test
    SOURCES ${_vision_logo_tests}
    LIBRARIES topspin_logo_dataset_lib opencv_imgcodecs
    LABELS vision_logo)
endif()
