// The "policy" plugin: stroke policies (heuristic and learned), the one-step world node and the
// learn-* commands. Each node registers itself (TOPSPIN_REGISTER_NODE in its own file); this
// file adds the commands. See docs/learning.md.
#include <topspin/plugin.h>

#include "topspin/policy/commands.h"
#include "topspin/policy/drill_curves.h"

TOPSPIN_PLUGIN("policy", "0.1.0") {
  registry.add_command("learn-compare",
                       "train APRG, PRG, DDPG and TD3 on the same seeds over the one-step simulation; comparison table",
                       &topspin::policy::learn_compare_command);
  registry.add_command("learn-search",
                       "random hyperparameter search of a stroke learner (5 seeds per configuration), results table",
                       &topspin::policy::learn_search_command);
  registry.add_command("learn-train", "train a stroke learner over the one-step simulation and save the policy file",
                       &topspin::policy::learn_train_command);
  registry.add_command("learn-curves",
                       "learning curves (CSV, PNG) and the Table I analogue of drill outcome files",
                       &topspin::policy::learn_curves_command);
}
