// The "sim" plugin: the simulated ball world as framework nodes (docs/sim.md).
//
// Each node registers itself in its own file with TOPSPIN_REGISTER_NODE:
//   sim/BallWorld         ball_world_node.cpp
//   sim/ObservationModel  observation_model_node.cpp
//   sim/ScriptedRacket    scripted_racket_node.cpp
// (and the camera nodes of the vision engineer, built when TOPSPIN_SIM_HAS_RENDER is defined).
// This file holds the plugin's one TOPSPIN_PLUGIN block and registers the message types its nodes
// publish (topspin/msg/labels.h, world.h), so recordings that contain them replay without the
// nodes being used.
#include <topspin/messages.h>
#include <topspin/plugin.h>

TOPSPIN_PLUGIN("sim", TOPSPIN_VERSION_STRING) {
  registry.add_message<topspin::msg::SimFlightLabel>();
  registry.add_message<topspin::msg::WorldConfig>();
  registry.add_message<topspin::msg::WorldEvent>();
}
