# The "robot" plugin (libtopspin-robot.so): the robot's nodes on the framework.
#   robot/MotionPlanner     stroke targets -> joint setpoints every cycle (plugins/robot/lib)
#   robot/KukaRsi           the RSI client (plugins/robot/kuka)
#   robot/KukaEki           the EKI client + approximate-PTP strategy
#   robot/KukaSimulator     the KR C4 controller simulator (RSI/EKI over loopback; real or virtual time)
#   robot/MotionExperiment  the chapter 4.5 experiments
# and the `topspin otg` command. Every *.cpp of this folder is part of the plugin; exactly one of
# them (robot_plugin.cpp) holds the TOPSPIN_PLUGIN block. See docs/robot.md.
# tools/: topspin-motion-experiments, the runner of the chapter 4.5 experiments (graphs/ch45_*.yaml).
file(GLOB _robot_node_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
if(NOT _robot_node_sources OR NOT TARGET topspin_robot_lib OR NOT TARGET topspin_kuka_lib)
  return()
endif()
topspin_add_plugin(robot
  SOURCES ${_robot_node_sources}
  LIBRARIES topspin_robot_lib topspin_kuka_lib topspin_messages topspin_domain_params)
target_compile_options(topspin_plugin_robot PRIVATE -Wall -Wextra -Wno-restrict)

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/tools/CMakeLists.txt)
  add_subdirectory(tools)
endif()
