# topspin_kuka_lib: the KUKA KR C4 interfaces as plain C++ (no framework dependency):
#   - RSI (Robot Sensor Interface, UDP, 4 ms): XML codec, safety guard, real-time client
#   - EKI (EthernetKRL, TCP/UDP): message codec, client, approximate-PTP stroke strategy
#   - a KR C4 controller simulator for both interfaces (library class + topspin-kuka-sim)
# See docs/kuka.md; the robot-side KRL programs and configs live in plugins/robot/krl/.
add_library(topspin_kuka_lib STATIC
  src/xml.cpp
  src/rsi_protocol.cpp
  src/latency_histogram.cpp
  src/net.cpp
  src/realtime.cpp
  src/setpoint_guard.cpp
  src/rsi_client.cpp
  src/ptp_motion.cpp
  src/ptp_program.cpp
  src/eki_motion_model.cpp
  src/joint_follower.cpp
  src/eki_protocol.cpp
  src/kuka_sim.cpp
  src/eki_client.cpp
  src/eki_stroke.cpp
  src/rsi_config.cpp
)
set_target_properties(topspin_kuka_lib PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_include_directories(topspin_kuka_lib
  PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(topspin_kuka_lib PUBLIC topspin_domain Threads::Threads)
# -Wno-restrict: GCC 12 false positive on std::string concatenation (GCC bug 105329).
target_compile_options(topspin_kuka_lib PRIVATE -Wall -Wextra -Wno-restrict)

# The controller simulator as a command-line tool (build's bin/ folder).
add_executable(topspin-kuka-sim tools/topspin_kuka_sim_main.cpp)
target_link_libraries(topspin-kuka-sim PRIVATE topspin_kuka_lib nlohmann_json::nlohmann_json)
target_compile_options(topspin-kuka-sim PRIVATE -Wall -Wextra -Wno-restrict)
set_target_properties(topspin-kuka-sim PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
install(TARGETS topspin-kuka-sim RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/../krl/ DESTINATION ${CMAKE_INSTALL_DATADIR}/topspin/krl)
