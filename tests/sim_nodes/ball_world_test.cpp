// sim/BallWorld in graphs: the truth stream (rate, consistency, contact samples, never NaN),
// events, flight labels, the stop condition, the three launchers (ball machine, human, DeepMind
// dataset with subsets), determinism, and bad input (parameters, dataset files, racket states).
#include <algorithm>
#include <cmath>
#include <set>

#include "sim_nodes_test_util.h"
#include "topspin/sim/dataset_launcher.h"

namespace topspin::sim::test {
namespace {

const char* kMachineGraph = R"(
settings: {clock: virtual, seed: 7, duration: 30.0}
nodes:
  world:
    type: sim/BallWorld
    params: {source: ball_machine, machine_setting: topspin_high, balls: 3}
  probe: {type: test/Probe}
edges:
  - {from: world.truth, to: probe.in}
  - {from: world.config, to: probe.in}
  - {from: world.events, to: probe.in}
  - {from: world.labels, to: probe.in}
  - {from: world.outcomes, to: probe.in}
)";

TEST(BallWorld, MachineTruthIsAFixedRateFiniteStreamThatStopsAfterTheLastBall) {
  const RunResult r = bench().run_text(kMachineGraph);
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_NE(r.stop_reason.find("no more balls"), std::string::npos) << r.stop_reason;
  EXPECT_LT(r.stats.end_time_seconds, 30.0);

  const auto truth = from("probe", "world.truth");
  ASSERT_GT(truth.size(), 1500u);  // three flights of about 0.6 s at 1 kHz
  int grid = 0;
  std::set<std::int64_t> flights;
  const msg::BallState* prev = nullptr;
  Time prev_stamp;
  for (const Delivery* d : truth) {
    const auto& b = d->as<msg::BallState>();
    ASSERT_TRUE(b.valid);
    ASSERT_TRUE(b.position.allFinite() && b.velocity.allFinite() && b.spin.allFinite());
    flights.insert(b.flight);
    if (b.sample == msg::BallState::Sample::kGrid) {
      EXPECT_TRUE(b.event.empty());
      EXPECT_TRUE(b.note.empty());
      ++grid;
      // On the 1 ms grid, exactly.
      EXPECT_EQ(d->stamp.ns % 1000000, 0) << to_string(d->stamp);
      // Consistent: the mean velocity over a grid step is the position difference.
      if (prev && prev->flight == b.flight && (d->stamp - prev_stamp).ns == 1000000) {
        const Eigen::Vector3d fd = (b.position - prev->position) / 1e-3;
        EXPECT_LT((fd - 0.5 * (b.velocity + prev->velocity)).norm(), 2e-3);
      }
    }
    prev = &b;
    prev_stamp = d->stamp;
  }
  EXPECT_GT(grid, 1500);
  EXPECT_EQ(flights.size(), 3u);
  EXPECT_EQ(r.summary["world"]["truth_samples"].get<int>(), static_cast<int>(truth.size()));

  // The configuration once, at the start; then launch -> bounce on the robot's half -> floor, 3 times.
  const auto config = from("probe", "world.config");
  ASSERT_EQ(config.size(), 1u);
  EXPECT_EQ(config.front()->stamp.ns, 0);
  const auto& c = config.front()->as<msg::WorldConfig>();
  EXPECT_EQ(c.source, "ball_machine");
  EXPECT_EQ(c.drill, "");
  ASSERT_EQ(c.goals.size(), 1u);
  EXPECT_EQ(c.goals[0], Eigen::Vector2d(2.4, 0.0));
  EXPECT_EQ(c.step, 1e-4);
  EXPECT_EQ(c.ball_radius, 0.02);
  EXPECT_EQ(c.table_length, 2.74);
  const auto events = from("probe", "world.events");
  ASSERT_FALSE(events.empty());
  EXPECT_GE(events.front()->stamp, config.front()->stamp);
  std::vector<std::string> names;
  for (const Delivery* d : events) names.push_back(d->as<msg::WorldEvent>().name);
  EXPECT_EQ(names.front(), "launch");
  EXPECT_EQ(std::count(names.begin(), names.end(), "launch"), 3);
  EXPECT_EQ(std::count(names.begin(), names.end(), "bounce_robot_half"), 3);
  int rally = 0;
  for (const Delivery* d : events) {
    const auto& e = d->as<msg::WorldEvent>();
    EXPECT_GE(e.flight, 1);
    if (e.name != "launch") continue;
    EXPECT_EQ(e.launch_kind, "ball_machine");
    EXPECT_EQ(e.label, "ball_machine:topspin_high");
    EXPECT_EQ(e.spin_class, "topspin_high");
    EXPECT_EQ(e.rally, ++rally);  // every machine ball is a new rally
    EXPECT_EQ(e.flight_in_rally, 1);
    EXPECT_NEAR(e.t, d->stamp.to_seconds(), 1e-9);
    // Topspin on a ball flying toward the robot: w_y < 0 (Table 4.5: -28.9 rev/s).
    EXPECT_LT(e.spin.y(), -150.0);
  }

  // Labels: one per flight, with the crossing of x = 0.1 after the bounce, no racket.
  const auto labels = from("probe", "world.labels");
  ASSERT_EQ(labels.size(), 3u);
  for (const Delivery* d : labels) {
    const auto& l = d->as<msg::SimFlightLabel>();
    EXPECT_EQ(l.kind, "ball_machine");
    EXPECT_EQ(l.spin_class, "topspin_high");
    EXPECT_TRUE(l.toward_robot);
    EXPECT_TRUE(l.bounced);
    EXPECT_TRUE(l.bounce_on_robot_half);
    EXPECT_NEAR(l.bounce_position.z(), 0.02, 1e-6);  // ball centre one radius above the surface
    EXPECT_LT(l.bounce_velocity_in.z(), 0);
    EXPECT_GT(l.bounce_velocity_out.z(), 0);
    ASSERT_TRUE(l.reaches_plane);
    EXPECT_FALSE(l.plane_counterfactual);
    EXPECT_TRUE(l.plane_after_bounce);
    EXPECT_NEAR(l.plane_position.x(), 0.1, 1e-6);
    EXPECT_LT(l.plane_velocity.x(), 0);
    EXPECT_GT(l.plane_time, l.bounce_time);
    EXPECT_GT(l.end_time, l.plane_time);
    EXPECT_EQ(l.end, "floor");
    // The label's plane state lies on the truth stream (interpolated between grid samples).
    const msg::BallState* a = nullptr;
    const msg::BallState* b = nullptr;
    for (std::size_t i = 0; i + 1 < truth.size(); ++i) {
      if (truth[i]->stamp <= l.plane_time && truth[i + 1]->stamp > l.plane_time &&
          truth[i]->as<msg::BallState>().flight == l.flight) {
        a = &truth[i]->as<msg::BallState>();
        b = &truth[i + 1]->as<msg::BallState>();
      }
    }
    ASSERT_TRUE(a && b);
    EXPECT_GE(a->position.x(), 0.1);
    EXPECT_LE(b->position.x(), 0.1);
    EXPECT_LT((l.plane_position - 0.5 * (a->position + b->position)).norm(), 0.01);
  }

  // The referee: every ball was a stroke the (absent) robot missed.
  const Json& w = r.summary["world"];
  for (const char* key : {"strokes", "hits", "returns", "hit_rate", "return_rate", "error_to_target_mean_mm",
                          "error_to_target_median_mm", "longest_rally"}) {
    EXPECT_TRUE(w.contains(key)) << key;
  }
  EXPECT_EQ(w["strokes"], 3);
  EXPECT_EQ(w["hits"], 0);
  EXPECT_EQ(w["return_rate"], 0.0);
  EXPECT_TRUE(w["error_to_target_mean_mm"].is_null());  // no returns: no statistic, never NaN
  const auto outcomes = from("probe", "world.outcomes");
  ASSERT_EQ(outcomes.size(), 3u);
  std::set<std::int64_t> label_flights;
  for (const Delivery* d : labels) label_flights.insert(d->as<msg::SimFlightLabel>().flight);
  for (const Delivery* d : outcomes) {
    const auto& o = d->as<msg::StrokeOutcome>();
    EXPECT_FALSE(o.hit);
    EXPECT_FALSE(o.returned);
    EXPECT_TRUE(label_flights.count(o.flight)) << o.flight;
    EXPECT_EQ(o.result, msg::StrokeOutcome::Result::kMissed);
    EXPECT_FALSE(o.landed);
    EXPECT_FALSE(o.velocity_after.has_value());  // no racket contact
    EXPECT_FALSE(o.reward.has_value());
    EXPECT_EQ(o.index_in_rally, 1);
    EXPECT_GE(o.rally, 1);
    EXPECT_EQ(o.incoming, "ball_machine:topspin_high");
    EXPECT_EQ(o.face, "");
  }
}

TEST(BallWorld, ContactSamplesBracketEveryBounceExactly) {
  const RunResult r = bench().run_text(kMachineGraph);
  ASSERT_TRUE(r.ok) << r.error;
  const auto truth = from("probe", "world.truth");
  using Sample = msg::BallState::Sample;
  int bounces = 0, launches = 0, ends = 0;
  std::int64_t flight = -1;
  for (std::size_t i = 0; i < truth.size(); ++i) {
    const auto& b = truth[i]->as<msg::BallState>();
    // Every flight starts with its launch sample, and the note repeats the marks for people.
    if (b.flight != flight) {
      EXPECT_EQ(b.sample, Sample::kLaunch) << to_string(truth[i]->stamp);
      flight = b.flight;
    }
    if (b.sample == Sample::kLaunch) {
      ++launches;
      EXPECT_EQ(b.event, "ball_machine");
      EXPECT_EQ(b.note, "launch:ball_machine");
    }
    if (b.sample == Sample::kEnd) {
      ++ends;
      EXPECT_EQ(b.event, "floor");
      EXPECT_TRUE(i + 1 == truth.size() || truth[i + 1]->as<msg::BallState>().flight != b.flight);
    }
    if (b.sample == Sample::kAfterContact) {
      ASSERT_GT(i, 0u);
      EXPECT_EQ(truth[i - 1]->as<msg::BallState>().sample, Sample::kBeforeContact);
    }
    if (b.sample != Sample::kBeforeContact) continue;
    EXPECT_EQ(b.event, "bounce_robot_half");
    EXPECT_EQ(b.note, "before:bounce_robot_half");
    ++bounces;
    ASSERT_LT(i + 1, truth.size());
    const auto& after = truth[i + 1]->as<msg::BallState>();
    EXPECT_EQ(after.sample, Sample::kAfterContact);
    EXPECT_EQ(after.event, "bounce_robot_half");
    EXPECT_EQ(truth[i + 1]->stamp, truth[i]->stamp);
    EXPECT_EQ(after.position, b.position);
    EXPECT_NEAR(b.position.z(), 0.02, 1e-6);
    EXPECT_LT(b.velocity.z(), -1.0);
    EXPECT_GT(after.velocity.z(), 1.0);
    // Friction at the bounce: the ball keeps most, not all, of its speed toward the robot.
    EXPECT_GT(after.velocity.x() / b.velocity.x(), 0.5);
    EXPECT_LT(after.velocity.x() / b.velocity.x(), 1.0);
  }
  EXPECT_EQ(bounces, 3);
  EXPECT_EQ(launches, 3);
  EXPECT_EQ(ends, 3);

  // Without contact samples: only the grid.
  const RunResult r2 = bench().run_text(kMachineGraph, {"nodes.world.params.contact_samples=false"});
  ASSERT_TRUE(r2.ok) << r2.error;
  for (const Delivery* d : from("probe", "world.truth")) {
    EXPECT_EQ(d->as<msg::BallState>().sample, msg::BallState::Sample::kGrid);
    EXPECT_TRUE(d->as<msg::BallState>().note.empty());
    EXPECT_EQ(d->stamp.ns % 1000000, 0);
  }
}

TEST(BallWorld, TruthRateIsAParameter) {
  const RunResult r = bench().run_text(kMachineGraph, {"nodes.world.params.truth_rate=250", "nodes.world.params.balls=1",
                                                "nodes.world.params.contact_samples=false"});
  ASSERT_TRUE(r.ok) << r.error;
  const auto truth = from("probe", "world.truth");
  ASSERT_GT(truth.size(), 100u);
  for (std::size_t i = 1; i < truth.size(); ++i) EXPECT_EQ((truth[i]->stamp - truth[i - 1]->stamp).ns, 4000000);
}

TEST(BallWorld, SameSeedSameStreamsOtherSeedOtherStreams) {
  auto capture = [](const std::vector<std::string>& overrides) {
    const RunResult r = bench().run_text(kMachineGraph, overrides);
    EXPECT_TRUE(r.ok) << r.error;
    std::vector<std::pair<std::int64_t, Eigen::Vector3d>> out;
    for (const Delivery* d : from("probe", "world.truth")) out.emplace_back(d->stamp.ns, d->as<msg::BallState>().position);
    for (const Delivery* d : from("probe", "world.events")) out.emplace_back(d->stamp.ns, Eigen::Vector3d::Zero());
    return out;
  };
  const auto a = capture({});
  const auto b = capture({});
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(a[i].first, b[i].first) << i;
    ASSERT_EQ(a[i].second, b[i].second) << i;  // bit for bit
  }
  const auto c = capture({"settings.seed=8"});
  bool differs = c.size() != a.size();
  for (std::size_t i = 0; !differs && i < a.size(); ++i) differs = a[i].second != c[i].second;
  EXPECT_TRUE(differs);
}

TEST(BallWorld, OscillatingMachineSweepsTheLandingPoint) {
  const RunResult r = bench().run_text(kMachineGraph, {"nodes.world.params.machine_placement=oscillating",
                                                "nodes.world.params.balls=6", "nodes.world.params.machine_period=1.0",
                                                "nodes.world.params.machine_oscillation_period=8.0",
                                                "nodes.world.params.machine_setting=backspin_low"});
  ASSERT_TRUE(r.ok) << r.error;
  double lo = 1e9, hi = -1e9;
  for (const Delivery* d : from("probe", "world.labels")) {
    const auto& l = d->as<msg::SimFlightLabel>();
    EXPECT_EQ(l.spin_class, "backspin_low");
    EXPECT_GT(l.start_spin.y(), 0);  // backspin toward the robot: w_y > 0
    lo = std::min(lo, l.bounce_position.y());
    hi = std::max(hi, l.bounce_position.y());
  }
  // Balls every 3 s (a slow ball, then next_ball_delay) sample the 8 s sweep at u = 0, 0.5, -1,
  // 0.5, 0, -0.5 of the half width 0.45 m.
  EXPECT_GT(hi - lo, 0.5);
}

TEST(BallWorld, HumanServesAreLabelledAndMixTopspinAndBackspin) {
  const RunResult r = bench().run_text(kMachineGraph, {"nodes.world.params.source=human", "nodes.world.params.drill=serve",
                                                "nodes.world.params.balls=8", "settings.duration=40"});
  ASSERT_TRUE(r.ok) << r.error;
  int top = 0, back = 0;
  for (const Delivery* d : from("probe", "world.labels")) {
    const auto& l = d->as<msg::SimFlightLabel>();
    EXPECT_EQ(l.kind, "serve");
    EXPECT_TRUE(l.label.starts_with("serve:serve:"));
    top += l.spin_class == "topspin";
    back += l.spin_class == "backspin";
    // A serve touches the server's half first.
    EXPECT_TRUE(l.bounced);
    EXPECT_FALSE(l.bounce_on_robot_half);
  }
  EXPECT_EQ(top + back, 8);
  EXPECT_GE(top, 1);
  EXPECT_GE(back, 1);
  int serve_launches = 0;
  for (const Delivery* d : from("probe", "world.truth")) {
    const auto& b = d->as<msg::BallState>();
    serve_launches += b.sample == msg::BallState::Sample::kLaunch && b.event == "serve";
  }
  EXPECT_EQ(serve_launches, 8);
  // The launch events carry the same spin class as the labels.
  int classified = 0;
  for (const Delivery* d : from("probe", "world.events")) {
    const auto& e = d->as<msg::WorldEvent>();
    if (e.name != "launch") continue;
    EXPECT_EQ(e.launch_kind, "serve");
    EXPECT_TRUE(e.spin_class == "topspin" || e.spin_class == "backspin") << e.spin_class;
    EXPECT_TRUE(e.label.ends_with(":" + e.spin_class)) << e.label;
    ++classified;
  }
  EXPECT_EQ(classified, 8);
  const auto& c = from("probe", "world.config").front()->as<msg::WorldConfig>();
  EXPECT_EQ(c.source, "human");
  EXPECT_EQ(c.drill, "serve");
}

std::vector<RecordedBallState> toward_robot(const std::vector<RecordedBallState>& all) {
  std::vector<RecordedBallState> out;
  for (const auto& s : all)
    if (s.velocity.x() < 0 && s.position.x() > 1.37) out.push_back(s);
  return out;
}

TEST(BallWorld, DatasetLaunchesRecordedStatesAndSubsets) {
  const std::string file = shared_file("data/deepmind-ball-states/rallies.json");
  if (!std::filesystem::exists(file)) GTEST_SKIP() << file << " not available";
  const auto usable = toward_robot(load_deepmind_ball_states(file));
  ASSERT_GT(usable.size(), 10u);
  const std::string graph = std::string(kMachineGraph);
  // Only two ids, in file order, each once.
  const RunResult r = bench().run_text(graph, {"nodes.world.params.source=dataset", "nodes.world.params.dataset_file=" + file,
                                       "nodes.world.params.balls=0",
                                       "nodes.world.params.dataset_ids=[" + std::to_string(usable[3].id) + ", " +
                                           std::to_string(usable[7].id) + "]",
                                       "nodes.world.params.dataset_shuffle=false"});
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_NE(r.stop_reason.find("no more balls"), std::string::npos);
  std::vector<std::string> labels;
  for (const Delivery* d : from("probe", "world.events")) {
    const auto& e = d->as<msg::WorldEvent>();
    if (e.name != "launch") continue;
    labels.push_back(e.label);
    EXPECT_EQ(e.launch_kind, "rally_stroke");
    EXPECT_EQ(e.spin_class, "");  // recorded states carry no spin class
  }
  ASSERT_EQ(labels.size(), 2u);
  EXPECT_EQ(labels[0], "deepmind:rallies:" + std::to_string(usable[3].id));
  EXPECT_EQ(labels[1], "deepmind:rallies:" + std::to_string(usable[7].id));
  // The launch is the recorded state (converted into the table frame).
  const auto first_launch = from("probe", "world.labels").front()->as<msg::SimFlightLabel>();
  EXPECT_LT((first_launch.start_position - usable[3].position).norm(), 1e-12);
  EXPECT_LT((first_launch.start_velocity - usable[3].velocity).norm(), 1e-12);
  EXPECT_LT((first_launch.start_spin - usable[3].spin).norm(), 1e-12);

  // A record range and a count of balls.
  const RunResult r2 = bench().run_text(graph, {"nodes.world.params.source=dataset", "nodes.world.params.dataset_file=" + file,
                                        "nodes.world.params.dataset_first=100", "nodes.world.params.dataset_count=50",
                                        "nodes.world.params.balls=4", "settings.duration=60"});
  ASSERT_TRUE(r2.ok) << r2.error;
  EXPECT_EQ(r2.summary["world"]["rallies"], 4);
}

TEST(BallWorld, ServesFileIsRecognisedAsServes) {
  const std::string file = shared_file("data/deepmind-ball-states/serves.json");
  if (!std::filesystem::exists(file)) GTEST_SKIP() << file << " not available";
  const RunResult r = bench().run_text(kMachineGraph, {"nodes.world.params.source=dataset", "nodes.world.params.dataset_file=" + file,
                                                "nodes.world.params.dataset_count=200", "nodes.world.params.balls=2"});
  ASSERT_TRUE(r.ok) << r.error;
  for (const Delivery* d : from("probe", "world.labels")) {
    EXPECT_EQ(d->as<msg::SimFlightLabel>().kind, "serve");
    EXPECT_TRUE(d->as<msg::SimFlightLabel>().label.starts_with("deepmind:serves:"));
  }
  EXPECT_EQ(from("probe", "world.labels").size(), 2u);
}

// --- bad input -------------------------------------------------------------------------------

TEST(BallWorldBadInput, NonFiniteAndOutOfRangeParametersAreRefusedAtValidation) {
  struct Case {
    std::string override_text;
    std::string expected;
  };
  const std::vector<Case> cases = {
      {"nodes.world.params.machine_period=.nan", "'machine_period' must be a finite number"},
      {"nodes.world.params.machine_period=-1", "'machine_period' = -1 is out of range"},
      {"nodes.world.params.step=.inf", "'step' must be a finite number"},
      {"nodes.world.params.step=0.01", "'step' = 0.01 is out of range"},
      {"nodes.world.params.truth_rate=0", "'truth_rate' = 0 is out of range"},
      {"nodes.world.params.topspin_probability=1.5", "'topspin_probability' = 1.5 is out of range"},
      {"nodes.world.params.machine_target=[0.5]", "'machine_target' must have exactly 2 elements"},
      {"nodes.world.params.machine_head_position=[2.85, .nan, 0.3]", "must be a finite number"},
      {"nodes.world.params.table_restitution=1.2", "'table_restitution' = 1.2 is out of range"},
      {"nodes.world.params.gravity=-9.81", "'gravity' = -9.81 is out of range"},
      {"nodes.world.params.machine_setting=topspin_extreme", "is not one of"},
      {"nodes.world.params.balls=-2", "'balls' = -2 is out of range"},
      {"nodes.world.params.racket_horizon=1", "'racket_horizon' = 1 is out of range"},
  };
  for (const auto& c : cases) {
    const std::string err = bench().validation_error(kMachineGraph, {c.override_text});
    EXPECT_NE(err.find(c.expected), std::string::npos) << c.override_text << "\n" << err;
    EXPECT_NE(err.find("sim/BallWorld"), std::string::npos) << err;
  }
}

TEST(BallWorldBadInput, InconsistentParametersAreRefusedByValidationNamingTheParameter) {
  struct Case {
    std::string override_text;
    std::string expected;
  };
  const std::vector<Case> cases = {
      {"nodes.world.params.truth_rate=3000", "truth_rate"},      // 1/3 ms is not a whole number of 0.1 ms steps
      {"nodes.world.params.goals=[2.4, 0.0, 2.0]", "goals"},     // odd length
      {"nodes.world.params.goals=[0.5, 0.0]", "opponent's half"},
      {"nodes.world.params.machine_target=[2.0, 0.0]", "robot's half"},
      {"nodes.world.params.source=dataset", "dataset_file"},
  };
  for (const auto& c : cases) {
    const std::string err = bench().validation_error(kMachineGraph, {c.override_text});
    EXPECT_NE(err.find("node 'world' (sim/BallWorld): "), std::string::npos) << c.override_text << ": " << err;
    EXPECT_NE(err.find(c.expected), std::string::npos) << c.override_text << ": " << err;
  }
}

TEST(BallWorldBadInput, MalformedDatasetFilesGiveAClearErrorNamingTheFile) {
  const auto dir = bench().temp_dir("malformed_dataset");
  struct Case {
    std::string name, text, expected;
  };
  const std::vector<Case> cases = {
      {"not_json.json", "this is not json", "not_json.json"},
      {"missing_field.json", R"([{"id": 1, "pos_x": 0.1, "pos_y": 1.0, "pos_z": 0.2}])", "vel_x"},
      {"nan_field.json",
       R"([{"id": 1, "pos_x": 0.1, "pos_y": 1.0, "pos_z": 0.2, "vel_x": "fast", "vel_y": -5, "vel_z": 1,
            "w_vel_x": 0, "w_vel_y": 0, "w_vel_z": 0}])",
       "not a number"},
      {"empty.json", "[]", "no ball-state records"},
      {"outgoing_only.json",
       R"([{"id": 1, "pos_x": 0.1, "pos_y": 1.0, "pos_z": 0.2, "vel_x": 0.2, "vel_y": 5, "vel_z": 1,
            "w_vel_x": 0, "w_vel_y": 0, "w_vel_z": 0}])",
       "no state flies toward the robot"},
  };
  for (const auto& c : cases) {
    const auto path = dir / c.name;
    std::ofstream(path) << c.text;
    const RunResult r = bench().run_text(kMachineGraph, {"nodes.world.params.source=dataset",
                                                  "nodes.world.params.dataset_file=" + path.string()});
    EXPECT_FALSE(r.ok) << c.name;
    EXPECT_EQ(r.failed_node, "world");
    EXPECT_NE(r.error.find(c.name), std::string::npos) << r.error;
    EXPECT_NE(r.error.find(c.expected), std::string::npos) << r.error;
  }
  const RunResult missing = bench().run_text(kMachineGraph, {"nodes.world.params.source=dataset",
                                                      "nodes.world.params.dataset_file=" + (dir / "nope.json").string()});
  EXPECT_FALSE(missing.ok);
  EXPECT_NE(missing.error.find("nope.json"), std::string::npos) << missing.error;
}

// Publishes a racket pose every 4 ms: parked below the table, every `bad_every`-th one NaN.
class BadRacket final : public Node {
 public:
  static NodeSpec spec() {
    return NodeSpec("test/BadRacket", "racket poses, some NaN")
        .add_output(PortSpec{"racket", std::string(msg::RacketPose::kTypeName), ""})
        .param(ParamSpec::integer("bad_every", 3).min(1))
        .param(ParamSpec::real("stop_after", 1e9));
  }
  void configure(NodeContext& ctx) override {
    bad_every_ = ctx.params().integer("bad_every");
    stop_after_ = ctx.params().real("stop_after");
    ctx.add_timer(Duration::milliseconds(4), [this, &ctx] {
      if (ctx.now().to_seconds() > stop_after_) return;
      msg::RacketPose p;
      p.position = Eigen::Vector3d(-0.4, 0.0, -0.3);
      if (++n_ % bad_every_ == 0) p.position.y() = std::numeric_limits<double>::quiet_NaN();
      if (n_ % (7 * bad_every_) == 0) p.orientation = Eigen::Quaterniond(0, 0, 0, 0);  // no rotation at all
      ctx.publish_packet("racket", make_packet(ctx.now(), p));
    });
  }

 private:
  std::int64_t bad_every_ = 3, n_ = 0;
  double stop_after_ = 1e9;
};

TEST(BallWorldBadInput, NanRacketStatesAreIgnoredCountedAndNeverReachTheTruth) {
  static const bool added = [] {
    registry().add<BadRacket>();
    return true;
  }();
  (void)added;
  const std::string graph = R"(
settings: {clock: virtual, seed: 3, duration: 6.0}
nodes:
  world:
    type: sim/BallWorld
    params: {source: ball_machine, balls: 2, machine_period: 1.5}
  robot: {type: test/BadRacket, params: {bad_every: 3}}
  probe: {type: test/Probe}
edges:
  - {from: robot.racket, to: world.racket}
  - {from: world.truth, to: probe.in}
)";
  const RunResult r = bench().run_text(graph);
  ASSERT_TRUE(r.ok) << r.error;
  const Json& w = r.summary["world"];
  const int states = w["racket_states"];
  EXPECT_GT(states, 500);
  // Every third state is NaN (the 21st's zero quaternion is among them).
  EXPECT_EQ(w["racket_rejected_nonfinite"].get<int>(), states / 3);
  EXPECT_EQ(w["racket_rejected_out_of_order"], 0);
  // The world kept going (the refused states' times count as covered) and played both balls.
  EXPECT_EQ(w["strokes"], 2);
  for (const Delivery* d : from("probe", "world.truth")) {
    const auto& b = d->as<msg::BallState>();
    ASSERT_TRUE(b.position.allFinite() && b.velocity.allFinite() && b.spin.allFinite());
  }
}

TEST(BallWorldBadInput, ARobotThatFallsSilentCannotFreezeTheWorld) {
  static const bool added = [] {
    registry().add<BadRacket>();
    return true;
  }();
  (void)added;
  const std::string graph = R"(
settings: {clock: virtual, seed: 3, duration: 5.0}
nodes:
  world:
    type: sim/BallWorld
    params: {source: ball_machine, racket_timeout: 0.2}
  robot: {type: test/BadRacket, params: {bad_every: 1000000, stop_after: 1.0}}
  probe: {type: test/Probe}
edges:
  - {from: robot.racket, to: world.racket}
  - {from: world.truth, to: probe.in}
)";
  const RunResult r = bench().run_text(graph);
  ASSERT_TRUE(r.ok) << r.error;
  const Json& w = r.summary["world"];
  // It waited for racket states while they came (lag <= one 4 ms cycle + its 1 ms tick) and
  // then ran on 0.2 s behind the run's clock.
  EXPECT_NEAR(w["simulated_time_s"].get<double>(), 4.8, 0.002);
  EXPECT_GT(w["racket_timeout_ticks"].get<int>(), 3000);
  EXPECT_GE(w["strokes"].get<int>(), 2);
}

}  // namespace
}  // namespace topspin::sim::test
