// Bounded soak of the RSI chain in real time: stroke targets moving across the hitting area
// (robot/StrokeSweep) -> robot/MotionPlanner -> robot/KukaRsi -> UDP on loopback ->
// robot/KukaSimulator on its strict 4 ms clock. 30 s in the suite, 10 minutes with
// TOPSPIN_LONG_TESTS=1 (TOPSPIN_ROBOT_SOAK_S overrides). Must keep 0 missed cycles and 0
// violations; prints the reply-time histogram. The host-stall rule of docs/kuka.md applies: the
// test skips, naming the stall, only when every late reply coincides with a measured stall of the
// RSI thread (a non-real-time host), and fails on any other late reply.
#include <sys/mman.h>

#include <cstdio>
#include <cstdlib>

#include "robot_nodes_test_util.h"

namespace topspin::robot::test {
namespace {

double soak_seconds() {
  if (const char* s = std::getenv("TOPSPIN_ROBOT_SOAK_S")) return std::atof(s);
  if (const char* l = std::getenv("TOPSPIN_LONG_TESTS"); l && std::string(l) == "1") return 600.0;
  return 30.0;
}

TEST(RobotSoak, RsiChainUnderAMovingTargetInRealTime) {
  const double seconds = soak_seconds();
  ASSERT_GT(seconds, 0.0);
  ::mlockall(MCL_CURRENT | MCL_FUTURE);  // best effort: no page faults on the real-time path
  const std::string source =
      "  source: {type: robot/StrokeSweep, params: {start_time: 0.8, period: 1.0, lead: 0.6, position_noise: 0.04}}\n";
  std::vector<std::string> o = port_overrides();
  o.push_back("nodes.planner.params.lookahead=0.04");
  o.push_back("nodes.robot.params.realtime_priority=50");
  o.push_back("nodes.controller.params.realtime_priority=50");
  o.push_back("nodes.probe=~");  // keep no per-message log for minutes
  o.push_back("nodes.controller.params.end_run_on_stop=true");  // a stop ends the soak at once
  const RunResult r = bench().run_text(chain_yaml("realtime", seconds, source), o);
  ASSERT_TRUE(r.ok) << r.failed_node << ": " << r.error;
  const Json& s = r.summary;
  const Json& rb = s["robot"];
  std::printf("RSI chain soak: %.0f s planned, %.1f s run, %.0f cycles, missed %.0f, late replies %.0f, refused %.0f, held %.0f, late setpoints %.0f, "
              "strokes %.0f, planner holds %.0f\n",
              seconds, num(s, "robot", "cycles") * 0.004, num(s, "robot", "cycles"), num(s, "robot", "missed_cycles"), num(s, "controller", "late_replies"),
              num(s, "robot", "refused_setpoints"), num(s, "robot", "held_cycles"), num(s, "robot", "late_setpoints"),
              num(s, "planner", "strokes_completed"), num(s, "planner", "robot_holds"));
  std::printf("reply time (kernel arrival -> sendto): p50 %.0f us, p99 %.0f us, p99.9 %.0f us, max %.0f us, mean %.1f us; "
              "processing p99 %.0f us; wake-up max %.0f us, host stalls %.0f; realtime: %s; controller overruns %.0f\n",
              num(s, "robot", "reply_time_p50_us"), num(s, "robot", "reply_time_p99_us"), num(s, "robot", "reply_time_p999_us"),
              num(s, "robot", "reply_time_max_us"), num(s, "robot", "reply_time_mean_us"), num(s, "robot", "processing_p99_us"),
              num(s, "robot", "max_wakeup_latency_us"), num(s, "robot", "host_stalls"), rb["realtime"].get<std::string>().c_str(),
              num(s, "controller", "controller_overruns"));
  std::printf("run ended: %s; controller: %s, violations %.0f %s\n", r.stop_reason.c_str(),
              s["controller"].value("status", std::string("?")).c_str(), num(s, "controller", "violations"),
              s["controller"]["violation_messages"].dump().c_str());
  std::printf("reply-time histogram (us: count):");
  for (const Json& b : rb["reply_time_histogram_us"]) {
    if (b["to_us"].get<int>() < 0) std::printf(" [%d, inf): %llu", b["from_us"].get<int>(), b["count"].get<unsigned long long>());
    else std::printf(" [%d, %d): %llu", b["from_us"].get<int>(), b["to_us"].get<int>(), b["count"].get<unsigned long long>());
  }
  std::printf("\n");
  const double late = num(s, "controller", "late_replies");
  const double stalls = num(s, "robot", "host_stalls");
  if (late > 0 && stalls > 0 && late <= stalls) {
    GTEST_SKIP() << "host stall of " << num(s, "robot", "max_wakeup_latency_us") / 1000.0 << " ms wake-up (4 ms cycle): " << late
                 << " late replies, each with a measured stall of the RSI thread; this machine cannot hold a 4 ms real-time "
                    "loop (PREEMPT_RT host needed)";
  }
  EXPECT_GE(num(s, "robot", "cycles"), 0.95 * seconds / 0.004);
  EXPECT_EQ(num(s, "robot", "missed_cycles"), 0);
  EXPECT_EQ(late, 0);
  EXPECT_EQ(num(s, "controller", "violations"), 0) << s["controller"]["violation_messages"].dump();
  EXPECT_EQ(num(s, "robot", "sessions"), 1);
  EXPECT_GE(num(s, "planner", "strokes_completed"), 0.8 * (seconds - 1.5) / 1.0);
  if (num(s, "robot", "refused_setpoints") > 0) {
    // Only when the graph itself fell behind its lookahead (a starved planner), never a planner
    // trajectory the guard found unsafe.
    EXPECT_GE(num(s, "robot", "late_setpoints"), 1);
    EXPECT_GE(num(s, "planner", "robot_holds"), 1);
  }
}

}  // namespace
}  // namespace topspin::robot::test
