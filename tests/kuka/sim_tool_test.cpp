// The topspin-kuka-sim executable: a short RSI run against an RsiClient in this process, with
// the shipped controller-side config files, and its JSON summary; argument errors.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>

#include <nlohmann/json.hpp>

#include "kuka_test_util.h"

using namespace topspin::kuka;
using namespace topspin::kuka::test;

namespace {

const std::string kTool = std::string(TOPSPIN_BINARY_DIR) + "/bin/topspin-kuka-sim";
const std::string kKrl = std::string(TOPSPIN_SOURCE_DIR) + "/plugins/robot/krl/";

int run(const std::string& args, std::string* output = nullptr) {
  const std::string cmd = kTool + " " + args + " 2>&1";
  FILE* p = ::popen(cmd.c_str(), "r");
  if (!p) return -1;
  std::string out;
  char buf[4096];
  while (std::size_t n = std::fread(buf, 1, sizeof buf, p)) out.append(buf, n);
  const int status = ::pclose(p);
  if (output) *output = out;
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

TEST(SimTool, RsiRunWithTheShippedConfigsWritesAJsonSummary) {
  RsiClient client(loopback_client_options());
  client.start();
  const std::string json_path = std::string(TOPSPIN_BINARY_DIR) + "/kuka_sim_tool_test.json";
  std::remove(json_path.c_str());
  std::string out;
  const int rc = run("--interface rsi --rsi-context " + kKrl + "TopspinRsi.rsi.xml --rsi-client 127.0.0.1:" +
                         std::to_string(client.local_port()) + " --duration 0.6 --summary-json " + json_path,
                     &out);
  client.stop();
  ASSERT_EQ(rc, 0) << out;
  std::ifstream f(json_path);
  ASSERT_TRUE(f) << out;
  const nlohmann::json j = nlohmann::json::parse(f);
  EXPECT_EQ(j["interface"], "rsi");
  EXPECT_EQ(j["status"], "finished");
  EXPECT_GE(j["cycles"].get<int>(), 140);
  EXPECT_EQ(j["rsi"]["late_replies"].get<int>(), 0);
  EXPECT_EQ(j["rsi"]["timeout_packets"].get<int>(), 100);  // from the shipped context
  EXPECT_GE(j["rsi"]["replies_on_time"].get<int>(), 140);
  EXPECT_TRUE(j["violations"].empty());
  EXPECT_DOUBLE_EQ(j["final_commanded_deg"][1].get<double>(), -90.0);
  EXPECT_GE(client.stats().cycles, 140u);
}

TEST(SimTool, ReportsTheTimeoutAsAViolationWithExitCode3) {
  // Nobody answers: RSI stops after the Timeout of 10 late replies.
  std::string out;
  const int rc = run("--interface rsi --rsi-client 127.0.0.1:9 --timeout 10 --duration 0.3", &out);
  EXPECT_EQ(rc, 3) << out;
  const std::size_t brace = out.find('{');
  ASSERT_NE(brace, std::string::npos) << out;
  const nlohmann::json j = nlohmann::json::parse(out.substr(brace));
  EXPECT_EQ(j["status"], "stopped");
  ASSERT_EQ(j["violations"].size(), 1u);
  EXPECT_EQ(j["violations"][0]["kind"], "RSI timeout");
  EXPECT_EQ(j["rsi"]["late_replies"].get<int>(), 10);
}

// A controller unlike ours from the command line: no <ASPos>, a 4.1 ms period with jitter. The
// client streams a smooth swing through it: its verdict is "not tracking", nothing is refused,
// and the datagrams come at the tool's period.
TEST(SimTool, ControllerModesFromFlags) {
  RsiClient client(loopback_client_options());
  client.start();
  std::int64_t first_ns = 0;
  std::uint64_t first_cycle = 0;
  std::atomic<bool> stop{false};
  std::thread watch([&] {
    while (!stop.load() && first_ns == 0) {
      const RsiCycleState s = client.state();
      if (s.valid) {
        first_ns = s.arrival_ns;
        first_cycle = s.cycle;
      }
      std::this_thread::sleep_for(std::chrono::microseconds(200));
    }
  });
  const JointVector start = KrC4SimulatorOptions::default_start_pose();
  JointVector amplitude;
  amplitude << 0.2, 0.1, -0.1, 0.3, -0.2, 0.4;
  TrajectoryStreamer streamer(client, cosine_swing(start, amplitude, 1.5), /*lookahead=*/40);
  const std::string json_path = std::string(TOPSPIN_BINARY_DIR) + "/kuka_sim_tool_modes_test.json";
  std::remove(json_path.c_str());
  std::string out;
  const int rc = run("--interface rsi --aspos absent --period 0.0041 --period-jitter 0.0002 --period-seed 3 --rsi-client 127.0.0.1:" +
                         std::to_string(client.local_port()) + " --duration 0.8 --summary-json " + json_path,
                     &out);
  streamer.stop();
  stop.store(true);
  watch.join();
  const RsiCycleState last = client.state();
  client.stop();
  const RsiClientStats st = client.stats();
  std::ifstream f(json_path);
  ASSERT_TRUE(f) << out;
  const nlohmann::json j = nlohmann::json::parse(f);
  if (std::string why; j["rsi"]["late_replies"].get<int>() > 0 && host_stalled(st, j["rsi"]["late_replies"].get<std::uint64_t>(), &why))
    GTEST_SKIP() << why;
  ASSERT_EQ(rc, 0) << out;
  EXPECT_EQ(j["rsi"]["aspos"], "absent");
  EXPECT_DOUBLE_EQ(j["rsi"]["period_s"].get<double>(), 0.0041);
  EXPECT_DOUBLE_EQ(j["rsi"]["period_jitter_s"].get<double>(), 0.0002);
  EXPECT_TRUE(j["violations"].empty()) << j["violations"].dump();
  EXPECT_EQ(st.aspos_tracking, AsposTracking::kNotTracking);
  EXPECT_EQ(st.malformed_datagrams, 0u);
  EXPECT_EQ(st.refused_setpoints, 0u);
  EXPECT_EQ(streamer.refused(), 0);
  EXPECT_GT(j["max_velocity_ratio"].get<double>(), 0.02);  // it moved
  ASSERT_GT(last.cycle, first_cycle + 100);
  const double mean_period = static_cast<double>(last.arrival_ns - first_ns) * 1e-9 / static_cast<double>(last.cycle - first_cycle);
  EXPECT_NEAR(mean_period, 0.0041, 0.00005);
}

TEST(SimTool, RefusesBadControllerModes) {
  std::string out;
  EXPECT_EQ(run("--aspos sometimes", &out), 2);
  EXPECT_NE(out.find("--aspos"), std::string::npos) << out;
  EXPECT_EQ(run("--period 0.006 --duration 0.1", &out), 2);
  EXPECT_NE(out.find("within 25 %"), std::string::npos) << out;
  EXPECT_EQ(run("--aspos-precision 2.5", &out), 2);
  EXPECT_NE(out.find("not an integer"), std::string::npos) << out;
  EXPECT_EQ(run("--help", &out), 0);
  for (const char* flag : {"--aspos ", "--aspos-precision", "--period ", "--period-jitter", "--period-seed"})
    EXPECT_NE(out.find(flag), std::string::npos) << flag << "\n" << out;
}

TEST(SimTool, RefusesBadArguments) {
  std::string out;
  EXPECT_EQ(run("--interface abb", &out), 2);
  EXPECT_NE(out.find("--interface must be rsi or eki"), std::string::npos) << out;
  EXPECT_EQ(run("--duration -1", &out), 2);
  EXPECT_EQ(run("--start-pose 1,2,3", &out), 2);
  EXPECT_NE(out.find("6 comma-separated"), std::string::npos) << out;
  EXPECT_EQ(run("--start-pose 0,-90,90,0,130,0", &out), 2);  // A5 beyond +-120 deg
  EXPECT_NE(out.find("A5"), std::string::npos) << out;
  EXPECT_EQ(run("--rsi-context /nonexistent.xml", &out), 2);
  EXPECT_NE(out.find("/nonexistent.xml"), std::string::npos) << out;
  EXPECT_EQ(run("--help", &out), 0);
  EXPECT_NE(out.find("--rsi-ethernet-config"), std::string::npos);
}

}  // namespace
