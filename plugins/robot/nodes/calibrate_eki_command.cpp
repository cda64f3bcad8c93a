// `topspin calibrate-eki RECORDING.mcap`: fits robot/KukaEki's model of the controller (the
// settings group eki_model, kuka/eki_motion_model.h) to a recorded run, the calibration run for a
// real KR C4: drive the robot over EKI with commands of the kind a rally sends (a drill, or
// graphs/ch45_*_eki.yaml), record it (`topspin run GRAPH --record`), then
//   topspin calibrate-eki runs/<run>/recording.mcap [--node robot] [--cycle 0.004]
// It reads the EKI node's commands (<node>.events, robot.InterfaceEvent, kind EKI command: when it
// sent which joint targets) and the measured axes (<node>.state, topspin.RobotState), replays the
// commands through the model and prints the fitted parameters as a graph fragment
// (settings: {eki_model: {...}}) with the model's error before and after, in degrees.
// Consumes: one MCAP file. Produces: YAML on stdout. Exit 2 on bad arguments or a recording
// without those topics, 1 when the file cannot be read.
#include <cmath>
#include <iostream>
#include <string>
#include <vector>

#include <topspin/command_line.h>
#include <topspin/mcap.h>
#include <topspin/msg/robot.h>

#include "robot_events.h"
#include "robot_nodes.h"
#include "topspin/domain/robot_model.h"
#include "topspin/kuka/eki_motion_model.h"

namespace topspin::robot::nodes {

int calibrate_eki_command(const std::vector<std::string>& args, std::ostream& out, std::ostream& err) {
  CLI::App app{"Fit robot/KukaEki's controller model (settings group eki_model) to a recorded EKI run.", "topspin calibrate-eki"};
  std::string file, node = "robot";
  double cycle = 0.004;
  app.add_option("recording", file, "the run's MCAP file (topspin run GRAPH --record)")->required()->check(CLI::ExistingFile);
  app.add_option("--node", node, "the robot/KukaEki node's name in the recorded graph")->capture_default_str();
  app.add_option("--cycle", cycle, "the controller's interpolation cycle (s)")->check(CLI::Range(0.001, 0.1))->capture_default_str();
  try {
    if (auto done = parse_command(app, args, out, err)) return *done;
  } catch (const std::invalid_argument& e) {
    err << "topspin calibrate-eki: " << e.what() << "\n";
    return 2;
  }
  std::vector<kuka::EkiLoggedCommand> commands;
  std::vector<kuka::EkiLoggedState> states;
  try {
    McapReader reader = McapReader::open(file);
    const std::string events_topic = node + ".events", state_topic = node + ".state";
    if (!reader.find_channel(events_topic) || !reader.find_channel(state_topic)) {
      err << "topspin calibrate-eki: " << file << " has no topics " << events_topic << " and " << state_topic
          << " (record every output of the robot/KukaEki node; --node names it)\n";
      return 2;
    }
    reader.for_each_message([&](const McapMessage& m) {
      const McapChannel& c = reader.channels().at(m.channel_id);
      if (c.topic != events_topic && c.topic != state_topic) return;
      const Packet p = reader.decode(m);
      if (p.holds<InterfaceEvent>()) {
        const InterfaceEvent& e = p.get<InterfaceEvent>();
        if (e.kind != InterfaceEvent::Kind::kEkiCommand) return;
        kuka::EkiLoggedCommand cmd;
        cmd.sent_s = e.time;
        for (std::size_t i = 0; i < e.targets.size(); ++i) {
          const EkiTarget& t = e.targets[i];
          cmd.targets.push_back(kuka::PtpProgramTarget{t.joints, t.approximate, t.velocity_percent / 100.0, t.acceleration_percent / 100.0,
                                                       static_cast<std::uint64_t>(e.seq), i + 1 == e.targets.size()});
        }
        commands.push_back(std::move(cmd));
      } else if (p.holds<msg::RobotState>()) {
        states.push_back(kuka::EkiLoggedState{p.stamp.to_seconds(), p.get<msg::RobotState>().position});
      }
    });
  } catch (const std::exception& e) {
    err << "topspin calibrate-eki: " << e.what() << "\n";
    return 1;
  }
  if (commands.empty() || states.size() < 2) {
    err << "topspin calibrate-eki: " << file << " holds " << commands.size() << " EKI commands and " << states.size()
        << " states; the fit needs commands and states\n";
    return 2;
  }
  kuka::EkiMotionModelOptions start;
  start.cycle_s = cycle;
  start.program.limits = domain::kr6r900sixx_joint_limits();
  const kuka::EkiCalibrationResult r = kuka::calibrate_eki_model(start, commands, states);
  if (!r.message.empty()) {
    err << "topspin calibrate-eki: " << file << ": " << r.message << "\n";
    return 2;
  }
  const double deg = 180.0 / M_PI;
  const kuka::EkiMotionModelOptions& o = r.options;
  const char* follower = o.tracking.model == kuka::FollowerModel::kNone ? "none" : o.tracking.model == kuka::FollowerModel::kFirstOrder ? "first_order" : "second_order";
  out << "# topspin calibrate-eki " << file << ": " << commands.size() << " commands, " << states.size() << " states\n"
      << "# model error (rms / largest joint deviation): before " << r.initial_rms_error_rad * deg << " deg, after "
      << r.rms_error_rad * deg << " / " << r.max_error_rad * deg << " deg\n"
      << "settings:\n  eki_model:\n"
      << "    read_latency: " << o.read_latency_s << "\n"
      << "    approximation_fraction: " << o.program.approximation_fraction << "\n"
      << "    velocity_override: " << o.program.velocity_override << "\n"
      << "    acceleration_override: " << o.program.acceleration_override << "\n"
      << "    delay_cycles: " << o.tracking.delay_cycles << "\n"
      << "    follower: " << follower << "\n"
      << "    natural_frequency: " << o.tracking.natural_frequency_hz << "\n"
      << "    damping: " << o.tracking.damping << "\n";
  return 0;
}

}  // namespace topspin::robot::nodes
