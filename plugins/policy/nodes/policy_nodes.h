// Registration functions of the policy plugin's nodes (one translation unit each).
#pragma once

#include <topspin/plugin.h>

namespace topspin::policy {

void register_heuristic_stroke(PluginRegistry& registry);
void register_model_stroke(PluginRegistry& registry);
void register_learned_stroke(PluginRegistry& registry);
void register_one_step_world(PluginRegistry& registry);

}  // namespace topspin::policy
