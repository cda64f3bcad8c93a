# Tests of the ball physics (domain library) and of topspin_estimation_lib.
topspin_add_test(ball_physics_test
  SOURCES ball_physics_test.cpp ball_bounce_test.cpp ball_prediction_test.cpp
  LIBRARIES topspin_domain
  LABELS ball)
topspin_add_test(ball_estimation_test
  SOURCES estimators_test.cpp spin_fit_test.cpp outlier_filter_test.cpp flight_segmenter_test.cpp
          flight_tracker_test.cpp robustness_test.cpp logo_spin_fit_test.cpp
  LIBRARIES topspin_estimation_lib
  LABELS ball)
topspin_add_test(ball_real_data_test
  SOURCES bounce_real_data_test.cpp real_flights_test.cpp
  LIBRARIES topspin_estimation_lib
  LABELS ball real_data)
topspin_add_test(ball_fuzz_regression_test
  SOURCES fuzz_regression_test.cpp ${PROJECT_SOURCE_DIR}/tests/fuzz/fuzz_ball_estimators.cpp
  LIBRARIES topspin_estimation_lib
  LABELS ball fuzz_regression)
