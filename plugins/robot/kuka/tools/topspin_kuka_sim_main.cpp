// topspin-kuka-sim: a KR C4 controller simulator on real sockets, for the RSI interface (UDP,
// 4 ms) or the EKI interface (our KRL program's behaviour over TCP or UDP). See
// plugins/robot/kuka/include/topspin/kuka/kuka_sim.h and docs/kuka.md. Prints a JSON summary
// (cycles, late replies, every violation with cycle, joint, value and limit) at the end.
//
//   topspin-kuka-sim --interface rsi --rsi-client 127.0.0.1:59152 --duration 10
//   topspin-kuka-sim --interface eki --eki-bind 127.0.0.1:54600 --summary-json run.json
#include <algorithm>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "topspin/domain/robot_model.h"
#include "topspin/kuka/kuka_sim.h"
#include "topspin/kuka/realtime.h"
#include "topspin/kuka/rsi_config.h"

using namespace topspin::kuka;

namespace {

volatile std::sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

const char* kUsage = R"(usage: topspin-kuka-sim [options]
A KR C4 controller simulator for KUKA RSI and EKI over real sockets.

  --interface rsi|eki            interface to simulate (default rsi)
  --duration S                   run time in seconds; 0 runs until SIGINT/SIGTERM (default 0)
  --summary-json FILE            write the JSON summary to FILE ('-' = stdout, the default)
  --start-pose A1,..,A6          start pose in degrees (default 0,-90,90,0,45,0)
  --cycle S                      interpolation cycle (default 0.004)
 RSI
  --rsi-client HOST:PORT         where the RSI client listens (default 127.0.0.1:59152)
  --rsi-local HOST:PORT          the controller's socket (default 127.0.0.1:0)
  --rsi-ethernet-config FILE     take SENTYPE, the correction element and the client address
                                 from an RSI Ethernet config (e.g. plugins/robot/krl/TopspinRsiEthernet.xml)
  --rsi-context FILE             take Timeout, Precision, AXISCORR and AXISCORRMON from an RSI
                                 context (e.g. plugins/robot/krl/TopspinRsi.rsi.xml)
  --correction-mode absolute|relative   as RSI_ON(#ABSOLUTE|#RELATIVE) (default absolute)
  --timeout N                    ETHERNET Timeout: late replies before RSI stops (default 100)
  --timeout-counting cumulative|consecutive   (default cumulative)
  --axiscorrmon DEG              AXISCORRMON MaxA1..A6 for all axes (default 150)
 RSI, a controller unlike ours (the parameters of robot/KukaSimulator, same names)
%MODES% EKI
  --eki-bind HOST:PORT           EKI server address (default 127.0.0.1:54600)
  --eki-transport tcp|udp        (default tcp)
  --eki-state-period S           robot state message period (default 0.012)
  --eki-read-latency S           delay before the KRL program sees a command (default 0.008)
 Limits and tracking
  --velocity-scale F             monitored velocity limits = F x KR6 R900 sixx limits (default 1)
  --acceleration-scale F         monitored acceleration limits = F x defaults (default 1)
  --delay-cycles N               command-to-axis delay in cycles (default 2)
  --lag none|first:TAU|second:HZ,ZETA   axis follower (default second:15,0.85)
  --keep-running                 record violations but do not stop the robot
  --priority N                   SCHED_FIFO priority of the controller thread (default 0)
  --help
)";

[[noreturn]] void die(const std::string& message) {
  std::cerr << "topspin-kuka-sim: " << message << "\n(see --help)\n";
  std::exit(2);
}

double to_double(const std::string& s, const std::string& what) {
  try {
    std::size_t used = 0;
    const double v = std::stod(s, &used);
    if (used != s.size() || !std::isfinite(v)) throw std::invalid_argument(s);
    return v;
  } catch (const std::exception&) {
    die(what + ": '" + s + "' is not a number");
  }
}

long to_int(const std::string& s, const std::string& what) {
  const double v = to_double(s, what);
  if (v != std::floor(v)) die(what + ": '" + s + "' is not an integer");
  return static_cast<long>(v);
}

void host_port(const std::string& s, const std::string& what, std::string& host, std::uint16_t& port) {
  const std::size_t colon = s.rfind(':');
  if (colon == std::string::npos) die(what + ": expected HOST:PORT, got '" + s + "'");
  host = s.substr(0, colon);
  const long p = to_int(s.substr(colon + 1), what);
  if (p < 0 || p > 65535) die(what + ": port out of range");
  port = static_cast<std::uint16_t>(p);
}

std::vector<double> list(const std::string& s, std::size_t n, const std::string& what) {
  std::vector<double> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) out.push_back(to_double(item, what));
  if (out.size() != n) die(what + ": expected " + std::to_string(n) + " comma-separated values");
  return out;
}

nlohmann::json joints_deg(const JointVector& q) {
  nlohmann::json a = nlohmann::json::array();
  for (int i = 0; i < 6; ++i) a.push_back(q[i] * kDegPerRad);
  return a;
}

const char* status_name(SimStatus s) {
  switch (s) {
    case SimStatus::kIdle: return "idle";
    case SimStatus::kRunning: return "running";
    case SimStatus::kStopped: return "stopped";
    case SimStatus::kFinished: return "finished";
  }
  return "unknown";
}

// The mode flags, from the one declaration they share with robot/KukaSimulator.
std::string flag_of(const std::string& name) {
  std::string f = "--" + name;
  std::replace(f.begin(), f.end(), '_', '-');
  return f;
}

std::string usage() {
  std::string modes;
  for (const SimModeParam& m : sim_mode_params()) {
    std::string left = "  " + flag_of(m.name) + " " +
                       (m.kind == SimModeParam::Kind::kChoice ? std::string("MODE") : m.unit.empty() ? std::string("N") : std::string("S"));
    if (left.size() < 33) left.resize(33, ' ');
    modes += left + m.doc + " (default " + m.default_value + ")\n";
  }
  std::string u = kUsage;
  u.replace(u.find("%MODES%"), 7, modes);
  return u;
}

}  // namespace

int main(int argc, char** argv) {
  KrC4SimulatorOptions o;
  o.model = std::make_shared<const topspin::domain::RobotModel>(topspin::domain::kr6r900sixx_default_options());
  std::string summary_path = "-";
  std::string ethernet_config, context_file;
  bool mode_given = false;
  double velocity_scale = 1, acceleration_scale = 1;
  std::vector<std::string> args(argv + 1, argv + argc);
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= args.size()) die(a + " needs a value");
      return args[++i];
    };
    if (a == "--help" || a == "-h") {
      std::cout << usage();
      return 0;
    } else if (a == "--interface") {
      const std::string v = value();
      if (v == "rsi") o.interface = SimInterface::kRsi;
      else if (v == "eki") o.interface = SimInterface::kEki;
      else die("--interface must be rsi or eki");
    } else if (a == "--duration") {
      o.duration_s = to_double(value(), a);
      if (o.duration_s < 0) die("--duration must be >= 0");
    } else if (a == "--summary-json") {
      summary_path = value();
    } else if (a == "--start-pose") {
      const auto v = list(value(), 6, a);
      for (int k = 0; k < 6; ++k) o.start_pose[k] = v[static_cast<std::size_t>(k)] * kRadPerDeg;
    } else if (a == "--cycle") {
      o.cycle_s = to_double(value(), a);
    } else if (a == "--rsi-client") {
      host_port(value(), a, o.rsi.client_address, o.rsi.client_port);
    } else if (a == "--rsi-local") {
      host_port(value(), a, o.rsi.local_address, o.rsi.local_port);
    } else if (a == "--rsi-ethernet-config") {
      ethernet_config = value();
    } else if (a == "--rsi-context") {
      context_file = value();
    } else if (a == "--correction-mode") {
      const std::string v = value();
      if (v == "absolute") o.rsi.protocol.correction_mode = CorrectionMode::kAbsolute;
      else if (v == "relative") o.rsi.protocol.correction_mode = CorrectionMode::kRelative;
      else die("--correction-mode must be absolute or relative");
      mode_given = true;
    } else if (a == "--timeout") {
      o.rsi.timeout_packets = static_cast<int>(to_int(value(), a));
    } else if (a == "--timeout-counting") {
      const std::string v = value();
      if (v == "cumulative") o.rsi.timeout_counting = TimeoutCounting::kCumulative;
      else if (v == "consecutive") o.rsi.timeout_counting = TimeoutCounting::kConsecutive;
      else die("--timeout-counting must be cumulative or consecutive");
    } else if (a == "--axiscorrmon") {
      const double v = to_double(value(), a);
      o.rsi.axiscorrmon_max_deg.fill(v);
    } else if (a == "--eki-bind") {
      host_port(value(), a, o.eki.bind_address, o.eki.port);
    } else if (a == "--eki-transport") {
      const std::string v = value();
      if (v == "tcp") o.eki.transport = EkiTransport::kTcp;
      else if (v == "udp") o.eki.transport = EkiTransport::kUdp;
      else die("--eki-transport must be tcp or udp");
    } else if (a == "--eki-state-period") {
      o.eki.state_period_s = to_double(value(), a);
    } else if (a == "--eki-read-latency") {
      o.eki.read_latency_s = to_double(value(), a);
    } else if (a == "--velocity-scale") {
      velocity_scale = to_double(value(), a);
    } else if (a == "--acceleration-scale") {
      acceleration_scale = to_double(value(), a);
    } else if (a == "--delay-cycles") {
      o.tracking.delay_cycles = static_cast<int>(to_int(value(), a));
    } else if (a == "--lag") {
      const std::string v = value();
      if (v == "none") {
        o.tracking.model = FollowerModel::kNone;
      } else if (v.rfind("first:", 0) == 0) {
        o.tracking.model = FollowerModel::kFirstOrder;
        o.tracking.time_constant_s = to_double(v.substr(6), a);
      } else if (v.rfind("second:", 0) == 0) {
        o.tracking.model = FollowerModel::kSecondOrder;
        const auto p = list(v.substr(7), 2, a);
        o.tracking.natural_frequency_hz = p[0];
        o.tracking.damping = p[1];
      } else {
        die("--lag must be none, first:TAU or second:HZ,ZETA");
      }
    } else if (a == "--keep-running") {
      o.stop_on_violation = false;
    } else if (a == "--priority") {
      o.realtime_priority = static_cast<int>(to_int(value(), a));
    } else {
      const std::vector<SimModeParam>& modes = sim_mode_params();
      auto m = std::find_if(modes.begin(), modes.end(), [&](const SimModeParam& p) { return flag_of(p.name) == a; });
      if (m == modes.end()) die("unknown option '" + a + "'");
      try {
        set_sim_mode_param(o, m->name, value());
      } catch (const std::invalid_argument& e) {
        die(a + ": " + e.what());
      }
    }
  }
  if (!(velocity_scale > 0) || !(acceleration_scale > 0)) die("limit scales must be > 0");
  o.limits.velocity_max *= velocity_scale;
  o.limits.acceleration_max *= acceleration_scale;

  try {
    if (!ethernet_config.empty()) {
      RsiEthernetConfig cfg;
      RsiConfigResult r = parse_rsi_ethernet_config(read_text_file(ethernet_config), cfg);
      if (!r.ok) die(ethernet_config + ": " + r.message);
      RsiProtocolOptions p = o.rsi.protocol;
      r = protocol_options_from(cfg, p.correction_mode, p);
      if (!r.ok) die(ethernet_config + ": " + r.message);
      o.rsi.protocol = p;
      o.rsi.client_address = cfg.ip_number;
      o.rsi.client_port = cfg.port;
    }
    if (!context_file.empty()) {
      RsiContextConfig ctx;
      RsiConfigResult r = parse_rsi_context(read_text_file(context_file), ctx);
      if (!r.ok) die(context_file + ": " + r.message);
      o.rsi.timeout_packets = ctx.timeout_packets;
      if (ctx.precision > 0) o.rsi.protocol.precision = ctx.precision;
      if (ctx.has_axiscorr) {
        o.rsi.axiscorr_lower_deg = ctx.axiscorr_lower_deg;
        o.rsi.axiscorr_upper_deg = ctx.axiscorr_upper_deg;
      }
      if (ctx.has_axiscorrmon) o.rsi.axiscorrmon_max_deg = ctx.axiscorrmon_max_deg;
    }
    (void)mode_given;
    o.validate();
  } catch (const std::exception& e) {
    die(e.what());
  }

  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  KrC4Simulator sim(o);
  try {
    sim.start();
  } catch (const std::exception& e) {
    std::cerr << "topspin-kuka-sim: " << e.what() << "\n";
    return 1;
  }
  if (o.interface == SimInterface::kRsi) {
    std::cerr << "topspin-kuka-sim: RSI controller on port " << sim.rsi_port() << ", sending to " << o.rsi.client_address << ":"
              << o.rsi.client_port << "\n";
  } else {
    std::cerr << "topspin-kuka-sim: EKI server (" << (o.eki.transport == EkiTransport::kTcp ? "TCP" : "UDP") << ") on "
              << o.eki.bind_address << ":" << sim.eki_port() << "\n";
  }
  while (!g_stop && !sim.wait(0.05)) {
  }
  sim.stop();
  const SimReport rep = sim.report();

  nlohmann::json j;
  j["interface"] = o.interface == SimInterface::kRsi ? "rsi" : "eki";
  j["status"] = status_name(rep.status);
  j["error"] = rep.error;
  j["cycles"] = rep.cycles;
  j["cycle_s"] = o.cycle_s;
  if (o.interface == SimInterface::kRsi) {
    j["rsi"] = {{"datagrams_sent", rep.datagrams_sent},     {"replies_on_time", rep.replies_on_time},
                {"late_replies", rep.late_replies},         {"stale_replies", rep.stale_replies},
                {"malformed_replies", rep.malformed_replies}, {"last_reply_error", rep.last_reply_error},
                {"clamped_corrections", rep.clamped_corrections}, {"controller_overruns", rep.controller_overruns},
                {"timeout_packets", o.rsi.timeout_packets},       {"aspos", to_string(o.rsi.aspos)},
                {"period_s", o.period_s > 0 ? o.period_s : o.cycle_s}, {"period_jitter_s", o.period_jitter_s}};
  } else {
    j["eki"] = {{"messages", rep.eki_messages},         {"bad_messages", rep.eki_bad_messages},
                {"skipped_messages", rep.eki_skipped_messages}, {"motions", rep.eki_motions},
                {"blends", rep.eki_blends},             {"states_sent", rep.eki_states_sent},
                {"last_seq", rep.eki_last_seq},         {"done_seq", rep.eki_done_seq},
                {"last_error", rep.last_eki_error}};
  }
  nlohmann::json v = nlohmann::json::array();
  for (const Violation& x : rep.violations) {
    v.push_back({{"cycle", x.cycle}, {"time_s", x.time_s}, {"kind", to_string(x.kind)}, {"joint", x.joint >= 0 ? nlohmann::json("A" + std::to_string(x.joint + 1)) : nlohmann::json(nullptr)},
                 {"value", x.value}, {"limit", x.limit}, {"message", x.message}});
  }
  j["violations"] = v;
  j["max_velocity_ratio"] = rep.max_velocity_ratio;
  j["max_acceleration_ratio"] = rep.max_acceleration_ratio;
  j["final_commanded_deg"] = joints_deg(rep.final_commanded);
  j["final_actual_deg"] = joints_deg(rep.final_actual);
  const std::string text = j.dump(2) + "\n";
  if (summary_path == "-") {
    std::cout << text;
  } else {
    std::ofstream f(summary_path);
    if (!f) {
      std::cerr << "topspin-kuka-sim: cannot write '" << summary_path << "'\n" << text;
      return 1;
    }
    f << text;
  }
  return rep.violations.empty() ? 0 : 3;
}
