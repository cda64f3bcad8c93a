# The "sim" plugin (libtopspin-sim.so): the simulated ball world as framework nodes.
#   sim/BallWorld         the world as a source: launchers, truth physics, racket contact,
#                         referee; truth states, events, stroke outcomes, flight labels
#   sim/ObservationModel  truth -> what triangulation would output (150 Hz, noise, dropouts, ...)
#   sim/ScriptedRacket    a truth-informed stand-in robot (never for evaluating estimators/policies)
# and, from the vision engineer, the camera nodes (sim/Camera, sim/PixelCamera) when the Embree
# renderer library exists. Every *.cpp of this folder is part of the plugin; exactly one of them
# (sim_plugin.cpp) holds the TOPSPIN_PLUGIN block. See docs/sim.md.
file(GLOB _sim_node_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
if(NOT _sim_node_sources)
  return()
endif()
topspin_add_plugin(sim
  SOURCES ${_sim_node_sources}
  LIBRARIES topspin_sim_lib topspin_messages topspin_domain_params nlohmann_json::nlohmann_json)
target_compile_options(topspin_plugin_sim PRIVATE -Wall -Wextra)
# plugins/vision (which defines topspin_render_lib) is added after plugins/sim, so a plain
# if(TARGET ...) here would never see it: the generator expressions are evaluated once every
# folder has been read.
target_link_libraries(topspin_plugin_sim PRIVATE
  $<$<TARGET_EXISTS:topspin_render_lib>:topspin_render_lib>)
target_compile_definitions(topspin_plugin_sim PRIVATE
  $<$<TARGET_EXISTS:topspin_render_lib>:TOPSPIN_SIM_HAS_RENDER>)
