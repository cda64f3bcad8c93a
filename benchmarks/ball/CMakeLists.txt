# Speed targets of the ball physics and estimators: prediction <= 50 us for a 1 s flight
# at 1 ms RK4 steps, EKF and polynomial update <= 10 us, LM <= 1 ms with 30 observations, spin
# fit <= 100 us.
topspin_add_benchmark(ball_bench
  SOURCES ball_bench.cpp
  LIBRARIES topspin_estimation_lib)
target_include_directories(ball_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests/ball)
