# Cost of the model-based stroke (policy/model_stroke.h): one suggestion (scan + Gauss-Newton over
# predicted returns), one predicted return, and the heuristic rule as the baseline in the same run.
topspin_add_benchmark(stroke_model_bench
  SOURCES stroke_model_bench.cpp
  LIBRARIES topspin_policy_lib)
