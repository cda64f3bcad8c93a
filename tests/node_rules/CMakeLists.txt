# The rules of the shipped node types (NodeSpec::rule): validation refuses a graph that breaks one,
# naming the node and the parameters, against the build's plugins. A node type whose plugin file is
# missing is skipped, saying so.
topspin_add_test(node_rules_test
  SOURCES node_rules_test.cpp
  LIBRARIES topspin_core
  LABELS framework)
foreach(_p core sim policy estimation eval robot vision)
  if(TARGET topspin_plugin_${_p})
    add_dependencies(node_rules_test topspin_plugin_${_p})
  endif()
endforeach()
