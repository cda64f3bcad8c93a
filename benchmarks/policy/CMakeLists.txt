# Speed of the stroke policies (topspin_policy_lib): a suggestion (APRG with post-optimisation,
# PRG, DDPG), the update between strokes, and the one-step simulation. Targets:
# inference <= 1 ms per suggestion, an update between strokes <= 100 ms. Also the pieces of a
# drill suggestion (model base, the reach check of the robot library).
topspin_add_benchmark(policy_bench
  SOURCES policy_bench.cpp
  LIBRARIES topspin_policy_lib topspin_robot_lib)
