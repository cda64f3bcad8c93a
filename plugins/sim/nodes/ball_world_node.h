// What the sim plugin's nodes share about sim/BallWorld (ball_world_node.cpp).
#pragma once

#include "topspin/node.h"

namespace topspin::sim::nodes {

// The node type's contract (ports and parameters). The world's configuration reaches other
// nodes as a topspin.WorldConfig on its `config` port (sim/ScriptedRacket reads it).
NodeSpec ball_world_spec();

}  // namespace topspin::sim::nodes
