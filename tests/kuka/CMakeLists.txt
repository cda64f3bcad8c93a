# Tests of the KUKA interfaces (plugins/robot/kuka): codecs, safety guard, RSI client and EKI
# client against the KR C4 simulator over real loopback sockets.
topspin_add_test(kuka_protocol_test
  SOURCES xml_test.cpp rsi_protocol_test.cpp krl_config_test.cpp fuzz_regression_test.cpp kuka_fuzz_entry.cpp
  LIBRARIES topspin_kuka_lib
  LABELS kuka)
topspin_add_test(kuka_rsi_session_test
  SOURCES rsi_session_test.cpp
  LIBRARIES topspin_kuka_lib
  LABELS kuka)
topspin_add_test(kuka_rsi_client_test
  SOURCES rsi_client_test.cpp
  LIBRARIES topspin_kuka_lib
  LABELS kuka)
topspin_add_test(kuka_motion_models_test
  SOURCES motion_models_test.cpp
  LIBRARIES topspin_kuka_lib
  LABELS kuka)
topspin_add_test(kuka_eki_test
  SOURCES eki_test.cpp
  LIBRARIES topspin_kuka_lib
  LABELS kuka)
topspin_add_test(kuka_eki_model_test
  SOURCES eki_model_test.cpp
  LIBRARIES topspin_kuka_lib
  LABELS kuka)
topspin_add_test(kuka_sim_tool_test
  SOURCES sim_tool_test.cpp
  LIBRARIES topspin_kuka_lib nlohmann_json::nlohmann_json
  LABELS kuka)
add_dependencies(kuka_sim_tool_test topspin-kuka-sim)
# 20 s bounded soak in the suite; TOPSPIN_LONG_TESTS=1 runs the 10-minute soak.
topspin_add_test(kuka_rsi_soak_test
  SOURCES rsi_soak_test.cpp
  LIBRARIES topspin_kuka_lib
  LABELS kuka soak
  TIMEOUT 1200)
