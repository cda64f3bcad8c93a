# Tests of the policy plugin (plugins/policy): action parameterisation, the paper's one-step
# simulation, the heuristic stroke, the policy file format (and its fuzz corpus), the learners
# (autodiff agreement, save/load, refusals, a bounded learning run), the online learner's
# threading, the nodes in graphs, and the learn-* commands.
set(_policy_tests
  action_test
  simulation_test
  heuristic_test
  policy_file_test
  learner_test
  online_learner_test
  commands_test
  drill_curves_test
)
foreach(_t IN LISTS _policy_tests)
  topspin_add_test(policy_${_t}
    SOURCES ${_t}.cpp
    LIBRARIES topspin_policy_lib
    LABELS policy)
endforeach()

topspin_add_test(policy_fuzz_replay_test
  SOURCES fuzz_replay_test.cpp ${PROJECT_SOURCE_DIR}/tests/fuzz/fuzz_policy_file.cpp
  LIBRARIES topspin_policy_lib
  LABELS policy)

# The nodes, loaded from the built plugin and run in graphs.
topspin_add_test(policy_nodes_test
  SOURCES nodes_test.cpp
  LIBRARIES topspin_policy_lib topspin_robot_lib topspin_core topspin_messages
  LABELS policy)
add_dependencies(policy_nodes_test topspin_plugin_policy topspin_plugin_core)
