// The world's closed loop in graphs: sim/BallWorld + sim/ScriptedRacket (graphs/
// sim_scripted_rally.yaml and variants). Rallies go on (length, return rate, error to target),
// the stop condition, the X-play goals, determinism, the flight labels against the scripted
// racket's own prediction, the causality rule (lag, horizon) and the racket interpolation and
// extrapolation errors at 4 ms robot cycles.
#include <algorithm>
#include <cmath>
#include <iostream>
#include <numbers>

#include "sim_nodes_test_util.h"
#include "topspin/sim/racket.h"

namespace topspin::sim::test {
namespace {

const std::string kRally = repo_graph("sim_scripted_rally.yaml");

Json probe_everything() {
  return Json::parse(R"({
    "nodes": {"probe": {"type": "test/Probe"}},
    "edges": [
      {"from": "world.outcomes", "to": "probe.in"},
      {"from": "world.labels", "to": "probe.in"},
      {"from": "world.events", "to": "probe.in"},
      {"from": "world.truth", "to": "probe.in"},
      {"from": "robot.plans", "to": "probe.in"}
    ]})");
}

std::vector<std::string> with_tmp(std::vector<std::string> o, const std::string& name) {
  o.push_back("nodes.outcomes.params.file=" + (bench().temp_dir(name) / "outcomes.csv").string());
  return o;
}

void print(const char* what, const Json& w) {
  std::cout << what << ": strokes " << w["strokes"] << " hits " << w["hits"] << " returns " << w["returns"]
            << " return_rate " << w["return_rate"] << " error mean/median mm " << w["error_to_target_mean_mm"] << " / "
            << w["error_to_target_median_mm"] << " longest_rally " << w["longest_rally"] << " rallies " << w["rallies"]
            << " max_lag_ms " << w["max_lag_ms"] << "\n";
}

TEST(ScriptedRally, IPlayRalliesGoOnWithTopspinAndBackspinMixed) {
  const RunResult r = bench().run_file_with(kRally, with_tmp({"settings.duration=30"}, "iplay"), probe_everything());
  ASSERT_TRUE(r.ok) << r.error;
  const Json& w = r.summary["world"];
  print("i_play 30 s", w);
  for (const char* key : {"strokes", "hits", "returns", "hit_rate", "return_rate", "error_to_target_mean_mm",
                          "error_to_target_median_mm", "longest_rally"}) {
    ASSERT_TRUE(w.contains(key)) << key;
  }
  EXPECT_GE(w["strokes"].get<int>(), 15);  // a stroke every ~1.4 s
  EXPECT_GE(w["return_rate"].get<double>(), 0.9);
  EXPECT_GE(w["longest_rally"].get<int>(), 10);
  EXPECT_LT(w["error_to_target_median_mm"].get<double>(), 30.0);  // it knows the truth
  EXPECT_EQ(w["racket_rejected_nonfinite"], 0);
  EXPECT_EQ(w["racket_rejected_out_of_order"], 0);
  EXPECT_EQ(w["racket_timeout_ticks"], 0);
  // The scripted racket got the world's configuration and planned every stroke.
  EXPECT_TRUE(r.summary["robot"]["world_config"].get<bool>());
  EXPECT_GE(r.summary["robot"]["planned_strokes"].get<int>(), w["strokes"].get<int>());
  // The camera latency (12 ms) hides the world's lag behind the robot (one 4 ms cycle + 1 ms).
  EXPECT_LE(w["max_lag_ms"].get<double>(), 6.0 + 1e-6);
  EXPECT_EQ(r.summary["observe"]["late_publications"], 0);

  // One outcome per stroke; the rally length counts the returns.
  const auto outcomes = from("probe", "world.outcomes");
  ASSERT_EQ(static_cast<int>(outcomes.size()), w["strokes"].get<int>());
  int top = 0, back = 0, max_len = 0;
  double top_wy = 0, back_wy = 0;
  for (const Delivery* d : outcomes) {
    const auto& o = d->as<msg::StrokeOutcome>();
    max_len = std::max(max_len, o.rally_length);
    if (!o.returned) continue;
    EXPECT_TRUE(o.hit);
    // The referee's verdict in typed fields: the result, the landing, the ball after the hit.
    EXPECT_EQ(o.result, msg::StrokeOutcome::Result::kReturned);
    EXPECT_TRUE(o.landed);
    ASSERT_TRUE(o.velocity_after.has_value());
    EXPECT_GT(o.velocity_after->x(), 1.0);  // back toward the opponent
    ASSERT_TRUE(o.reward.has_value());
    EXPECT_NEAR(*o.reward, -o.error_to_target - 0.1 * o.height_halfway, 1e-9);  // reward_alpha 0.1
    EXPECT_TRUE(o.face == "red" || o.face == "black") << o.face;
    EXPECT_GE(o.index_in_rally, 1);
    EXPECT_GE(o.rally, 1);
    EXPECT_GT(o.landing_point.x(), 1.37);
    EXPECT_EQ(o.target, Eigen::Vector2d(2.4, 0.0));
    EXPECT_NEAR(o.error_to_target, (o.landing_point - o.target).norm(), 1e-12);
    EXPECT_GT(o.height_halfway, 0.05);
    // The spin at the hit, after the bounce: topspin stays topspin (w_y < 0 for a ball flying
    // toward -x); the table's friction turns backspin toward rolling (w_y = v_x / r < 0), so a
    // backspin ball arrives with much less topspin than a topspin ball, or still some backspin.
    const std::string& incoming = o.incoming;
    if (incoming.ends_with(":topspin")) {
      ++top;
      top_wy += o.ball_state_at_hit(7);
      EXPECT_LT(o.ball_state_at_hit(7), 0.0) << incoming;
    } else if (incoming.ends_with(":backspin")) {
      ++back;
      back_wy += o.ball_state_at_hit(7);
    }
    EXPECT_NEAR(o.ball_state_at_hit(0), 0.1, 0.05);  // hit near the hitting plane
  }
  EXPECT_EQ(max_len, w["longest_rally"].get<int>());
  ASSERT_GE(top, 3);
  ASSERT_GE(back, 3);
  std::cout << "w_y at the hit: topspin strokes " << top_wy / top << " rad/s, backspin strokes " << back_wy / back
            << " rad/s\n";
  EXPECT_GT(back_wy / back, top_wy / top + 50.0);
  // The CSV sink got them too.
  const std::string csv = read_file(bench().temp_dir_path("iplay") / "outcomes.csv");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), static_cast<long>(outcomes.size()) + 1);
}

TEST(ScriptedRally, LabelsAgreeWithTheScriptedRacketsOwnPrediction) {
  const RunResult r = bench().run_file_with(kRally, with_tmp({"settings.duration=15"}, "labels"), probe_everything());
  ASSERT_TRUE(r.ok) << r.error;
  std::map<std::int64_t, const msg::SimFlightLabel*> labels;
  for (const Delivery* d : from("probe", "world.labels"))
    labels[d->as<msg::SimFlightLabel>().flight] = &d->as<msg::SimFlightLabel>();
  int compared = 0, counterfactual = 0;
  for (const Delivery* d : from("probe", "robot.plans")) {
    const msg::RacketPlan& p = d->as<msg::RacketPlan>();
    const auto it = labels.find(p.flight);
    if (it == labels.end()) continue;  // still in flight at the end
    const msg::SimFlightLabel& l = *it->second;
    ASSERT_TRUE(l.reaches_plane);
    EXPECT_TRUE(l.toward_robot);
    EXPECT_TRUE(l.plane_after_bounce);
    counterfactual += l.plane_counterfactual;
    // Two integrations of the same truth physics from different start times and grids.
    EXPECT_LT((l.plane_position - p.ball_position).norm(), 1e-3);
    EXPECT_LT((l.plane_velocity - p.ball_velocity).norm(), 0.01);
    EXPECT_NEAR(l.plane_time.to_seconds(), p.t_hit, 2e-4);
    ++compared;
  }
  EXPECT_GE(compared, 8);
  EXPECT_EQ(counterfactual, r.summary["world"]["counterfactual_plane_labels"].get<int>());
  std::cout << compared << " plane labels compared, " << counterfactual << " computed without the racket\n";
  // The robot's own flights are labelled as such.
  int robot = 0;
  for (const auto& [id, l] : labels) {
    if (l->kind != "robot") continue;
    ++robot;
    EXPECT_FALSE(l->toward_robot);
    EXPECT_FALSE(l->reaches_plane);
    EXPECT_TRUE(l->label == "robot:red" || l->label == "robot:black");
  }
  EXPECT_GE(robot, 8);
}

TEST(ScriptedRally, ARacketInFrontOfThePlaneGivesCounterfactualPlaneLabels) {
  // The racket meets the ball at x = 0.3 m, before it reaches the labels' plane x = 0.1 m: the
  // labels then give where the ball would have crossed x = 0.1 without the racket. The same
  // machine balls without a racket cross it for real: the two must agree.
  const std::vector<std::string> machine = {"nodes.world.params.source=ball_machine",
                                            "nodes.world.params.machine_setting=topspin_medium",
                                            "nodes.world.params.balls=4"};
  auto o = machine;
  o.push_back("nodes.robot.params.hitting_plane_x=0.3");
  const RunResult with_racket = bench().run_file_with(kRally, with_tmp(o, "cf_racket"), probe_everything());
  ASSERT_TRUE(with_racket.ok) << with_racket.error;
  std::vector<msg::SimFlightLabel> cf;
  for (const Delivery* d : from("probe", "world.labels"))
    if (d->as<msg::SimFlightLabel>().kind == "ball_machine") cf.push_back(d->as<msg::SimFlightLabel>());
  EXPECT_EQ(with_racket.summary["world"]["hits"], 4);
  EXPECT_EQ(with_racket.summary["world"]["counterfactual_plane_labels"], 4);

  auto o2 = machine;
  o2.push_back("edges.racket_loop=~");
  const RunResult without = bench().run_file_with(kRally, with_tmp(o2, "cf_none"), probe_everything());
  ASSERT_TRUE(without.ok) << without.error;
  EXPECT_EQ(without.summary["world"]["hits"], 0);
  std::vector<msg::SimFlightLabel> real;
  for (const Delivery* d : from("probe", "world.labels")) real.push_back(d->as<msg::SimFlightLabel>());
  ASSERT_EQ(cf.size(), 4u);
  ASSERT_EQ(real.size(), 4u);
  for (std::size_t i = 0; i < 4; ++i) {
    ASSERT_TRUE(cf[i].reaches_plane);
    EXPECT_TRUE(cf[i].plane_counterfactual);
    EXPECT_FALSE(real[i].plane_counterfactual);
    EXPECT_EQ(cf[i].end, "racket_hit");
    EXPECT_TRUE(cf[i].plane_after_bounce);
    // Same launch state (the machine's draws do not depend on the robot), launched at another
    // slot: compare relative to the launch.
    EXPECT_LT((cf[i].start_velocity - real[i].start_velocity).norm(), 1e-12);
    EXPECT_LT((cf[i].plane_position - real[i].plane_position).norm(), 1e-4) << i;
    EXPECT_LT((cf[i].plane_velocity - real[i].plane_velocity).norm(), 1e-3) << i;
    EXPECT_NEAR((cf[i].plane_time - cf[i].start_time).to_seconds(), (real[i].plane_time - real[i].start_time).to_seconds(),
                1e-5);
  }
}

TEST(ScriptedRally, StrokeCountStopsTheRun) {
  const RunResult r = bench().run_file_with(kRally, with_tmp({"nodes.world.params.strokes=5"}, "stop"), probe_everything());
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_NE(r.stop_reason.find("5 strokes"), std::string::npos) << r.stop_reason;
  EXPECT_EQ(r.summary["world"]["strokes"], 5);
  EXPECT_LT(r.stats.end_time_seconds, 20.0);
  EXPECT_EQ(from("probe", "world.outcomes").size(), 5u);
}

TEST(ScriptedRally, SameSeedSameRallyBitForBit) {
  auto capture = [](const std::string& name) {
    const RunResult r = bench().run_file_with(kRally, with_tmp({"settings.duration=8"}, name), probe_everything());
    EXPECT_TRUE(r.ok) << r.error;
    std::vector<std::pair<std::int64_t, Eigen::Vector3d>> out;
    for (const Delivery* d : from("probe", "world.truth")) out.emplace_back(d->stamp.ns, d->as<msg::BallState>().velocity);
    for (const Delivery* d : from("probe", "world.outcomes"))
      out.emplace_back(d->stamp.ns, Eigen::Vector3d(d->as<msg::StrokeOutcome>().landing_point.x(),
                                                    d->as<msg::StrokeOutcome>().landing_point.y(), 0.0));
    return out;
  };
  const auto a = capture("det_a");
  const auto b = capture("det_b");
  ASSERT_GT(a.size(), 5000u);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(a[i].first, b[i].first) << i;
    ASSERT_EQ(a[i].second, b[i].second) << i;
  }
}

// The worst distance between the scripted racket's predicted ball at the hit and the world's
// label of that flight's plane crossing, over the flights both have.
double worst_plan_error(int* compared) {
  std::map<std::int64_t, Eigen::Vector3d> plane;
  for (const Delivery* d : from("probe", "world.labels")) {
    const auto& l = d->as<msg::SimFlightLabel>();
    if (l.reaches_plane) plane[l.flight] = l.plane_position;
  }
  double worst = 0;
  *compared = 0;
  for (const Delivery* d : from("probe", "robot.plans")) {
    const msg::RacketPlan& p = d->as<msg::RacketPlan>();
    const auto it = plane.find(p.flight);
    if (it == plane.end()) continue;
    worst = std::max(worst, (it->second - p.ball_position).norm());
    ++*compared;
  }
  return worst;
}

TEST(ScriptedRally, TheWorldsPhysicsReachTheScriptedRacketThroughItsConfig) {
  // Physics far from the defaults: weaker gravity, linear lift, a livelier table.
  const std::vector<std::string> physics = {"settings.duration=12", "nodes.world.params.gravity=9.0",
                                            "nodes.world.params.lift_model=linear",
                                            "nodes.world.params.table_restitution=0.97",
                                            "nodes.world.params.table_friction=0.35"};
  const RunResult r = bench().run_file_with(kRally, with_tmp(physics, "physics"), probe_everything());
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_TRUE(r.summary["robot"]["world_config"].get<bool>());
  int compared = 0;
  const double with_config = worst_plan_error(&compared);
  EXPECT_GE(compared, 5);
  EXPECT_LT(with_config, 1e-3);  // the same physics: two integrations agree to below a millimetre
  // Without the config edge the racket predicts with its default physics, and misses the flight.
  auto no_config = physics;
  no_config.push_back("edges.config_to_robot=~");
  const RunResult d = bench().run_file_with(kRally, with_tmp(no_config, "no_config"), probe_everything());
  ASSERT_TRUE(d.ok) << d.error;
  EXPECT_FALSE(d.summary["robot"]["world_config"].get<bool>());
  const double without = worst_plan_error(&compared);
  EXPECT_GE(compared, 1);
  EXPECT_GT(without, 0.01);
  std::cout << "plan vs label at the plane: " << 1e3 * with_config << " mm with the config, " << 1e3 * without
            << " mm without\n";
}

TEST(ScriptedRally, XPlayGoalsAlternate) {
  const RunResult r = bench().run_file_with(kRally, with_tmp({"settings.duration=15", "nodes.world.params.drill=x_play"}, "xplay"),
                                    probe_everything());
  ASSERT_TRUE(r.ok) << r.error;
  print("x_play 15 s", r.summary["world"]);
  EXPECT_GE(r.summary["world"]["return_rate"].get<double>(), 0.8);
  int checked = 0;
  for (const Delivery* d : from("probe", "world.outcomes")) {
    const auto& o = d->as<msg::StrokeOutcome>();
    const int k = static_cast<int>(o.index_in_rally);
    EXPECT_EQ(o.target, Eigen::Vector2d(2.2, k % 2 == 1 ? -0.3 : 0.3)) << k;
    if (o.returned) {
      EXPECT_LT(o.error_to_target, 0.05);
      ++checked;
    }
  }
  EXPECT_GE(checked, 5);
}

TEST(ScriptedRally, BallMachineTopspinAndBackspinWithTheScriptedRacket) {
  for (const std::string setting : {"topspin_high", "backspin_high"}) {
    const RunResult r = bench().run_file_with(kRally,
                                      with_tmp({"nodes.world.params.source=ball_machine",
                                                "nodes.world.params.machine_setting=" + setting,
                                                "nodes.world.params.balls=5"},
                                               "machine_" + setting),
                                      probe_everything());
    ASSERT_TRUE(r.ok) << r.error;
    print(setting.c_str(), r.summary["world"]);
    EXPECT_EQ(r.summary["world"]["strokes"], 5);
    EXPECT_GE(r.summary["world"]["returns"].get<int>(), 4);
    EXPECT_EQ(r.summary["world"]["longest_rally"], 1);  // a machine does not play back
    // The racket is closed against topspin and opened against backspin.
    double pitch = 0;
    int n = 0;
    for (const Delivery* d : from("probe", "robot.plans")) {
      pitch += std::asin(d->as<msg::RacketPlan>().normal.z());
      ++n;
    }
    ASSERT_GT(n, 0);
    if (setting == "topspin_high") EXPECT_LT(pitch / n, 0.0);
    else EXPECT_GT(pitch / n, 0.0);
  }
}

TEST(ScriptedRally, RacketHorizonTradesLagForExtrapolation) {
  // Horizon 0: the world waits for the racket (lag up to one 4 ms cycle + the 1 ms edge delay +
  // its 1 ms tick); 4 ms: it runs ahead on the extrapolated racket and lags by the edge delay.
  double lag[2] = {0, 0};
  double rate[2] = {0, 0};
  const double horizons[2] = {0.0, 0.004};
  for (int i = 0; i < 2; ++i) {
    const RunResult r = bench().run_file_with(
        kRally, with_tmp({"settings.duration=20", "nodes.world.params.racket_horizon=" + std::to_string(horizons[i])},
                         "horizon" + std::to_string(i)),
        probe_everything());
    ASSERT_TRUE(r.ok) << r.error;
    lag[i] = r.summary["world"]["max_lag_ms"];
    rate[i] = r.summary["world"]["return_rate"];
    print(i == 0 ? "horizon 0" : "horizon 4 ms", r.summary["world"]);
  }
  EXPECT_LE(lag[0], 6.0 + 1e-6);
  EXPECT_GE(lag[0], 3.0);
  EXPECT_LE(lag[1], 2.0 + 1e-6);
  EXPECT_GE(rate[0], 0.9);
  EXPECT_GE(rate[1], 0.9);
}

// Wraps each racket pose into a topspin.RobotState (what a robot driver publishes).
class PoseToRobotState final : public Node {
 public:
  static NodeSpec spec() {
    return NodeSpec("test/PoseToRobotState", "RacketPose -> RobotState")
        .add_input(PortSpec{"in", std::string(msg::RacketPose::kTypeName), ""})
        .add_output(PortSpec{"out", std::string(msg::RobotState::kTypeName), ""});
  }
  void configure(NodeContext& ctx) override {
    ctx.on_packet("in", [&ctx, this](const Packet& p) {
      msg::RobotState s;
      s.racket = p.get<msg::RacketPose>();
      s.cycle = ++cycle_;
      s.status = "test";
      ctx.publish_packet("out", make_packet(p.stamp, s));
    });
  }

 private:
  std::int64_t cycle_ = 0;
};

TEST(ScriptedRally, TheRobotStateInputWorksLikeTheRacketInput) {
  static const bool added = [] {
    registry().add<PoseToRobotState>();
    return true;
  }();
  (void)added;
  const Json fragment = Json::parse(R"({
    "nodes": {"driver": {"type": "test/PoseToRobotState"}},
    "edges": [{"from": "robot.racket", "to": "driver.in"},
              {"from": "driver.out", "to": "world.robot_state", "delay": 0.001}]})");
  // Replace the direct racket edge by the robot-state path.
  const RunResult r = bench().run_file_with(kRally, with_tmp({"settings.duration=15", "edges.racket_loop=~"}, "robot_state"), fragment);
  ASSERT_TRUE(r.ok) << r.error;
  const RunResult direct = bench().run_file_with(kRally, with_tmp({"settings.duration=15"}, "racket_direct"), Json::object());
  ASSERT_TRUE(direct.ok) << direct.error;
  EXPECT_EQ(r.summary["world"]["strokes"], direct.summary["world"]["strokes"]);
  EXPECT_EQ(r.summary["world"]["returns"], direct.summary["world"]["returns"]);
  EXPECT_EQ(r.summary["world"]["error_to_target_mean_mm"], direct.summary["world"]["error_to_target_mean_mm"]);
  EXPECT_GE(r.summary["world"]["returns"].get<int>(), 8);
  // Both inputs at once would be two robots: refused by validation, naming the node.
  try {
    (void)bench().run_file_with(kRally, with_tmp({"settings.duration=1"}, "both"), fragment);
    ADD_FAILURE() << "a world with both robot_state and racket connected must not validate";
  } catch (const std::exception& e) {
    const std::string error = e.what();
    EXPECT_NE(error.find("node 'world' (sim/BallWorld)"), std::string::npos) << error;
    EXPECT_NE(error.find("either robot_state or racket"), std::string::npos) << error;
  }
}

// What the causality rule costs at 4 ms robot cycles, on a racket that moves like a stroke
// (x(t) = A sin(2 pi f t), A = 0.3 m, f = 1.5 Hz: up to 2.8 m/s and 26.6 m/s^2).
TEST(RacketCausality, InterpolationIsExactExtrapolationCostsHalfATSquared) {
  const double A = 0.3, w = 2 * std::numbers::pi * 1.5, period = 0.004;
  auto truth = [&](double t) {
    RacketState s;
    s.t = t;
    s.position = Eigen::Vector3d(A * std::sin(w * t), 0.0, 0.1);
    s.velocity = Eigen::Vector3d(A * w * std::cos(w * t), 0.0, 0.0);
    return s;
  };
  RacketTrackOptions o;
  o.max_extrapolation = 1.001 * period;
  double interp_p = 0, interp_v = 0, extra_p = 0, extra_v = 0;
  RacketTrack track(o);
  for (int k = 0; k <= 250; ++k) {
    ASSERT_EQ(track.push(truth(k * period)), RacketTrack::PushStatus::kAccepted);
    // Extrapolation from the newest state over the next cycle (what horizon = 4 ms allows).
    for (int j = 1; j <= 8; ++j) {
      const double t = k * period + j * period / 8;
      const RacketState e = *track.at(t);
      extra_p = std::max(extra_p, (e.position - truth(t).position).norm());
      extra_v = std::max(extra_v, (e.velocity - truth(t).velocity).norm());
    }
    // Interpolation inside the previous cycle (horizon 0).
    if (k == 0) continue;
    for (int j = 1; j < 8; ++j) {
      const double t = (k - 1) * period + j * period / 8;
      const RacketState e = *track.at(t);
      interp_p = std::max(interp_p, (e.position - truth(t).position).norm());
      interp_v = std::max(interp_v, (e.velocity - truth(t).velocity).norm());
    }
  }
  const double a_max = A * w * w;
  std::cout << "4 ms racket states: interpolation error " << interp_p * 1e6 << " um, " << interp_v * 1e3
            << " mm/s; extrapolation over one cycle " << extra_p * 1e3 << " mm, " << extra_v << " m/s (a_max " << a_max
            << " m/s^2)\n";
  EXPECT_LT(interp_p, 1e-6);
  EXPECT_LT(interp_v, 2e-3);
  EXPECT_NEAR(extra_p, 0.5 * a_max * period * period, 0.05 * 0.5 * a_max * period * period);
  EXPECT_NEAR(extra_v, a_max * period, 0.05 * a_max * period);
}

}  // namespace
}  // namespace topspin::sim::test
