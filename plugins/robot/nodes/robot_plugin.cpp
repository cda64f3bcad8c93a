// The "robot" plugin (libtopspin-robot.so): the robot's motion layer and KUKA interfaces as
// framework nodes (docs/robot.md), and the `topspin otg` command.
//
// Each node registers itself in its own file with TOPSPIN_REGISTER_NODE:
//   robot/MotionPlanner     motion_planner_node.cpp     stroke targets -> joint setpoints
//   robot/KukaRsi           kuka_rsi_node.cpp           RSI client: setpoints -> robot state
//   robot/KukaEki           kuka_eki_node.cpp           EKI client + approximate-PTP strategy
//   robot/KukaSimulator     kuka_simulator_node.cpp     the KR C4 controller simulator
//   robot/MotionExperiment  motion_experiment_node.cpp  the chapter 4.5 experiments
// This file holds the plugin's one TOPSPIN_PLUGIN block: the plugin's own message type and the
// CLI commands `topspin otg` (plugins/robot/lib/include/topspin/robot/otg_command.h) and
// `topspin calibrate-eki` (calibrate_eki_command.cpp).
#include <fstream>
#include <iostream>
#include <sstream>

#include <topspin/command_line.h>
#include <topspin/plugin.h>

#include "robot_nodes.h"
#include "topspin/robot/otg_command.h"

namespace topspin::robot::nodes {
int calibrate_eki_command(const std::vector<std::string>& args, std::ostream& out, std::ostream& err);  // calibrate_eki_command.cpp
}

TOPSPIN_PLUGIN("robot", TOPSPIN_VERSION_STRING) {
  registry.add_message<topspin::robot::nodes::KukaLink>();
  registry.add_command("calibrate-eki",
                       "fit robot/KukaEki's controller model (settings.eki_model) to a recorded EKI run (topspin calibrate-eki --help)",
                       topspin::robot::nodes::calibrate_eki_command);
  registry.add_command(
      "otg", "online trajectory generation cases as JSON lines (stdin or FILE) -> results",
      [](const std::vector<std::string>& args, std::ostream& out, std::ostream& err) -> int {
        CLI::App app{"Online trajectory generation: reads cases as JSON lines from FILE (or stdin) and prints one "
                     "result per case.",
                     "topspin otg"};
        app.footer(std::string(topspin::robot::otg_command_usage()) +
                   "  topspin otg FILE reads the cases from FILE instead of stdin; bad arguments exit with 2.");
        std::string file = "-";
        app.add_option("file", file, "the cases, one JSON object per line ('-': stdin)")
            ->type_name("FILE")
            ->check(CLI::Validator([](std::string& f) { return f == "-" ? std::string() : CLI::ExistingFile(f); },
                                   "", "FILE or -"))
            ->capture_default_str();
        try {
          if (auto done = topspin::parse_command(app, args, out, err)) return *done;
        } catch (const std::invalid_argument& e) {
          err << "topspin otg: " << e.what() << "\n";
          return 2;
        }
        if (file == "-") return topspin::robot::run_otg_command(std::cin, out, err);
        std::ifstream in(file);
        if (!in) {
          err << "topspin otg: cannot open " << file << "\n";
          return 1;
        }
        return topspin::robot::run_otg_command(in, out, err);
      });
}
