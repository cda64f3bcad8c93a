# The spin camera's logo nodes in real graph runs against the build's plugins: vision/BallCropper
# on rendered overhead-camera frames, vision/LogoDetector, vision/CropWriter and
# vision/CropFolderSource (round trip, bad files), and the crop folder format's fuzz entry
# (tests/fuzz/fuzz_crop_folder.cpp) over its corpus and regressions. See docs/spin.md.
if(NOT TARGET topspin_plugin_vision OR NOT TARGET topspin_logo_dataset_lib)
  return()
endif()
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs)
topspin_add_test(vision_logo_nodes_test
  SOURCES logo_nodes_test.cpp crop_folder_test.cpp crop_folder_fuzz_entry.cpp
          ${PROJECT_SOURCE_DIR}/plugins/vision/nodes/crop_folder_format.cpp
  LIBRARIES topspin_core topspin_messages topspin_logo_dataset_lib opencv_imgcodecs
  LABELS vision_logo)
target_include_directories(vision_logo_nodes_test PRIVATE ${PROJECT_SOURCE_DIR}/plugins/vision/nodes)
add_dependencies(vision_logo_nodes_test topspin_plugin_vision topspin_plugin_core)
