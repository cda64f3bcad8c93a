# The racket rebound model (domain/racket_rebound.h) and the model-based stroke
# (policy/model_stroke.h, node policy/ModelStroke).
topspin_add_test(stroke_model_test
  SOURCES stroke_model_test.cpp
  LIBRARIES topspin_policy_lib
  LABELS policy)
