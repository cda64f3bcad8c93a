# Fuzz target of the spin camera's crop folders: the file parsing and decoding of
# vision/CropFolderSource (plugins/vision/nodes/crop_folder_format.cpp, compiled straight into the
# fuzzer: it needs no framework). Seed corpus: corpus/fuzz_crop_folder/; findings go to
# regressions/fuzz_crop_folder/, replayed by vision_logo_nodes_test (FuzzCropFolder.*) in the
# normal build.
#   build-fuzz/fuzz/fuzz_crop_folder -max_total_time=60 tests/fuzz/corpus/fuzz_crop_folder
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs)
topspin_add_fuzzer(fuzz_crop_folder
  SOURCES ${PROJECT_SOURCE_DIR}/tests/fuzz/fuzz_crop_folder.cpp
          ${PROJECT_SOURCE_DIR}/tests/vision_logo_nodes/crop_folder_fuzz_entry.cpp
          ${PROJECT_SOURCE_DIR}/plugins/vision/nodes/crop_folder_format.cpp
  INCLUDES ${PROJECT_SOURCE_DIR}/plugins/vision/nodes ${PROJECT_SOURCE_DIR}/tests/vision_logo_nodes
  LIBRARIES opencv_core opencv_imgproc opencv_imgcodecs Eigen3::Eigen)
target_compile_options(fuzz_crop_folder PRIVATE -Wno-deprecated-enum-enum-conversion)
