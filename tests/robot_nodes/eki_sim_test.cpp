// robot/KukaEki with robot/KukaSimulator over loopback TCP (and UDP): reaching targets with exact
// PTP (blocks), passing a hitting point with the approximate-PTP strategy, refusals, determinism
// in virtual time, and a short real-time run.
#include <cmath>

#include "robot_nodes_test_util.h"

namespace topspin::robot::test {
namespace {

std::string script_node(const Json& script) { return "  source: {type: test/TargetScript, params: {script: '" + script.dump() + "'}}\n"; }

RunResult run_eki(const std::string& clock, double duration, const std::string& source, std::vector<std::string> overrides = {},
                  const std::string& extra_nodes = "", const std::string& extra_edges = "") {
  std::vector<std::string> o = port_overrides("robot/KukaEki");
  o.insert(o.end(), overrides.begin(), overrides.end());
  RunResult r = bench().run_text(chain_yaml(clock, duration, source, "robot/KukaEki", extra_nodes, extra_edges), o);
  EXPECT_TRUE(r.ok) << r.failed_node << ": " << r.error;
  EXPECT_EQ(num(r.summary, "controller", "violations"), 0) << r.summary["controller"].dump();
  EXPECT_EQ(num(r.summary, "controller", "eki_bad_messages"), 0);
  EXPECT_EQ(num(r.summary, "robot", "bad_messages"), 0);
  EXPECT_TRUE(r.summary["robot"]["connected"].get<bool>());
  return r;
}

double closest(const Eigen::Vector3d& target, double t0, double t1, double* when = nullptr, Eigen::Vector3d* velocity = nullptr) {
  double best = 1e9;
  for (const Delivery* d : from("probe", "controller.state")) {
    const double t = d->stamp.to_seconds();
    if (t < t0 || t > t1) continue;
    const double e = (d->as<msg::RobotState>().racket.position - target).norm();
    if (e < best) {
      best = e;
      if (when) *when = t;
      if (velocity) *velocity = d->as<msg::RobotState>().racket.linear_velocity;
    }
  }
  return best;
}

TEST(EkiNode, ReachesBlockTargetsWithExactPtp) {
  // The chapter 4.5 move experiment's driver: zero-velocity targets, execution time to 3 mm/1 deg.
  const std::string source =
      "  source: {type: robot/MotionExperiment, params: {experiment: move, target: [0.10, 0.25, 0.35], trials: 2, hit_lead: 0.25, "
      "start_delay: 0.5, stop_when_done: true}}\n";
  const std::string edge = "  - {from: controller.state, to: source.robot_state, delay: 0.0001}\n  - {from: source.events, to: probe.in}\n";
  const RunResult r = run_eki("virtual", 8.0, source, {"nodes.robot.params.return_delay=1.0"}, "", edge);
  EXPECT_EQ(num(r.summary, "source", "completed"), 2);
  EXPECT_EQ(num(r.summary, "source", "failures"), 0);
  const double t = num(r.summary, "source", "exec_time_ms_mean");
  EXPECT_GT(t, 200);
  EXPECT_LT(t, 600);
  EXPECT_EQ(num(r.summary, "robot", "strokes"), 2);
  // The ready pose on connect and the return after the first trial; the run ends when the second
  // trial reaches its target, before that trial's return (return_delay 1 s) is due.
  EXPECT_EQ(num(r.summary, "robot", "returns"), 2);
  EXPECT_EQ(num(r.summary, "robot", "commands_sent"), 4);
  EXPECT_EQ(r.stop_reason.find("all trials done") != std::string::npos, true) << r.stop_reason;
}

const Json kStrokeScript = Json::array({{{"t", 1.0}, {"hit", 1.6}, {"p", {0.12, -0.25, 0.32}}, {"v", {1.0, 0, 0}}, {"flight", 1}},
                                        {{"t", 1.22}, {"hit", 1.6}, {"p", {0.11, -0.28, 0.31}}, {"v", {1.0, 0, 0}}, {"flight", 1}},
                                        {{"t", 1.32}, {"hit", 1.6}, {"p", {0.10, -0.30, 0.30}}, {"v", {1.0, 0, 0}}, {"flight", 1}}});

TEST(EkiNode, ModelStrokePassesTheHittingPointWithTheWantedVelocity) {
  const Eigen::Vector3d target(0.10, -0.30, 0.30);
  // The final hitting point known from the first target on (the heuristic test below moves it).
  const RunResult r = run_eki("virtual", 3.0,
                              script_node(Json::array({{{"t", 1.0}, {"hit", 1.6}, {"p", {0.10, -0.30, 0.30}}, {"v", {1.0, 0, 0}}, {"flight", 1}},
                                                       {{"t", 1.22}, {"hit", 1.6}, {"p", {0.10, -0.30, 0.30}}, {"v", {1.0, 0, 0}}, {"flight", 1}}})));
  // 380 ms before the hit the preparation pose; the strike when the controller model says that
  // any later would pass after the hitting time.
  EXPECT_EQ(num(r.summary, "robot", "guesses"), 1);
  EXPECT_EQ(num(r.summary, "robot", "strokes"), 1);
  EXPECT_EQ(num(r.summary, "robot", "model_strokes"), 1);
  // The model replays the simulated controller exactly (up to the wire's rounding).
  EXPECT_GT(num(r.summary, "robot", "model_checks"), 100);
  EXPECT_LT(num(r.summary, "robot", "model_error_max_deg"), 1e-4);
  EXPECT_EQ(num(r.summary, "robot", "model_resyncs"), 0);
  double when = 0;
  Eigen::Vector3d v;
  const double d = closest(target, 1.2, 2.2, &when, &v);
  // 380 ms from the ready pose are too short for the full 1 m/s here (docs/robot.md); what the
  // model predicted when it sent the strike is what the controller did.
  EXPECT_LT(d, 0.03);
  EXPECT_NEAR(when, 1.6, 0.03);
  EXPECT_GT(v.x(), 0.5);
  const auto cmds = events<InterfaceEvent>("probe", "robot.events", InterfaceEvent::Kind::kEkiCommand);
  ASSERT_GE(cmds.size(), 3u);
  const InterfaceEvent& stroke = cmds[cmds.size() - 1].command == InterfaceEvent::EkiCommand::kStroke ? cmds.back() : cmds[cmds.size() - 2];
  EXPECT_EQ(stroke.command, InterfaceEvent::EkiCommand::kStroke);
  EXPECT_EQ(stroke.stroke_source, InterfaceEvent::StrokeSource::kModel);
  ASSERT_TRUE(stroke.predicted_position_error.has_value());
  EXPECT_NEAR(*stroke.predicted_position_error, d, 0.003);
  ASSERT_EQ(stroke.targets.size(), 1u);
  EXPECT_FALSE(stroke.targets[0].approximate);
  EXPECT_LT(stroke.targets[0].velocity_percent, 100.0);  // the strike's own PTP velocity
}

TEST(EkiNode, StrokePassesTheHittingPointWithApproximatePtp) {
  const Eigen::Vector3d target(0.10, -0.30, 0.30);
  const RunResult r = run_eki("virtual", 3.0, script_node(kStrokeScript), {"nodes.robot.params.stroke=heuristic"});
  // 600 ms before the hit the strategy waits; 380 ms before it sends the first guess; 280 ms
  // before, the two-pose stroke.
  EXPECT_EQ(num(r.summary, "robot", "guesses"), 1);
  EXPECT_EQ(num(r.summary, "robot", "corrections"), 0);
  EXPECT_EQ(num(r.summary, "robot", "strokes"), 1);
  Eigen::Vector3d v;
  const double d = closest(target, 1.2, 2.2, nullptr, &v);
  // The first pose is blended at half of its motion, so the racket cuts the corner before it
  // heads for the second pose: it passes some centimetres from the point (5.0 cm here; the
  // dissertation reports that the heuristic does not control the stroke accurately).
  EXPECT_LT(d, 0.06);
  EXPECT_GT(v.x(), 0.1);  // moving toward the opponent when it passes
  const auto cmds = events<InterfaceEvent>("probe", "robot.events", InterfaceEvent::Kind::kEkiCommand);
  ASSERT_GE(cmds.size(), 3u);  // ready on connect, the guess, the stroke (and the return)
  EXPECT_EQ(cmds[0].command, InterfaceEvent::EkiCommand::kReadyPose);
  EXPECT_EQ(cmds[1].command, InterfaceEvent::EkiCommand::kFirstGuess);
  EXPECT_EQ(cmds[2].command, InterfaceEvent::EkiCommand::kStroke);
  EXPECT_EQ(cmds[2].flight, 1);
  EXPECT_NEAR(cmds[2].hitting_time, 1.6, 1e-9);
  EXPECT_GT(cmds[2].seq, cmds[1].seq);
  ASSERT_EQ(cmds[2].targets.size(), 2u);
  EXPECT_TRUE(cmds[2].targets[0].approximate);
  EXPECT_FALSE(cmds[2].targets[1].approximate);
}

TEST(EkiNode, UnsafeTargetsAreRefusedWithTheReason) {
  const RunResult r = run_eki("virtual", 2.0,
                              script_node(Json::array({{{"t", 1.0}, {"hit", 1.2}, {"p", {0.3, 0.1, -0.05}}, {"v", {1.0, 0, 0}}, {"flight", 1}},
                                                       {{"t", 1.2}, {"hit", 1.4}, {"p", {2.0, 0.0, 0.3}}, {"v", {1.0, 0, 0}}, {"flight", 2}},
                                                       {{"t", 1.3}, {"hit", 1.5}, {"p", {0.1, 0.0, 0.3}}, {"nan", true}, {"flight", 3}}})));
  const auto refused = events<InterfaceEvent>("probe", "robot.events", InterfaceEvent::Kind::kTargetRefused);
  ASSERT_EQ(refused.size(), 3u);
  EXPECT_EQ(refused[0].eki_refusal, InterfaceEvent::EkiRefusal::kInvalidTarget) << refused[0].message;
  EXPECT_EQ(refused[0].stroke_refusal, kuka::StrokeRefusal::kInsideTable) << refused[0].message;
  EXPECT_EQ(refused[1].eki_refusal, InterfaceEvent::EkiRefusal::kUnreachable) << refused[1].message;
  EXPECT_EQ(refused[2].eki_refusal, InterfaceEvent::EkiRefusal::kInvalidTarget) << refused[2].message;
  EXPECT_EQ(refused[2].stroke_refusal, kuka::StrokeRefusal::kNotFinite) << refused[2].message;
  for (int i = 0; i < 3; ++i) EXPECT_EQ(refused[i].flight, i + 1);
  EXPECT_EQ(num(r.summary, "robot", "strokes"), 0);
  // Only the ready pose was ever sent; the robot stood.
  EXPECT_EQ(num(r.summary, "robot", "commands_sent"), 1);
  for (const Delivery* d : from("probe", "controller.state"))
    ASSERT_LT((d->as<msg::RobotState>().position - ready_q()).cwiseAbs().maxCoeff(), 1e-6);  // the wire's decimals
}

TEST(EkiNode, VirtualTimeIsDeterministic) {
  const std::string source = "  source: {type: robot/StrokeSweep, params: {start_time: 0.5, period: 1.0, lead: 0.55, strokes: 3}}\n";
  auto once = [&] {
    run_eki("virtual", 4.0, source);
    std::vector<std::pair<std::int64_t, domain::JointVector>> s;
    for (const Delivery* d : from("probe", "robot.state")) s.emplace_back(d->stamp.ns, d->as<msg::RobotState>().position);
    std::vector<std::pair<std::int64_t, domain::JointVector>> c;
    for (const Delivery* d : from("probe", "controller.state")) c.emplace_back(d->stamp.ns, d->as<msg::RobotState>().position);
    return std::make_pair(s, c);
  };
  const auto a = once();
  const auto b = once();
  ASSERT_EQ(a.first.size(), b.first.size());
  ASSERT_GT(a.first.size(), 300u);  // a state message every 12 ms
  for (std::size_t i = 0; i < a.first.size(); ++i) {
    ASSERT_EQ(a.first[i].first, b.first[i].first);
    ASSERT_TRUE((a.first[i].second.array() == b.first[i].second.array()).all()) << i;
  }
  ASSERT_EQ(a.second.size(), b.second.size());
  for (std::size_t i = 0; i < a.second.size(); ++i) ASSERT_TRUE((a.second[i].second.array() == b.second[i].second.array()).all()) << i;
}

TEST(EkiNode, UdpTransport) {
  const std::string source = "  source: {type: robot/StrokeSweep, params: {start_time: 0.5, period: 1.0, lead: 0.55, strokes: 2}}\n";
  std::vector<std::string> o = {"nodes.robot.params.transport=udp", "nodes.robot.params.robot_port=" + std::to_string(free_port(false))};
  RunResult r = bench().run_text(chain_yaml("virtual", 3.0, source, "robot/KukaEki"), o);
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_EQ(num(r.summary, "controller", "violations"), 0);
  EXPECT_EQ(num(r.summary, "robot", "strokes"), 2);
  EXPECT_GT(num(r.summary, "robot", "states_received"), 200);
}

TEST(EkiNode, RealTimeReachesABlockTarget) {
  const Eigen::Vector3d target(0.10, 0.25, 0.35);
  const RunResult r = run_eki("realtime", 2.0, script_node(Json::array({{{"t", 0.5}, {"hit", 0.7}, {"p", {0.10, 0.25, 0.35}}, {"flight", 1}}})),
                              {"nodes.robot.params.return_delay=5"});
  EXPECT_EQ(num(r.summary, "robot", "strokes"), 1);
  EXPECT_LT(closest(target, 0.5, 2.0), 0.003);
}

}  // namespace
}  // namespace topspin::robot::test
