# The "eval" plugin (libtopspin-eval.so): eval/PredictionEvaluator and eval/CsvFlightSource on
# topspin_eval_lib. Every *.cpp of this folder is part of the plugin; exactly one
# (eval_plugin.cpp) holds the TOPSPIN_PLUGIN block. The evaluator reads the simulator's
# per-flight truth message sim.FlightLabel, whose definition it includes from plugins/sim/nodes
# (header only: message types are matched by name at run time, no sim code is linked).
file(GLOB _eval_node_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
topspin_add_plugin(eval
  SOURCES ${_eval_node_sources}
  LIBRARIES topspin_eval_lib topspin_messages topspin_domain_params)
target_include_directories(topspin_plugin_eval PRIVATE ${PROJECT_SOURCE_DIR}/plugins/sim/nodes)
target_compile_options(topspin_plugin_eval PRIVATE -Wall -Wextra)
