// Soak test of the RSI loop: the RSI client streams a smooth trajectory to the KR C4 simulator
// over loopback for a bounded time (20 s in the suite; 10 minutes with TOPSPIN_LONG_TESTS=1;
// TOPSPIN_KUKA_SOAK_S overrides) and must keep 0 missed cycles and 0 violations. Prints the
// reply-time histogram (arrival -> send, kernel receive time stamp to sendto return).
#include <gtest/gtest.h>

#include <sys/mman.h>

#include <cstdio>
#include <cstdlib>
#include <string>

#include "kuka_test_util.h"

using namespace topspin::kuka;
using namespace topspin::kuka::test;

namespace {

double soak_seconds() {
  if (const char* s = std::getenv("TOPSPIN_KUKA_SOAK_S")) return std::atof(s);
  if (const char* l = std::getenv("TOPSPIN_LONG_TESTS"); l && std::string(l) == "1") return 600.0;
  return 20.0;
}

TEST(RsiSoak, ZeroMissedCyclesAt250Hz) {
  const double seconds = soak_seconds();
  ASSERT_GT(seconds, 0.0);
  ::mlockall(MCL_CURRENT | MCL_FUTURE);  // no page faults on the real-time path (best effort)
  RsiClientOptions co = loopback_client_options();
  co.realtime_priority = 50;  // used when the process may (CAP_SYS_NICE / rtprio limit)
  RsiClient client(co);
  client.start();
  KrC4SimulatorOptions so = loopback_sim_options(client.local_port());
  so.realtime_priority = 50;
  KrC4Simulator sim(so);
  sim.start();
  JointVector amplitude;
  amplitude << 40, 20, -25, 60, -30, 90;
  amplitude *= kRadPerDeg;
  // A 0.25 Hz swing of every axis, repeated for the whole run.
  // 48 cycles (192 ms) of lookahead, SCHED_FIFO below the RSI threads.
  TrajectoryStreamer streamer(client, cosine_swing(so.start_pose, amplitude, 0.25), 48, 0.004, 40);
  const std::uint64_t cycles = static_cast<std::uint64_t>(seconds * 250.0);
  // (Polls lock-free state only: no mutex shared with the real-time threads.)
  const bool reached = wait_until([&] { return client.state().cycle >= cycles || sim.halted() || !sim.running(); }, seconds * 1.5 + 5);
  streamer.stop();
  sim.stop();
  client.stop();
  const RsiClientStats st = client.stats();
  const SimReport rep = sim.report();
  const LatencySummary& h = st.reply_time;
  std::printf("RSI soak: %.0f s, %llu cycles, missed %llu, held %llu, refused %llu, controller overruns %llu\n", seconds,
              static_cast<unsigned long long>(st.cycles), static_cast<unsigned long long>(st.missed_cycles),
              static_cast<unsigned long long>(st.held_cycles), static_cast<unsigned long long>(st.refused_setpoints),
              static_cast<unsigned long long>(rep.controller_overruns));
  std::printf("processing (wake-up -> sendto): p50 %.0f us, p99 %.0f us, max %.1f us; realtime: %s\n", st.processing_time.p50_us, st.processing_time.p99_us, st.processing_time.max_us, st.realtime_error.empty() ? "SCHED_FIFO 50" : st.realtime_error.c_str());
  std::printf("reply time (kernel arrival -> sendto): p50 %.0f us, p99 %.0f us, p99.9 %.0f us, max %.1f us, mean %.1f us, over 100 us: %llu of %llu\n",
              h.p50_us, h.p99_us, h.p999_us, h.max_us, h.mean_us, static_cast<unsigned long long>(h.over_budget),
              static_cast<unsigned long long>(h.count));
  std::printf("wake-up latency (arrival -> RSI thread running): max %.1f us, host stalls: %llu\n",
              st.max_wakeup_latency_us, static_cast<unsigned long long>(st.host_stalls));
  {
    const LatencyHistogram& hist = client.reply_histogram();
    const int edges[] = {0, 10, 20, 30, 50, 75, 100, 150, 200, 300, 500, 1000, 2000, 4000, LatencyHistogram::kBins + 1};
    std::printf("reply-time histogram (us: count):");
    for (std::size_t b = 0; b + 1 < std::size(edges); ++b) {
      std::uint64_t n = 0;
      for (int i = edges[b]; i < edges[b + 1] && i <= LatencyHistogram::kBins; ++i) n += hist.bin(i);
      if (b + 2 == std::size(edges)) std::printf(" [%d, inf): %llu", edges[b], static_cast<unsigned long long>(n));
      else std::printf(" [%d, %d): %llu", edges[b], edges[b + 1], static_cast<unsigned long long>(n));
    }
    std::printf("\n");
  }
  if (rep.late_replies > 0 && host_stalled(st, rep.late_replies, nullptr)) {
    // The host did not run the SCHED_FIFO thread in time after a datagram arrived
    // (e.g. a non-preemptible kernel on shared vCPUs): the late reply is not the client's doing.
    // Report the run as not applicable (at speed the controller has stopped the robot, as a KR C4
    // would; at rest a held correction does no harm).
    GTEST_SKIP() << "host scheduling stall (wake-up up to " << st.max_wakeup_latency_us / 1000.0 << " ms of the 4 ms cycle) after "
                 << st.cycles << " cycles; client processing max " << st.processing_time.max_us
                 << " us. This machine cannot hold a 4 ms real-time loop; run on a PREEMPT_RT host.";
  }
  EXPECT_TRUE(reached) << "only " << st.cycles << " cycles";
  EXPECT_GE(st.cycles, cycles);
  EXPECT_EQ(st.missed_cycles, 0u);
  EXPECT_EQ(rep.late_replies, 0u);
  EXPECT_EQ(rep.violations.size(), 0u) << (rep.violations.empty() ? "" : rep.violations[0].message);
  EXPECT_EQ(st.refused_setpoints, 0u);
  // Holding only while the streamer starts (a hold later would have braked the arm and the
  // resumed trajectory would have been refused).
  EXPECT_LE(st.held_cycles, 25u);
  EXPECT_EQ(st.sessions, 1u);
}

}  // namespace
