# The logo CNN (plugins/vision/logo_cnn): loss, pose representations, augmentation, training on
# rendered crops, the model file, batched inference, and the vision/LogoCnn node in graphs.
# Skipped where libtorch (topspin_logo_cnn_lib) or the rendered logo set is not built.
if(NOT TARGET topspin_logo_cnn_commands_lib)
  return()
endif()
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs)
topspin_add_test(vision_logo_cnn_test
  SOURCES logo_cnn_test.cpp
  LIBRARIES topspin_logo_cnn_commands_lib opencv_imgcodecs nlohmann_json::nlohmann_json
  LABELS vision_logo)
# The model file tests write foreign and damaged archives with libtorch itself.
topspin_add_test(vision_logo_cnn_model_file_test
  SOURCES model_file_test.cpp
  LIBRARIES topspin_logo_cnn_commands_lib opencv_imgcodecs topspin_torch
  LABELS vision_logo)
target_compile_options(vision_logo_cnn_model_file_test PRIVATE
  $<$<CXX_COMPILER_ID:GNU,Clang>:-Wno-deprecated-enum-enum-conversion>)
if(TARGET topspin_plugin_vision AND TARGET topspin_plugin_core)
  topspin_add_test(vision_logo_cnn_node_test
    SOURCES logo_cnn_node_test.cpp
    LIBRARIES topspin_core topspin_messages topspin_logo_cnn_commands_lib opencv_imgcodecs
    LABELS vision_logo)
  target_include_directories(vision_logo_cnn_node_test PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  add_dependencies(vision_logo_cnn_node_test topspin_plugin_vision topspin_plugin_core)
endif()
