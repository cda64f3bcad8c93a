# The policy plugin: policy/HeuristicStroke, policy/ModelStroke, policy/LearnedStroke, policy/OneStepWorld and the
# learn-compare / learn-search / learn-train commands.
topspin_add_plugin(policy
  SOURCES policy_plugin.cpp heuristic_stroke_node.cpp model_stroke_node.cpp learned_stroke_node.cpp one_step_world_node.cpp
  LIBRARIES topspin_policy_lib topspin_robot_lib topspin_messages topspin_domain_params)
