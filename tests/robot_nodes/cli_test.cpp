// The robot plugin through the CLI binary (build/bin/topspin): `topspin otg` (the plugin's
// command), `topspin describe` of the node types, `topspin validate` of the repository graphs.
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

namespace {

struct Result {
  int status = -1;
  std::string out, err;
};

// Runs `topspin ARGS` with `input` on stdin; stdout and stderr captured.
Result topspin(const std::string& args, const std::string& input = "") {
  // ctest runs every case as its own process, several at once: capture files private to this
  // process (and call), removed once read.
  static int call = 0;
  const std::string stem = std::string(TOPSPIN_BINARY_DIR) + "/tests/robot_nodes_cli_" + std::to_string(::getpid()) + "_" +
                           std::to_string(call++);
  const std::string in = stem + "_in.txt", out = stem + "_out.txt", err = stem + "_err.txt";
  std::ofstream(in) << input;
  const std::string cmd = std::string(TOPSPIN_BINARY_DIR) + "/bin/topspin " + args + " < " + in + " > " + out + " 2> " + err;
  const int rc = std::system(cmd.c_str());
  Result r;
  r.status = WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
  std::stringstream so, se;
  so << std::ifstream(out).rdbuf();
  se << std::ifstream(err).rdbuf();
  r.out = so.str();
  r.err = se.str();
  for (const std::string& f : {in, out, err}) std::remove(f.c_str());
  return r;
}

TEST(RobotCli, OtgComputesACase) {
  const Result r = topspin("otg",
                           "{\"id\": 7, \"position\": [0, 0], \"target_position\": [1, -0.5], \"target_velocity\": [0.5, 0],"
                           " \"max_velocity\": [3, 3], \"max_acceleration\": 20, \"max_jerk\": 200}\n");
  ASSERT_EQ(r.status, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["id"], 7);
  EXPECT_EQ(j["result"], "ok");
  // 1-DoF check of the leading axis: from rest to 1 m arriving at 0.5 m/s under v 3, a 20, j 200
  // takes more than the jerk-free bound 2 * sqrt(1 / 20) = 0.447 s and less than 1.5 s.
  EXPECT_GT(j["duration"].get<double>(), 0.447);
  EXPECT_LT(j["duration"].get<double>(), 1.5);
  EXPECT_EQ(j["axes"].size(), 2u);
}

TEST(RobotCli, OtgReadsAFileAndReportsErrors) {
  const std::string file = std::string(TOPSPIN_BINARY_DIR) + "/tests/robot_nodes_cli_cases_" + std::to_string(::getpid()) + ".jsonl";
  std::ofstream(file) << "# comment\n"
                      << "{\"position\": [0], \"target_position\": [1], \"max_velocity\": 1, \"max_acceleration\": 1, \"max_jerk\": 1}\n"
                      << "{\"position\": [0], \"target_position\": [1], \"max_velocity\": 0, \"max_acceleration\": 1, \"max_jerk\": 1}\n";
  const Result r = topspin("otg " + file);
  std::remove(file.c_str());
  EXPECT_EQ(r.status, 2) << r.out << r.err;  // some case failed
  std::istringstream lines(r.out);
  std::string a, b;
  std::getline(lines, a);
  std::getline(lines, b);
  EXPECT_EQ(nlohmann::json::parse(a)["result"], "ok");
  EXPECT_NE(nlohmann::json::parse(b)["result"], "ok");
  const Result bad = topspin("otg", "{not json\n");
  EXPECT_EQ(bad.status, 1);
  EXPECT_NE(bad.err.find("otg: line 1"), std::string::npos) << bad.err;
  const Result missing = topspin("otg /nonexistent/cases.jsonl");
  EXPECT_EQ(missing.status, 2);  // a bad argument, checked while parsing
  EXPECT_NE(missing.err.find("File does not exist: /nonexistent/cases.jsonl"), std::string::npos) << missing.err;
  const Result help = topspin("otg --help");
  EXPECT_EQ(help.status, 0);
  EXPECT_NE(help.out.find("topspin otg"), std::string::npos);
}

TEST(RobotCli, DescribesTheNodeTypes) {
  for (const char* type : {"robot/MotionPlanner", "robot/KukaRsi", "robot/KukaEki", "robot/KukaSimulator", "robot/MotionExperiment",
                           "robot/StrokeSweep"}) {
    const Result r = topspin(std::string("describe ") + type);
    EXPECT_EQ(r.status, 0) << type << ": " << r.err;
    EXPECT_NE(r.out.find(type), std::string::npos) << r.out;
  }
  const Result p = topspin("describe robot/MotionPlanner");
  EXPECT_NE(p.out.find("space"), std::string::npos);
  EXPECT_NE(p.out.find("cartesian"), std::string::npos);
}

TEST(RobotCli, RepositoryGraphsValidate) {
  // Every graph of this plugin: graphs/robot_*.yaml and graphs/ch45_*.yaml.
  int n = 0;
  for (const auto& e : std::filesystem::directory_iterator(std::string(TOPSPIN_SOURCE_DIR) + "/graphs")) {
    const std::string name = e.path().filename().string();
    if (e.path().extension() != ".yaml" || (name.rfind("robot_", 0) != 0 && name.rfind("ch45_", 0) != 0)) continue;
    ++n;
    const Result r = topspin("validate " + e.path().string());
    EXPECT_EQ(r.status, 0) << name << ": " << r.out << r.err;
  }
  EXPECT_GE(n, 12);
}

TEST(RobotCli, ARunEndingOnTheControllersStopExits1AsStopped) {
  // graphs/robot_rsi_sim.yaml against a controller whose acceleration limits are a fifth of the
  // planner's: the first stroke breaks them, the controller stops and goes silent, and robot/KukaRsi
  // (end_run_on_stop) ends the run as a safety stop: exit status 1, run.status "stopped", the
  // reason in the summary.
  const std::string summary = std::string(TOPSPIN_BINARY_DIR) + "/tests/robot_nodes_cli_stop_" + std::to_string(::getpid()) + ".json";
  const Result r = topspin("run " + std::string(TOPSPIN_SOURCE_DIR) + "/graphs/robot_rsi_sim.yaml --quiet --log-level off --summary " +
                           summary + " --set nodes.robot.params.listen_port=0 --set nodes.robot.params.end_run_on_stop=true" +
                           " --set 'nodes.controller.params.acceleration_max=[5, 5, 6, 7, 7, 10]'");
  EXPECT_EQ(r.status, 1) << r.out << r.err;
  std::ifstream in(summary);
  ASSERT_TRUE(in.good()) << "no summary: " << r.err;
  const nlohmann::json s = nlohmann::json::parse(in);
  std::remove(summary.c_str());
  EXPECT_EQ(s["run"]["status"], "stopped") << s["run"].dump();
  EXPECT_EQ(s["run"]["exit_code"], 1);
  const std::string reason = s["run"]["reason"];
  EXPECT_NE(reason.find("node 'robot' requested a safety stop: RSI: no datagram from the controller"), std::string::npos) << reason;
  EXPECT_EQ(s["controller"]["status"], "stopped");
  EXPECT_LT(s["planner"]["strokes_completed"].get<int>(), 5);  // the graph plays 5 strokes in 8 s
}


// The number right after `prefix` in the command's output (NaN when missing).
double number_after(const std::string& text, const std::string& prefix) {
  const std::size_t at = text.find(prefix);
  return at == std::string::npos ? NAN : std::stod(text.substr(at + prefix.size()));
}
double yaml_number(const std::string& text, const std::string& key) { return number_after(text, key + ": "); }

TEST(RobotCli, CalibrateEkiFitsTheControllerModelToARecordedRun) {
  // A recorded EKI run against a controller that blends at 35 % of a motion (default 50 %) with
  // 80 % of its acceleration: calibrate-eki replays the recorded commands through the model and
  // finds those values again (docs/robot.md "EKI: the model stroke").
  const std::string dir = std::string(TOPSPIN_BINARY_DIR) + "/tests/robot_nodes_cli_eki_" + std::to_string(::getpid());
  std::filesystem::remove_all(dir);
  const Result run = topspin("run " + std::string(TOPSPIN_SOURCE_DIR) + "/graphs/robot_eki_sim.yaml --quiet --log-level off --out " + dir +
                             " --record --set nodes.robot.params.robot_port=0 --set nodes.controller.params.approximation_fraction=0.35" +
                             " --set nodes.controller.params.acceleration_override=0.8");
  ASSERT_EQ(run.status, 0) << run.err;
  const Result r = topspin("calibrate-eki " + dir + "/recording.mcap");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("settings:\n  eki_model:\n"), std::string::npos) << r.out;
  EXPECT_NEAR(yaml_number(r.out, "approximation_fraction"), 0.35, 0.03) << r.out;
  EXPECT_NEAR(yaml_number(r.out, "acceleration_override"), 0.8, 0.08) << r.out;
  EXPECT_GT(yaml_number(r.out, "velocity_override"), 0.9) << r.out;
  // "before X deg, after Y / Z deg": the fit must shrink the model's error several times.
  const double before = number_after(r.out, "before "), after = number_after(r.out, "after ");
  EXPECT_GT(before, 1.0) << r.out;
  EXPECT_LT(after, 0.25 * before) << r.out;
  // A recording without EKI commands (the RSI graph) and a missing file are refused.
  const std::string rsi = dir + "_rsi";
  std::filesystem::remove_all(rsi);
  ASSERT_EQ(topspin("run " + std::string(TOPSPIN_SOURCE_DIR) + "/graphs/robot_rsi_sim.yaml --quiet --log-level off --duration 1 --out " + rsi +
                    " --record --set nodes.robot.params.listen_port=0").status,
            0);
  const Result none = topspin("calibrate-eki " + rsi + "/recording.mcap");
  EXPECT_EQ(none.status, 2);
  EXPECT_NE(none.err.find("EKI commands"), std::string::npos) << none.err;
  EXPECT_EQ(topspin("calibrate-eki /nonexistent.mcap").status, 2);
  std::filesystem::remove_all(dir);
  std::filesystem::remove_all(rsi);
}

}  // namespace
