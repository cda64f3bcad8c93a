# Tests of the estimation plugin's OutlierFilter against the observation model's failure case:
# the player's hand or racket detected next to the ball in the first frames after a human stroke
# in a rally (no time gap: the filter is in its forward phase when the stroke happens), and the
# EKF start-up when such a detection still reaches the first observation of a flight.
topspin_add_test(estimation_outliers_test
  SOURCES hand_outliers_test.cpp ekf_start_test.cpp
  LIBRARIES topspin_estimation_lib
  LABELS estimation)
target_include_directories(estimation_outliers_test PRIVATE ${PROJECT_SOURCE_DIR}/tests/ball)
