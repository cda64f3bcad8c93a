# topspin_robot_lib: the robot's motion layer as plain C++ (no framework dependency):
#   - online trajectory generation (Reflexxes Type IV class: jerk-limited, target velocity,
#     time-synchronised), per axis (otg_axis) and multi-axis (otg), joint and Cartesian space
#   - collision and workspace checks of arm and racket against table, net and floor
#   - the motion-planning core (ready pose -> stroke -> return to ready, every 4 ms)
#   - run_otg_command, the `topspin otg` subcommand as a library call (JSON lines)
#   - the racket frames (message vs tool)
# See docs/otg.md. The robot model (kinematics, limits) is in the domain library, its node
# parameters in topspin/domain_params/robot_model_params.h.
add_library(topspin_robot_lib STATIC
  src/otg_axis.cpp
  src/otg.cpp
  src/collision.cpp
  src/cartesian_otg.cpp
  src/motion_planner.cpp
  src/otg_command.cpp
  src/racket_frames.cpp
)
add_library(topspin::robot_lib ALIAS topspin_robot_lib)
set_target_properties(topspin_robot_lib PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_include_directories(topspin_robot_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(topspin_robot_lib PUBLIC topspin_domain Eigen3::Eigen PRIVATE nlohmann_json::nlohmann_json)
target_compile_options(topspin_robot_lib PRIVATE -Wall -Wextra)
