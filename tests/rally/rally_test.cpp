// The closed-loop simulated rally, graphs/sim_rally.yaml (docs/rally.md), through the CLI binary
// (build/bin/topspin run) and so through the real runtime, the real plugins and real loopback
// sockets: a short run (40 s of simulated time, a few seconds of wall time) of the whole chain,
// human opponent -> observation model -> outlier filter -> EKF + Magnus spin -> predictor ->
// heuristic stroke -> motion planner -> RSI (UDP) -> KR C4 simulator -> racket contact -> referee.
//
// What it asserts: the rally summary keys are there; the robot returns most balls with
// topspin and backspin mixed (thresholds below the measured values of docs/rally.md, with the
// margin of a short run); the controller saw no violation, RSI missed no cycle and no unsafe
// setpoint was sent; the same seed gives the same rally; the heuristic's spin rule matters
// (mirrored pitch angles return far fewer balls); the one-line switches (EKI, Cartesian
// generation, learned stroke) run the same chain safely.
// Every run writes its summary and CSV under a folder private to this process (ctest runs the
// cases in parallel) and listens on free ports (listen_port / robot_port 0).
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "../framework/csv_test_util.h"

namespace {

using Json = nlohmann::json;
namespace fs = std::filesystem;

const std::string kGraph = std::string(TOPSPIN_SOURCE_DIR) + "/graphs/sim_rally.yaml";
const std::string kHeuristicGraph = std::string(TOPSPIN_SOURCE_DIR) + "/graphs/sim_rally_heuristic.yaml";

struct RallyRun {
  int status = -1;
  std::string err;
  Json summary;
};

// A folder private to this process, removed at exit.
const fs::path& private_dir() {
  static const fs::path dir = [] {
    std::string tmpl = (fs::temp_directory_path() / ("topspin_rally_test_" + std::to_string(::getpid()) + "_XXXXXX")).string();
    if (::mkdtemp(tmpl.data()) == nullptr) throw std::runtime_error("mkdtemp failed for " + tmpl);
    static const fs::path made = tmpl;
    std::atexit([] {
      std::error_code ec;
      fs::remove_all(made, ec);
    });
    return made;
  }();
  return dir;
}

// `topspin run graphs/sim_rally.yaml` for `duration` s with the overrides; the summary parsed.
RallyRun run_rally(double duration, const std::vector<std::string>& overrides, const std::string& tag,
                   const std::string& graph = kGraph) {
  const fs::path dir = private_dir();
  const std::string summary = (dir / (tag + "_summary.json")).string();
  const std::string err = (dir / (tag + "_stderr.txt")).string();
  std::string cmd = std::string(TOPSPIN_BINARY_DIR) + "/bin/topspin run '" + graph + "' --duration " + std::to_string(duration) +
                    " --summary '" + summary + "' --set nodes.outcomes.params.file='" + (dir / (tag + "_outcomes.csv")).string() + "'";
  for (const std::string& o : overrides) cmd += " --set '" + o + "'";
  cmd += " > /dev/null 2> '" + err + "'";
  const int rc = std::system(cmd.c_str());
  RallyRun r;
  r.status = WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
  std::stringstream se;
  se << std::ifstream(err).rdbuf();
  r.err = se.str();
  std::ifstream in(summary);
  if (in) r.summary = Json::parse(in, nullptr, false);
  return r;
}

// The data rows (header skipped) of the outcomes file run_rally() wrote for `tag`.
// The referee's verdicts (topspin.StrokeOutcome as CSV: one column per field).
std::vector<std::map<std::string, std::string>> outcome_rows(const std::string& tag) {
  return topspin::testing::read_csv_rows((private_dir() / (tag + "_outcomes.csv")).string());
}

const std::vector<std::string> kRsiFreePort = {"nodes.robot.params.listen_port=0"};

void print(const char* what, const Json& s) {
  const Json& w = s["world"];
  std::printf("%s: strokes %d hits %d returns %d return_rate %.3f longest_rally %d error median %s mm; results %s\n", what,
              w["strokes"].get<int>(), w["hits"].get<int>(), w["returns"].get<int>(), w["return_rate"].get<double>(),
              w["longest_rally"].get<int>(), w["error_to_target_median_mm"].dump().c_str(), w["stroke_results"].dump().c_str());
}

void expect_safe(const Json& s) {
  EXPECT_EQ(s["controller"]["violations"], 0) << s["controller"].dump();
  EXPECT_EQ(s["controller"]["error"], "") << s["controller"].dump();
  EXPECT_EQ(s["planner"]["non_finite_setpoints"], 0);
  EXPECT_EQ(s["planner"]["stops"], 0);
}

TEST(SimRally, ReturnsTopspinAndBackspinSafely) {
  const RallyRun r = run_rally(40.0, kRsiFreePort, "main");
  ASSERT_EQ(r.status, 0) << r.err;
  ASSERT_TRUE(r.summary.is_object()) << r.err;
  const Json& s = r.summary;
  print("sim_rally 40 s", s);
  const Json& w = s["world"];
  for (const char* key : {"strokes", "hits", "returns", "hit_rate", "return_rate", "error_to_target_mean_mm",
                          "error_to_target_median_mm", "longest_rally", "stroke_results"})
    ASSERT_TRUE(w.contains(key)) << key;
  for (const char* key : {"cycles", "missed_cycles", "reply_time_p99_us", "refused_setpoints"})
    ASSERT_TRUE(s["robot"].contains(key)) << key;
  // One robot stroke every ~1.6 s; most are returns (measured on this seed: 0.96 over 40 s, 0.97 over 600 s,
  // docs/rally.md). A broken link anywhere in the chain (no targets, a wrong frame, a racket
  // that never reaches the ball) gives 0.
  EXPECT_GE(w["strokes"].get<int>(), 18);
  EXPECT_GE(w["hit_rate"].get<double>(), 0.75);
  EXPECT_GE(w["return_rate"].get<double>(), 0.75);
  EXPECT_GE(w["longest_rally"].get<int>(), 5);
  EXPECT_LT(w["error_to_target_median_mm"].get<double>(), 600.0);
  // Both spins were played and returned.
  int top = 0, back = 0;
  for (auto& row : outcome_rows("main")) {
    if (row["returned"] != "1") continue;
    if (row["incoming"].ends_with(":topspin")) ++top;
    if (row["incoming"].ends_with(":backspin")) ++back;
  }
  EXPECT_GE(top, 3);
  EXPECT_GE(back, 3);
  // The world never waited for the robot; RSI answered every cycle; nothing unsafe was sent.
  EXPECT_EQ(w["racket_timeout_ticks"], 0);
  EXPECT_EQ(w["racket_rejected_nonfinite"], 0);
  EXPECT_EQ(s["robot"]["missed_cycles"], 0);
  EXPECT_EQ(s["robot"]["refused_setpoints"], 0);
  EXPECT_EQ(s["robot"]["cycles"].get<int>(), 10000);  // 40 s at 250 Hz
  expect_safe(s);
}

TEST(SimRally, SameSeedSameRally) {
  const RallyRun a = run_rally(15.0, kRsiFreePort, "det_a");
  const RallyRun b = run_rally(15.0, kRsiFreePort, "det_b");
  ASSERT_EQ(a.status, 0) << a.err;
  ASSERT_EQ(b.status, 0) << b.err;
  for (const char* key : {"strokes", "hits", "returns", "error_to_target_mean_mm", "stroke_results", "truth_samples"})
    EXPECT_EQ(a.summary["world"][key], b.summary["world"][key]) << key;
  EXPECT_EQ(a.summary["planner"]["accepted"], b.summary["planner"]["accepted"]);
}

TEST(SimRally, TheSpinRuleMatters) {
  // The heuristic (graphs/sim_rally_heuristic.yaml) with the pitch angles of topspin and backspin
  // swapped (open racket for topspin, closed for backspin) returns clearly fewer balls than its
  // rule on the same seed (measured: 0.90 against 0.50 over 40 s).
  const RallyRun good = run_rally(40.0, kRsiFreePort, "rule", kHeuristicGraph);
  const RallyRun bad = run_rally(40.0,
                            {"nodes.robot.params.listen_port=0", "nodes.stroke.params.topspin_pitch_deg=-30",
                             "nodes.stroke.params.backspin_pitch_deg=8"},
                            "mirrored", kHeuristicGraph);
  ASSERT_EQ(good.status, 0) << good.err;
  ASSERT_EQ(bad.status, 0) << bad.err;
  print("mirrored pitch", bad.summary);
  EXPECT_GE(good.summary["world"]["return_rate"].get<double>() - bad.summary["world"]["return_rate"].get<double>(), 0.15);
  expect_safe(good.summary);
  expect_safe(bad.summary);
}

TEST(SimRally, TheRubberModelMatters) {
  // policy/ModelStroke with a frictionless rubber (the spin no longer changes the outgoing
  // angle in its model) returns clearly fewer balls than with the calibrated rubber (measured:
  // 0.96 against 0.53 over 40 s).
  const RallyRun good = run_rally(40.0, kRsiFreePort, "rubber");
  const RallyRun bad =
      run_rally(40.0, {"nodes.robot.params.listen_port=0", "nodes.stroke.params.rubber_friction=0"}, "frictionless");
  ASSERT_EQ(good.status, 0) << good.err;
  ASSERT_EQ(bad.status, 0) << bad.err;
  print("frictionless model", bad.summary);
  EXPECT_GE(good.summary["world"]["return_rate"].get<double>() - bad.summary["world"]["return_rate"].get<double>(), 0.1);
  EXPECT_GT(good.summary["stroke"]["solved"].get<int>(), 0);
  EXPECT_EQ(good.summary["stroke"]["unsolved"].get<int>(), 0) << good.summary["stroke"].dump();
  expect_safe(bad.summary);
}

TEST(SimRally, OneLineSwitchesRunSafely) {
  {
    const RallyRun r = run_rally(20.0, {"nodes.planner.params.space=cartesian", "nodes.robot.params.listen_port=0"}, "cartesian");
    ASSERT_EQ(r.status, 0) << r.err;
    print("cartesian", r.summary);
    EXPECT_GE(r.summary["world"]["returns"].get<int>(), 3);
    EXPECT_EQ(r.summary["robot"]["missed_cycles"], 0);
    EXPECT_EQ(r.summary["robot"]["refused_setpoints"], 0);
    expect_safe(r.summary);
  }
  {
    const RallyRun r = run_rally(20.0, {"nodes.robot.type=robot/KukaEki", "nodes.robot.params.robot_port=0"}, "eki");
    ASSERT_EQ(r.status, 0) << r.err;
    print("eki", r.summary);
    EXPECT_GE(r.summary["world"]["hits"].get<int>(), 3);
    EXPECT_EQ(r.summary["controller"]["interface"], "eki");
    // A strike the model says would miss the point is sent for a point later along the ball's path.
    EXPECT_GE(r.summary["robot"]["later_strikes"].get<int>(), 1) << r.summary["robot"].dump();
    EXPECT_LE(r.summary["robot"]["later_strikes"].get<int>(), r.summary["robot"]["strokes"].get<int>());
    expect_safe(r.summary);
  }
  {
    const RallyRun r = run_rally(20.0, {"nodes.stroke={type: policy/LearnedStroke, params: ~}", "nodes.robot.params.listen_port=0"},
                            "learned");
    ASSERT_EQ(r.status, 0) << r.err;
    print("learned (warm-up)", r.summary);
    EXPECT_GE(r.summary["world"]["hits"].get<int>(), 3);
    EXPECT_GE(r.summary["stroke"]["outcomes"].get<int>(), 3) << r.summary["stroke"].dump();
    EXPECT_EQ(r.summary["robot"]["missed_cycles"], 0);
    EXPECT_EQ(r.summary["robot"]["refused_setpoints"], 0);
    expect_safe(r.summary);
  }
}

TEST(SimRally, CamerasGraphValidates) {
  // graphs/sim_rally_cameras.yaml: the rally with rendered cameras, detectors and triangulation
  // instead of the observation model (a run renders 600 frames per simulated second: docs/rally.md
  // has a measured run; here only the composition is checked).
  if (!fs::exists(std::string(TOPSPIN_TEST_PLUGIN_DIR) + "/libtopspin-vision.so")) GTEST_SKIP() << "vision plugin not built";
  const std::string cmd = std::string(TOPSPIN_BINARY_DIR) + "/bin/topspin validate '" + TOPSPIN_SOURCE_DIR +
                          "/graphs/sim_rally_cameras.yaml' > /dev/null 2> '" + (private_dir() / "validate_stderr.txt").string() + "'";
  const int rc = std::system(cmd.c_str());
  std::stringstream se;
  se << std::ifstream(private_dir() / "validate_stderr.txt").rdbuf();
  EXPECT_TRUE(WIFEXITED(rc) && WEXITSTATUS(rc) == 0) << se.str();
}

// The drills: every graphs/drill_*.yaml (and the graphs/drill_common.yaml they
// extend) validates, and a short serve drill plays its strokes with the learned stroke, meets low
// rising balls later (min_hit_height 0.14 m) and stops at the stroke count, safely; its
// opponent serves the same (backspin) serve every ball.
TEST(SimRally, DrillGraphsValidateAndAShortServeDrillPlaysTheSameServe) {
  int graphs = 0;
  for (const auto& e : fs::directory_iterator(std::string(TOPSPIN_SOURCE_DIR) + "/graphs")) {
    const std::string name = e.path().filename().string();
    if (name.rfind("drill_", 0) != 0 || e.path().extension() != ".yaml") continue;
    ++graphs;
    const std::string err = (private_dir() / ("validate_" + name + ".txt")).string();
    const int rc = std::system((std::string(TOPSPIN_BINARY_DIR) + "/bin/topspin validate '" + e.path().string() +
                                "' > /dev/null 2> '" + err + "'")
                                   .c_str());
    std::stringstream se;
    se << std::ifstream(err).rdbuf();
    EXPECT_TRUE(WIFEXITED(rc) && WEXITSTATUS(rc) == 0) << name << ": " << se.str();
  }
  EXPECT_EQ(graphs, 8);  // six drills, their common graph and the ball machines' common graph
  const RallyRun r = run_rally(120.0, {"nodes.world.params.strokes=8", "nodes.robot.params.listen_port=0"}, "drill_serve",
                               std::string(TOPSPIN_SOURCE_DIR) + "/graphs/drill_serve.yaml");
  ASSERT_EQ(r.status, 0) << r.err;
  print("serve drill, 8 strokes", r.summary);
  EXPECT_EQ(r.summary["world"]["strokes"].get<int>(), 8);
  EXPECT_EQ(r.summary["stroke"]["outcomes"].get<int>(), 8) << r.summary["stroke"].dump();
  EXPECT_EQ(r.summary["stroke"]["mode"], "synchronous");
  EXPECT_GT(r.summary["stroke"]["later_hits"].get<int>(), 0);
  EXPECT_EQ(r.summary["robot"]["missed_cycles"], 0);
  EXPECT_EQ(r.summary["robot"]["refused_setpoints"], 0);
  expect_safe(r.summary);
  // "The human always plays the same serve" (ch. 4.4): every stroke answered a backspin serve.
  auto rows = outcome_rows("drill_serve");
  EXPECT_EQ(rows.size(), 8u);
  for (auto& row : rows) EXPECT_EQ(row["incoming"], "serve:serve:backspin") << row["note"];
  EXPECT_FALSE(r.summary["spin"].contains("expected_from_flights")) << "the human drills do not expect a spin";
}

// The ball-machine drills (graphs/drill_ball_machine_common.yaml): the machine's balls start with
// the spin the recent ones had (estimation/MagnusSpin expect_from_flights), and the drill plays
// its strokes safely.
TEST(SimRally, BallMachineDrillsStartEachBallWithTheRecentBallsSpin) {
  const RallyRun r = run_rally(120.0, {"nodes.world.params.strokes=8", "nodes.robot.params.listen_port=0"},
                               "drill_machine", std::string(TOPSPIN_SOURCE_DIR) + "/graphs/drill_ball_machine_fixed.yaml");
  ASSERT_EQ(r.status, 0) << r.err;
  print("fixed ball machine drill, 8 strokes", r.summary);
  EXPECT_EQ(r.summary["stroke"]["outcomes"].get<int>(), 8) << r.summary["stroke"].dump();
  // Balls 4-8 (3 recorded machine balls are needed) publish the expectation before their own fit.
  EXPECT_GT(r.summary["spin"]["expected_from_flights"].get<int>(), 50) << r.summary["spin"].dump();
  EXPECT_EQ(r.summary["robot"]["missed_cycles"], 0);
  expect_safe(r.summary);
  auto rows = outcome_rows("drill_machine");
  EXPECT_EQ(rows.size(), 8u);
  for (auto& row : rows) EXPECT_EQ(row["incoming"], "ball_machine:topspin_medium") << row["note"];
}

}  // namespace

namespace {

// The main job with the spin camera (graphs/sim_rally_spin_camera.yaml): the overhead camera
// renders the logo, the cropper and the logo method run on its frames, and estimation/FusedSpin
// publishes the logo's spin for the flights that passed the camera; the loop stays safe. The
// same chain lays over a drill with one --set.
TEST(SimRally, TheSpinCameraGraphFusesTheLogoSpinInTheClosedLoop) {
  const RallyRun r = run_rally(10.0, {"nodes.robot.params.listen_port=0"}, "spin_camera",
                               std::string(TOPSPIN_SOURCE_DIR) + "/graphs/sim_rally_spin_camera.yaml");
  ASSERT_EQ(r.status, 0) << r.err;
  ASSERT_TRUE(r.summary.is_object()) << r.err;
  const Json& spin = r.summary.at("spin");
  EXPECT_GE(spin.at("logo_passes").get<int>(), 5);
  EXPECT_GT(spin.at("logo_estimates").get<int>(), 50);
  EXPECT_GT(spin.at("published_valid").get<int>(), spin.at("published").get<int>() / 2);
  EXPECT_GT(r.summary.at("spincrop").at("crops").get<int>(), 100);
  EXPECT_EQ(r.summary.at("spincam").at("late_frames").get<int>(), 0);
  EXPECT_GE(r.summary.at("world").at("strokes").get<int>(), 4);
  EXPECT_EQ(r.summary.at("controller").at("violations").get<int>(), 0);

  const std::string err = (private_dir() / "validate_overlay.txt").string();
  const int rc = std::system((std::string(TOPSPIN_BINARY_DIR) + "/bin/topspin validate '" + TOPSPIN_SOURCE_DIR +
                              "/graphs/drill_v_play.yaml' --set '@" + TOPSPIN_SOURCE_DIR +
                              "/graphs/spin_camera.yaml' > /dev/null 2> '" + err + "'")
                                 .c_str());
  std::stringstream se;
  se << std::ifstream(err).rdbuf();
  EXPECT_TRUE(WIFEXITED(rc) && WEXITSTATUS(rc) == 0) << se.str();
}

}  // namespace
