# topspin-motion-experiments: runs the chapter 4.5 experiments (graphs/ch45_*.yaml) through the framework and
# prints the Table 4.8 / Table 4.9 / Fig. 4.9 analogues (docs/robot.md). OpenCV renders the plot.
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs)
add_executable(topspin-motion-experiments motion_experiments.cpp)
target_link_libraries(topspin-motion-experiments PRIVATE topspin_core opencv_core opencv_imgproc opencv_imgcodecs)
target_compile_definitions(topspin-motion-experiments PRIVATE TOPSPIN_CH45_GRAPHS="${PROJECT_SOURCE_DIR}/graphs")
target_compile_options(topspin-motion-experiments PRIVATE -Wall -Wextra
  $<$<CXX_COMPILER_ID:GNU,Clang>:-Wno-deprecated-enum-enum-conversion>)
set_target_properties(topspin-motion-experiments PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
add_dependencies(topspin-motion-experiments topspin_plugin_robot topspin_plugin_core)
