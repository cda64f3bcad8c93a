// The policy plugin's nodes in graphs (plugin loaded from the build): policy/LearnedStroke
// learning online against policy/OneStepWorld in virtual time (deterministic), saving and
// frozen reloading, refusal of corrupt and mismatched policies, late misses of reachable strokes
// not learned when asked, refused strokes learned as failures, background training in real
// time, and policy/HeuristicStroke.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "../framework/csv_test_util.h"
#include "topspin/domain/ball_flight_model.h"
#include "topspin/graph.h"
#include "topspin/plugin_loader.h"
#include "topspin/policy/policy_file.h"
#include "topspin/robot/motion_planner.h"
#include "topspin/robot/racket_frames.h"
#include "topspin/runtime.h"

using namespace topspin;
namespace fs = std::filesystem;

namespace {

PluginSet& plugins() {
  static PluginSet* set = [] {
    auto* s = new PluginSet();
    s->load_file(std::string(TOPSPIN_TEST_PLUGIN_DIR) + "/libtopspin-core.so");
    s->load_file(std::string(TOPSPIN_TEST_PLUGIN_DIR) + "/libtopspin-policy.so");
    return s;
  }();
  return *set;
}

// Unique per process (ctest runs the cases as parallel processes); removed at exit.
fs::path dir() {
  static const fs::path d = [] {
    const auto p = fs::temp_directory_path() / ("topspin_policy_nodes_test_" + std::to_string(::getpid()));
    fs::remove_all(p);
    fs::create_directories(p);
    return p;
  }();
  return d;
}

class RemoveTempDir : public ::testing::Environment {
 public:
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir(), ec);
  }
};
const auto* const kRemoveTempDir = ::testing::AddGlobalTestEnvironment(new RemoveTempDir);

// The one-step closed loop: world -> policy -> world -> policy.
std::string loop_graph(const std::string& policy_params, const std::string& world_params = "balls: 60",
                       const std::string& settings = "seed: 7") {
  return "settings: {" + settings + "}\n"
         "nodes:\n"
         "  world: {type: policy/OneStepWorld, params: {" + world_params + "}}\n"
         "  policy: {type: policy/LearnedStroke, params: {" + policy_params + "}}\n"
         "edges:\n"
         "  - {from: world.trajectory, to: policy.trajectory}\n"
         "  - {from: policy.target, to: world.target, delay: 0.001}\n"
         "  - {from: world.outcome, to: policy.outcome, delay: 0.001}\n";
}

RunResult run_text(const std::string& text, const std::string& name = "g.yaml") {
  const ResolvedGraph g = validate_graph(parse_graph_text(text, (dir() / name).string()), plugins());
  return run_graph(g);
}

double num(const Json& j) { return j.get<double>(); }

const char* kFast = "warmup_strokes: 30, train_steps: 12, critic_hidden: [32, 32], actor_hidden: [32]";

}  // namespace

TEST(LearnedStrokeNode, LearnsOnlineInVirtualTimeDeterministically) {
  const std::string g = loop_graph(kFast, "balls: 80");
  const RunResult a = run_text(g);
  ASSERT_TRUE(a.ok) << a.failed_node << ": " << a.error;
  const Json& p = a.summary["policy"];
  EXPECT_EQ(p["mode"], "synchronous");
  EXPECT_EQ(p["strokes"], 80);
  EXPECT_EQ(p["outcomes"], 80);
  EXPECT_EQ(p["train_rounds"], 51);  // after stroke 30 (the warm-up is complete) .. 80
  EXPECT_EQ(p["updates"], 51 * 12);
  EXPECT_EQ(a.summary["world"]["strokes"], 80);
  const double warm = num(p["goal_error_warmup_mm"]);
  const double last = num(p["goal_error_last50_mm"]);  // the 50 strokes after the warm-up
  std::cout << "warm-up " << warm << " mm, the 50 strokes after it " << last << " mm\n";
  EXPECT_GT(warm, 300.0);
  EXPECT_LT(last, 0.5 * warm);
  // Same graph and seed: the same run, bit for bit.
  const RunResult b = run_text(g);
  ASSERT_TRUE(b.ok);
  EXPECT_EQ(a.summary["policy"]["goal_error_last50_mm"], b.summary["policy"]["goal_error_last50_mm"]);
  EXPECT_EQ(a.summary["world"]["error_to_target_mean_mm"], b.summary["world"]["error_to_target_mean_mm"]);
  // Another seed: another run.
  const RunResult c = run_text(loop_graph(kFast, "balls: 40", "seed: 8"));
  ASSERT_TRUE(c.ok);
  EXPECT_NE(a.summary["world"]["error_to_target_mean_mm"], c.summary["world"]["error_to_target_mean_mm"]);
}

TEST(LearnedStrokeNode, SavesAndPlaysFrozenFromTheSavedPolicy) {
  const std::string path = (dir() / "learned.policy").string();
  const RunResult a = run_text(loop_graph(std::string(kFast) + ", save_path: " + path));
  ASSERT_TRUE(a.ok) << a.error;
  ASSERT_TRUE(fs::exists(path));
  const RunResult f = run_text(loop_graph(std::string(kFast) + ", mode: frozen, load_path: " + path, "balls: 40", "seed: 9"));
  ASSERT_TRUE(f.ok) << f.error;
  EXPECT_EQ(f.summary["policy"]["mode"], "frozen");
  EXPECT_EQ(f.summary["policy"]["updates"], 0);
  EXPECT_EQ(f.summary["policy"]["buffer"], 60);  // the loaded buffer, unchanged
  // The frozen policy plays clearly better than the warm-up did.
  EXPECT_LT(num(f.summary["world"]["error_to_target_mean_mm"]), 0.6 * num(a.summary["policy"]["goal_error_warmup_mm"]));
  // Continuing to learn from the saved state: no second warm-up.
  const RunResult c = run_text(loop_graph(std::string(kFast) + ", load_path: " + path, "balls: 5", "seed: 10"));
  ASSERT_TRUE(c.ok) << c.error;
  EXPECT_EQ(c.summary["policy"]["train_rounds"], 5);
  EXPECT_EQ(c.summary["policy"]["buffer"], 65);
}

TEST(LearnedStrokeNode, RefusesCorruptAndMismatchedPolicies) {
  const std::string path = (dir() / "small.policy").string();
  ASSERT_TRUE(run_text(loop_graph(std::string(kFast) + ", save_path: " + path, "balls: 32")).ok);
  auto bytes = policy::read_file_bytes(path);
  auto refused = [&](const std::string& params, const std::string& needle) {
    const RunResult r = run_text(loop_graph(params, "balls: 3"));
    EXPECT_FALSE(r.ok) << params;
    EXPECT_EQ(r.failed_node, "policy");
    EXPECT_NE(r.error.find(needle), std::string::npos) << r.error;
  };
  // Truncated.
  const std::string cut = (dir() / "cut.policy").string();
  policy::write_file_bytes_atomic(cut, std::vector<std::uint8_t>(bytes.begin(), bytes.end() - 100));
  refused(std::string(kFast) + ", load_path: " + cut, "truncated");
  // Corrupt byte.
  auto bad = bytes;
  bad[bad.size() / 2] ^= 0x40;
  const std::string corrupt = (dir() / "corrupt.policy").string();
  policy::write_file_bytes_atomic(corrupt, bad);
  refused(std::string(kFast) + ", load_path: " + corrupt, "checksum mismatch");
  // Wrong network sizes.
  refused("warmup_strokes: 30, critic_hidden: [64, 64], actor_hidden: [32], load_path: " + path,
          "critic has hidden layers [32, 32], expected [64, 64]");
  // Another algorithm.
  refused(std::string(kFast) + ", algorithm: td3, load_path: " + path, "trained with aprg");
  // Another critic ensemble (the node's parameter reaches the learner).
  refused(std::string(kFast) + ", critic_ensemble: 2, load_path: " + path, "critic ensemble has 3 members, expected 2");
  // Frozen without a file: refused by validation, naming the node and both parameters.
  try {
    run_text(loop_graph(std::string(kFast) + ", mode: frozen", "balls: 3"));
    ADD_FAILURE() << "mode: frozen without load_path validated";
  } catch (const GraphError& e) {
    EXPECT_NE(std::string(e.what()).find(
                  "node 'policy' (policy/LearnedStroke): parameter 'mode' = frozen needs parameter 'load_path'"),
              std::string::npos)
        << e.what();
  }
}

TEST(LearnedStrokeNode, AModelBaseStartsFromTheModelStroke) {
  // base: model: the warm-up plays policy/ModelStroke's stroke plus small noise, so it lands far
  // nearer the goal than the absolute warm-up around the safe action; bad model options are
  // refused naming the node.
  const std::string model = std::string(kFast) +
                            ", base: model, box_lower: [-3, -4, -0.2], box_upper: [3, 4, 0.2], "
                            "warmup_noise: [1, 1, 0.04], safe_action: [0, 0, 0], absolute_box_lower: [-40, -60, 0.3], "
                            "absolute_box_upper: [40, 45, 3]";
  const RunResult m = run_text(loop_graph(model, "balls: 30"));
  ASSERT_TRUE(m.ok) << m.failed_node << ": " << m.error;
  const RunResult n = run_text(loop_graph(kFast, "balls: 30"));
  ASSERT_TRUE(n.ok) << n.error;
  const double with_model = num(m.summary["policy"]["goal_error_warmup_mm"]);
  const double without = num(n.summary["policy"]["goal_error_warmup_mm"]);
  std::cout << "warm-up goal error: model base " << with_model << " mm, none " << without << " mm\n";
  EXPECT_LT(with_model, 0.5 * without);
  try {
    run_text(loop_graph(model + ", model_speeds: [9.5]", "balls: 3"));
    ADD_FAILURE() << "a racket speed of 9.5 m/s was accepted";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("node 'policy' (policy/LearnedStroke): parameter 'model_speeds'"), std::string::npos)
        << e.what();
  }
}

TEST(StrokeNodes, DeclareTheSharedBallPhysicsGroup) {
  // policy/ModelStroke and policy/LearnedStroke model the return's flight with the estimators'
  // shared group `ball` (domain_params/ball_physics_params.h): ball.k_d / ball.k_m, 0 = derived;
  // the names the learned stroke had of its own (model_k_d, ...) and the flat k_d, ... are gone.
  // policy/HeuristicStroke declares the same group (its racket offset is the group's radius), so
  // settings.ball sets the ball for every stroke.
  for (const char* type : {"policy/ModelStroke", "policy/LearnedStroke", "policy/HeuristicStroke"}) {
    const NodeFactory* f = plugins().find(type);
    ASSERT_NE(f, nullptr) << type;
    const NodeSpec& spec = f->spec();
    EXPECT_NE(std::find(spec.shared_groups().begin(), spec.shared_groups().end(), "ball"), spec.shared_groups().end())
        << type;
    for (const char* name : {"mass", "gravity", "drag_coefficient", "air_density", "lift_coefficient", "radius", "k_d", "k_m"}) {
      EXPECT_NE(spec.find_param(std::string("ball.") + name), nullptr) << type << " " << name;
      EXPECT_EQ(spec.find_param(name), nullptr) << type << " " << name;
    }
    for (const char* gone : {"model_k_d", "model_k_m", "model_gravity", "ball_radius"})
      EXPECT_EQ(spec.find_param(gone), nullptr) << type << " " << gone;
    EXPECT_EQ(std::get<double>(*spec.find_param("ball.k_d")->default_value()), 0.0) << type;
    EXPECT_EQ(std::get<double>(*spec.find_param("ball.k_m")->default_value()), 0.0) << type;
    EXPECT_EQ(std::get<double>(*spec.find_param("ball.gravity")->default_value()), 9.81) << type;
    EXPECT_EQ(std::get<double>(*spec.find_param("ball.radius")->default_value()), 0.02) << type;
  }
  // k_d = 0 (derived) plays exactly what the derived value written out plays (the model base
  // and the later hit use it).
  const std::string model = std::string(kFast) +
                            ", base: model, box_lower: [-3, -4, -0.2], box_upper: [3, 4, 0.2], "
                            "warmup_noise: [1, 1, 0.04], safe_action: [0, 0, 0], absolute_box_lower: [-40, -60, 0.3], "
                            "absolute_box_upper: [40, 45, 3], min_hit_height: 0.2";
  const RunResult derived = run_text(loop_graph(model + ", ball.k_d: 0, ball.k_m: 0", "balls: 12"));
  ASSERT_TRUE(derived.ok) << derived.error;
  const domain::BallFlightModel defaults{};
  std::ostringstream values;
  values.precision(17);
  values << "seed: 7, ball: {k_d: " << defaults.k_d() << ", k_m: " << defaults.k_m() << "}";
  const RunResult written = run_text(loop_graph(model, "balls: 12", values.str()));
  ASSERT_TRUE(written.ok) << written.error;
  EXPECT_EQ(num(derived.summary["policy"]["goal_error_warmup_mm"]), num(written.summary["policy"]["goal_error_warmup_mm"]));
  // A different k_d is a different model: the warm-up strokes land elsewhere, whether the graph
  // sets it for every node (settings.ball) or the node sets it itself (params ball.k_d).
  const RunResult other = run_text(loop_graph(model + ", ball.k_d: 0.3", "balls: 12"));
  ASSERT_TRUE(other.ok) << other.error;
  EXPECT_NE(num(derived.summary["policy"]["goal_error_warmup_mm"]), num(other.summary["policy"]["goal_error_warmup_mm"]));
  const RunResult other_setting = run_text(loop_graph(model, "balls: 12", "seed: 7, ball: {k_d: 0.3}"));
  ASSERT_TRUE(other_setting.ok) << other_setting.error;
  EXPECT_EQ(num(other.summary["policy"]["goal_error_warmup_mm"]),
            num(other_setting.summary["policy"]["goal_error_warmup_mm"]));
  for (const char* old : {"model_k_d: 0.13", "k_d: 0.13"}) {
    try {
      run_text(loop_graph(model + ", " + old, "balls: 3"));
      ADD_FAILURE() << "the old name " << old << " was accepted";
    } catch (const std::exception& e) {
      const std::string name = std::string(old).substr(0, std::string(old).find(':'));
      EXPECT_NE(std::string(e.what()).find("no parameter '" + name + "'"), std::string::npos) << e.what();
    }
  }
}

TEST(LearnedStrokeNode, RefusedStrokesAreLearnedAsFailuresAndAvoided) {
  // The world refuses strokes faster than 1.3 m/s (a stand-in for the robot layer). The
  // warm-up (1.2 +- 0.3 m/s) has some refused; they enter the buffer as failures (the policy's
  // failures are exactly the world's strokes without a landing) and the policy learns to stay
  // below the limit.
  const RunResult r = run_text(loop_graph(std::string(kFast), "balls: 80, refuse_speed_above: 1.3"));
  ASSERT_TRUE(r.ok) << r.error;
  const Json& w = r.summary["world"];
  const Json& p = r.summary["policy"];
  EXPECT_EQ(p["failures"].get<int>(), w["strokes"].get<int>() - w["hits"].get<int>());
  int early = 0, late = 0;
  for (const auto& b : w["refused_balls"]) (b.get<int>() < 30 ? early : late) += 1;
  std::cout << "refused: " << early << " of the 30 warm-up strokes, " << late << " of the 50 after\n";
  EXPECT_GE(early, 4);
  EXPECT_LE(late, early / 2);
}

TEST(LearnedStrokeNode, LateMissesOfReachableStrokesAreNotLearnedWhenAskedTo) {
  // The world refuses strokes faster than 1.3 m/s: for the node these are balls its racket missed
  // although the planner's hitting-state check passed (what the closed loop's late strokes look
  // like). With reach_check and late_miss_is_failure: false they are not learned (counted); a
  // stroke the check refuses would still be a failure; without reach_check the node cannot tell,
  // and every miss is learned as before.
  auto run = [](const std::string& extra) {
    const RunResult r = run_text(loop_graph(std::string(kFast) + ", tool_offset: [0.15, 0, -0.1]" + extra,
                                            "balls: 60, refuse_speed_above: 1.3"));
    EXPECT_TRUE(r.ok) << r.error;
    return r.summary;
  };
  const Json learned = run(", reach_check: true");
  const Json skipped = run(", reach_check: true, late_miss_is_failure: false");
  const Json unchecked = run(", late_miss_is_failure: false");
  const int misses = learned["world"]["strokes"].get<int>() - learned["world"]["hits"].get<int>();
  ASSERT_GE(misses, 4);  // the warm-up's 1.2 +- 0.3 m/s has some above 1.3
  EXPECT_EQ(learned["policy"]["failures"].get<int>(), misses);
  EXPECT_EQ(learned["policy"]["late_misses_not_learned"].get<int>(), 0);
  const int skipped_misses = skipped["world"]["strokes"].get<int>() - skipped["world"]["hits"].get<int>();
  const int not_learned = skipped["policy"]["late_misses_not_learned"].get<int>();
  EXPECT_GT(not_learned, 0);
  EXPECT_EQ(skipped["policy"]["failures"].get<int>() + not_learned, skipped_misses);
  // The warm-up plays the same strokes; its misses are discarded, not learned.
  EXPECT_LT(skipped["policy"]["failures"].get<int>(), learned["policy"]["failures"].get<int>());
  EXPECT_EQ(unchecked["policy"]["failures"].get<int>(),
            unchecked["world"]["strokes"].get<int>() - unchecked["world"]["hits"].get<int>());
  EXPECT_EQ(unchecked["policy"].count("late_misses_not_learned"), 0u);
}

TEST(LearnedStrokeNode, BackgroundTrainingInRealTimeNeverBlocksTheCallbacks) {
  const std::string g = loop_graph("warmup_strokes: 5, train_steps: 400, critic_hidden: [64, 64]",
                                   "balls: 30, period: 0.04, outcome_delay: 0.05", "seed: 3, clock: realtime");
  const RunResult r = run_text(g);
  ASSERT_TRUE(r.ok) << r.error;
  const Json& p = r.summary["policy"];
  EXPECT_EQ(p["mode"], "background");
  EXPECT_EQ(p["outcomes"], 30);
  EXPECT_GE(p["train_rounds"].get<int>(), 1);
  const double round_ms = num(p["update_ms_max"]);
  double callback_max_us = 0;
  for (const auto& n : r.stats.nodes)
    if (n.node == "policy") callback_max_us = n.processing_max_us;
  std::cout << "training round max " << round_ms << " ms, policy callback max " << callback_max_us / 1000 << " ms\n";
  // A training round of 400 updates takes far longer than any of the node's callbacks: none of
  // them waited for one.
  EXPECT_GT(round_ms, 50.0);
  EXPECT_LT(callback_max_us / 1000.0, 0.5 * round_ms);
}

TEST(HeuristicStrokeNode, PublishesATargetPerPredictionFromTheSpin) {
  const std::string g =
      "settings: {seed: 5}\n"
      "nodes:\n"
      "  world: {type: policy/OneStepWorld, params: {balls: 20}}\n"
      "  stroke: {type: policy/HeuristicStroke, params: {target: [2.3, 0.0]}}\n"
      "edges:\n"
      "  - {from: world.trajectory, to: stroke.trajectory}\n"
      "  - {from: stroke.target, to: world.target, delay: 0.001}\n";
  const RunResult r = run_text(g);
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_EQ(r.summary["stroke"]["targets"], 60);  // 3 predictions per ball
  EXPECT_EQ(r.summary["stroke"]["invalid"], 0);
  EXPECT_EQ(r.summary["world"]["strokes"], 20);
  EXPECT_EQ(r.summary["world"]["no_target"], 0);
  // Bad parameters are refused when the graph is validated.
  std::string bad = g;
  bad.replace(bad.find("[2.3, 0.0]"), 10, "[1.0, 0.0]");
  try {
    run_text(bad);
    ADD_FAILURE() << "a goal on the robot's half validated";
  } catch (const GraphError& e) {
    EXPECT_NE(std::string(e.what()).find("opponent's half"), std::string::npos) << e.what();
  }
}

// The referee's "out" (a hit that never touched the table) is learned with its landing on the
// extended table plane, not as the failure "ball stayed at the robot" (which tells the critic a
// ball hit too long went short).
#include "../../plugins/policy/nodes/stroke_messages.h"
#include "topspin/policy/drill_curves.h"

TEST(StrokeMessages, OutBallsGetTheirExtrapolatedLandingOthersDoNot) {
  msg::StrokeOutcome o;
  o.flight = 3;
  o.hit = true;
  o.returned = false;
  o.ball_state_at_hit.head<3>() = Eigen::Vector3d(0.3, 0.1, 0.25);
  o.result = msg::StrokeOutcome::Result::kOut;
  o.velocity_after = Eigen::Vector3d(6.0, 0.5, 1.5);
  // The note is for people: a velocity written there is never read.
  o.note = R"({"result":"out","velocity_after":[1.0,0.0,0.0]})";
  ASSERT_FALSE(policy::result_from_outcome(o).landed());  // no landing point: a failure to the learner
  const auto x = policy::extrapolated_out(o, 0.02, 9.81);
  ASSERT_TRUE(x.has_value());
  // z(t) = 0.25 + 1.5 t - 4.905 t^2 = 0.02
  const double t = (1.5 + std::sqrt(1.5 * 1.5 + 2 * 9.81 * 0.23)) / 9.81;
  EXPECT_NEAR(x->outcome.x(), 0.3 + 6.0 * t, 1e-12);
  EXPECT_GT(x->outcome.x(), 2.74);  // long: beyond the opponent's end line
  EXPECT_NEAR(x->outcome.y(), 0.1 + 0.5 * t, 1e-12);
  EXPECT_NEAR(x->outcome.z(), 0.25 + 1.5 * t / 2 - 0.5 * 9.81 * t * t / 4, 1e-12);
  EXPECT_TRUE(x->landed());
  EXPECT_FALSE(x->returned());
  msg::StrokeOutcome returned = o;
  returned.returned = true;
  returned.landing_point = Eigen::Vector2d(2.3, 0.1);
  EXPECT_FALSE(policy::extrapolated_out(returned).has_value());
  msg::StrokeOutcome missed = o;
  missed.hit = false;
  EXPECT_FALSE(policy::extrapolated_out(missed).has_value());
  msg::StrokeOutcome no_velocity = o;
  no_velocity.velocity_after.reset();
  EXPECT_FALSE(policy::extrapolated_out(no_velocity).has_value());
}

TEST(StrokeMessages, DrillCurvesNameEveryResultAsTheMessageDoes) {
  // topspin learn-curves reads the `result` column without the framework: its names must be the
  // message's, number for number.
  for (int r = 0; r <= static_cast<int>(msg::StrokeOutcome::Result::kDoubleHit); ++r)
    EXPECT_EQ(policy::stroke_result_name(r), msg::to_string(static_cast<msg::StrokeOutcome::Result>(r))) << r;
  EXPECT_THROW(policy::stroke_result_name(7), std::runtime_error);
  EXPECT_THROW(policy::stroke_result_name(-1), std::runtime_error);
}

TEST(StrokeMessages, ALaterHitMovesTheHittingPointVelocitySpinAndTime) {
  msg::PredictedTrajectory p;
  p.flight = 4;
  p.hitting_time = Time::from_seconds(2.0);
  p.hitting_point = Eigen::Vector3d(0.3, 0.1, 0.08);
  p.hitting_velocity = Eigen::Vector3d(-4.0, 0.2, 1.5);
  p.hitting_spin = Eigen::Vector3d(0.0, -120.0, 0.0);
  policy::StateVector s;
  s << p.hitting_point, p.hitting_velocity, p.hitting_spin;
  policy::ModelStrokeOptions o;
  o.min_hit_height = 0.14;
  const policy::LaterHit later = policy::later_hit(s, o);
  ASSERT_GT(later.delay, 0.0);
  const msg::PredictedTrajectory at = policy::moved_to_later_hit(p, later);
  EXPECT_EQ(at.flight, 4);
  EXPECT_NEAR((at.hitting_time - p.hitting_time).to_seconds(), later.delay, 1e-9);
  EXPECT_EQ(at.hitting_point, Eigen::Vector3d(later.state.segment<3>(0)));
  EXPECT_EQ(at.hitting_velocity, Eigen::Vector3d(later.state.segment<3>(3)));
  EXPECT_EQ(at.hitting_spin, Eigen::Vector3d(later.state.segment<3>(6)));
  EXPECT_GE(at.hitting_point.z(), 0.14 - 1e-9);
  EXPECT_LT(at.hitting_point.x(), p.hitting_point.x());  // nearer the robot
  const msg::PredictedTrajectory same = policy::moved_to_later_hit(p, policy::later_hit(s, policy::ModelStrokeOptions{}));
  EXPECT_EQ(same.hitting_time, p.hitting_time);
  EXPECT_EQ(same.hitting_point, p.hitting_point);
}

TEST(LearnedStrokeNode, MeetsLowRisingBallsLaterWhenAskedTo) {
  // min_hit_height: a rising ball lower than this at the plane is met later (policy/ModelStroke's
  // rule); off by default. The one-step world's balls cross the plane at 0.1-0.5 m.
  const RunResult off = run_text(loop_graph(kFast, "balls: 40"));
  ASSERT_TRUE(off.ok) << off.error;
  EXPECT_EQ(off.summary["policy"]["later_hits"].get<std::int64_t>(), 0);
  const RunResult on = run_text(loop_graph(std::string(kFast) + ", min_hit_height: 0.3", "balls: 40"));
  ASSERT_TRUE(on.ok) << on.error;
  EXPECT_GT(on.summary["policy"]["later_hits"].get<std::int64_t>(), 0);
  EXPECT_EQ(on.summary["policy"]["outcomes"].get<std::int64_t>(), 40);
}

TEST(LearnedStrokeNode, ReachCheckMovesStrokesThePlannerWouldRefuseAlongTheFlight) {
  // reach_check with a robot standing 0.25 m further back than the default (base_position): at the
  // one-step world's hitting plane (x = 0.1 m) many balls are out of its reach, 20-100 ms later
  // (nearer the robot) many are not. Every published target is checked here with
  // robot/MotionPlanner's own hitting-state check for the same robot.
  const std::string robot = "tool_offset: [0.15, 0, -0.1], base_position: [-0.8, 0, -0.3]";
  auto run = [&](bool reach, const std::string& tag) {
    const std::string g = "settings: {seed: 7}\n"
                          "nodes:\n"
                          "  world: {type: policy/OneStepWorld, params: {balls: 20}}\n"
                          "  policy: {type: policy/LearnedStroke, params: {" + std::string(kFast) + ", " + robot +
                          ", reach_check: " + (reach ? "true" : "false") + "}}\n"
                          "  targets: {type: core/CsvSink, params: {file: " + (dir() / (tag + "_targets.csv")).string() + "}}\n"
                          "  predictions: {type: core/CsvSink, params: {file: " + (dir() / (tag + "_predictions.csv")).string() + "}}\n"
                          "edges:\n"
                          "  - {from: world.trajectory, to: policy.trajectory}\n"
                          "  - {from: policy.target, to: world.target, delay: 0.001}\n"
                          "  - {from: world.outcome, to: policy.outcome, delay: 0.001}\n"
                          "  - {from: policy.target, to: targets.in}\n"
                          "  - {from: world.trajectory, to: predictions.in}\n";
    const RunResult r = run_text(g, tag + ".yaml");
    EXPECT_TRUE(r.ok) << r.error;
    return r.summary["policy"];
  };
  domain::RobotModelOptions mo = domain::kr6r900sixx_default_options();
  mo.table_from_base.translation() = Eigen::Vector3d(-0.8, 0, -0.3);
  mo.flange_from_tool.translation() = Eigen::Vector3d(0.15, 0, -0.1);
  const domain::RobotModel model(mo);
  const robot::MotionPlannerOptions po = robot::default_motion_planner_options(model);
  const robot::MotionPlanner planner(model, po);
  struct Counts {
    int valid = 0, passing = 0, moved = 0;
    std::vector<int> passes;  // per target: 1 passes the check, 0 fails, -1 invalid
    std::vector<double> delays;
  };
  auto check = [&](const std::string& tag) {
    const auto targets = topspin::testing::read_csv_rows((dir() / (tag + "_targets.csv")).string());
    const auto predictions = topspin::testing::read_csv_rows((dir() / (tag + "_predictions.csv")).string());
    EXPECT_EQ(targets.size(), predictions.size());  // one target per prediction
    Counts c;
    for (std::size_t i = 0; i < targets.size() && i < predictions.size(); ++i) {
      const auto& t = targets[i];
      const auto& p = predictions[i];
      EXPECT_EQ(t.at("stamp_s"), p.at("stamp_s"));
      c.passes.push_back(-1);
      c.delays.push_back(0);
      if (t.at("valid") != "1") continue;
      ++c.valid;
      auto d = [&t](const char* k) { return std::stod(t.at(k)); };
      Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
      pose.translation() = Eigen::Vector3d(d("position.x"), d("position.y"), d("position.z"));
      pose.linear() = robot::tool_rotation_from_message(
          Eigen::Quaterniond(d("orientation.w"), d("orientation.x"), d("orientation.y"), d("orientation.z")));
      c.passes.back() =
          planner.check_hitting_state(pose, Eigen::Vector3d(d("velocity.x"), d("velocity.y"), d("velocity.z")), po.ready_q).ok;
      c.passing += c.passes.back();
      const double delay = d("hitting_time") - std::stod(p.at("hitting_time"));
      c.delays.back() = delay;
      EXPECT_GE(delay, -1e-9);
      EXPECT_LE(delay, 0.1 + 1e-6);  // max_reach_delay
      if (delay > 1e-6) {
        ++c.moved;
        EXPECT_NEAR(std::fmod(delay + 1e-6, 0.02), 1e-6, 1e-5) << "not a multiple of reach_step: " << delay;
        // Moved along the flight: nearer the robot.
        EXPECT_LT(d("position.x"), std::stod(p.at("hitting_point.x")));
      }
    }
    return c;
  };
  const Json off = run(false, "reach_off");
  const Json on = run(true, "reach_on");
  const Counts c_off = check("reach_off"), c_on = check("reach_on");
  std::cout << "targets passing the planner's check: " << c_off.passing << " of " << c_off.valid << " without, "
            << c_on.passing << " of " << c_on.valid << " with reach_check (" << c_on.moved << " moved)\n";
  EXPECT_EQ(off.count("reach_moved"), 0u);
  EXPECT_EQ(c_off.moved, 0);
  EXPECT_GT(c_on.moved, 10);
  EXPECT_EQ(on["reach_moved"].get<int>(), c_on.moved);
  // Without the check a third or more fail; with it, only those the node found no point for. The
  // warm-up's actions are the same in both runs (same seed, same flights): a stroke that passes
  // at the plane is not moved.
  EXPECT_LT(c_off.passing, c_on.passing);
  EXPECT_LE(c_off.passing, c_off.valid * 2 / 3);
  EXPECT_GT(c_off.passing, 0);
  ASSERT_EQ(c_off.passes.size(), c_on.passes.size());
  for (std::size_t i = 0; i < c_off.passes.size(); ++i)
    if (c_off.passes[i] == 1) {
      EXPECT_EQ(c_on.passes[i], 1) << "target " << i;
      EXPECT_EQ(c_on.delays[i], 0.0) << "target " << i;
    }
  EXPECT_EQ(c_on.valid - c_on.passing, on["reach_unreachable"].get<int>());
  EXPECT_EQ(on["outcomes"].get<int>(), 20);
}
