# Tests of the eval plugin: the plain library (CSV reading, truth from recorded flights,
# metrics, report tables, model calibration, friction bounce), its nodes in graphs, the reduced
# A/B run of graphs/estimators_ab.yaml (needs the sim plugin), and the fuzz regressions of the
# CSV flight reader.
topspin_add_test(eval_lib_test
  SOURCES csv_reader_test.cpp evaluation_test.cpp logo_evaluation_test.cpp fuzz_regression_test.cpp spin_benefit_test.cpp
          ${PROJECT_SOURCE_DIR}/tests/fuzz/fuzz_csv_flight.cpp
  LIBRARIES topspin_eval_lib
  LABELS eval)
topspin_add_test(eval_nodes_test
  SOURCES eval_nodes_test.cpp
  LIBRARIES topspin_core topspin_messages topspin_domain
  LABELS eval real_data)
target_include_directories(eval_nodes_test PRIVATE ${PROJECT_SOURCE_DIR}/plugins/eval/nodes ${PROJECT_SOURCE_DIR}/plugins/sim/nodes)
add_dependencies(eval_nodes_test topspin_plugin_core topspin_plugin_estimation topspin_plugin_eval)
topspin_add_test(eval_ab_test
  SOURCES ab_reduced_test.cpp
  LIBRARIES topspin_core topspin_messages topspin_domain
  LABELS eval sim)
target_include_directories(eval_ab_test PRIVATE ${PROJECT_SOURCE_DIR}/plugins/eval/nodes ${PROJECT_SOURCE_DIR}/plugins/sim/nodes)
add_dependencies(eval_ab_test topspin_plugin_core topspin_plugin_estimation topspin_plugin_eval topspin_plugin_sim)
# The ball model fit to observed flights (Ceres) and the calibrate-ball-model command.
topspin_add_test(eval_ball_model_test
  SOURCES ball_model_fit_test.cpp
  LIBRARIES topspin_eval_lib
  LABELS eval)
find_package(Ceres 2.1 REQUIRED)
topspin_add_test(eval_calibrate_ball_model_test
  SOURCES calibrate_ball_model_test.cpp
  LIBRARIES topspin_eval_lib topspin_core Ceres::ceres
  LABELS eval)
add_dependencies(eval_calibrate_ball_model_test topspin_plugin_core topspin_plugin_estimation topspin_plugin_eval)
