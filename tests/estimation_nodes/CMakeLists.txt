# Node tests of the estimation plugin: YAML graphs through parse_graph_text + validate_graph +
# run_graph with the built plugins (core, estimation, eval).
topspin_add_test(estimation_nodes_test
  SOURCES estimator_nodes_test.cpp bad_input_test.cpp spin_fusion_test.cpp table_settings_test.cpp
  LIBRARIES topspin_core topspin_messages topspin_domain
  LABELS estimation)
add_dependencies(estimation_nodes_test topspin_plugin_core topspin_plugin_estimation topspin_plugin_eval)
