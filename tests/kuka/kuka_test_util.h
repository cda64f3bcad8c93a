// Helpers for the KUKA loopback tests: a trajectory streamer that feeds an RsiClient with
// segments aligned to the controller's IPOC (what the future robot/KukaRsi node will do), and a
// raw RSI "sensor" that answers a simulator without any of the client's checks.
#pragma once

#include <atomic>
#include <chrono>
#include <cmath>
#include <functional>
#include <string>
#include <thread>
#include <vector>

#include "topspin/kuka/kuka_sim.h"
#include "topspin/kuka/net.h"
#include "topspin/kuka/realtime.h"
#include "topspin/kuka/rsi_client.h"

namespace topspin::kuka::test {

// q(t) for t >= 0 seconds since the session start.
using Trajectory = std::function<JointVector(double t)>;

// Each time the client reports a new cycle, submits the next `lookahead` commands of the
// trajectory (t = cycle index * T relative to the session's first IPOC).
class TrajectoryStreamer {
 public:
  // realtime_priority > 0: SCHED_FIFO for the streaming thread (best effort), so a loaded host
  // does not starve the planner stand-in for longer than the lookahead.
  TrajectoryStreamer(RsiClient& client, Trajectory trajectory, int lookahead = 8, double cycle_s = 0.004, int realtime_priority = 0)
      : client_(client), trajectory_(std::move(trajectory)), lookahead_(lookahead), cycle_s_(cycle_s) {
    thread_ = std::thread([this, realtime_priority] {
      (void)try_set_realtime_priority(realtime_priority);
      run();
    });
  }
  ~TrajectoryStreamer() { stop(); }
  void stop() {
    stop_.store(true);
    if (thread_.joinable()) thread_.join();
  }
  int refused() const { return refused_.load(); }
  int submitted() const { return submitted_.load(); }

 private:
  void run() {
    std::uint64_t last_ipoc = 0;
    const std::uint64_t inc = client_.options().ipoc_increment;
    while (!stop_.load()) {
      const RsiCycleState s = client_.state();
      if (!s.valid || s.ipoc == last_ipoc) {
        std::this_thread::sleep_for(std::chrono::microseconds(300));
        continue;
      }
      const std::uint64_t first_ipoc = s.first_ipoc;
      last_ipoc = s.ipoc;
      SetpointSegment seg;
      seg.first_ipoc = s.ipoc + inc;
      for (int i = 0; i < lookahead_; ++i) {
        const double t = static_cast<double>((seg.first_ipoc - first_ipoc) / inc + static_cast<std::uint64_t>(i)) * cycle_s_;
        seg.points.push_back(trajectory_(t));
      }
      if (!client_.submit_segment(seg).accepted) refused_.fetch_add(1);
      submitted_.fetch_add(1);
    }
  }

  RsiClient& client_;
  Trajectory trajectory_;
  int lookahead_;
  double cycle_s_;
  std::atomic<bool> stop_{false};
  std::atomic<int> refused_{0};
  std::atomic<int> submitted_{0};
  std::thread thread_;
};

// A smooth joint trajectory from `start`: every axis swings by amplitude_i * (1 - cos(2 pi f t))/2.
inline Trajectory cosine_swing(const JointVector& start, const JointVector& amplitude, double frequency_hz) {
  return [=](double t) -> JointVector {
    return start + amplitude * (0.5 * (1.0 - std::cos(2.0 * 3.14159265358979323846 * frequency_hz * t)));
  };
}

// Answers every <Rob> datagram of a simulator with a correction chosen by `correction(ipoc,
// cycle, rob)` after `delay_s`, with no checks at all (to provoke the controller's reactions).
class RawSensor {
 public:
  using CorrectionFn = std::function<Wire6(std::uint64_t cycle, const RsiRobotState& rob)>;
  RawSensor(RsiProtocolOptions protocol, CorrectionFn correction, double delay_s = 0.0, int answer_every = 1)
      : codec_(protocol), correction_(std::move(correction)), delay_s_(delay_s), answer_every_(answer_every),
        socket_(net::SocketAddress::resolve("127.0.0.1", 0)) {
    thread_ = std::thread([this] { run(); });
  }
  ~RawSensor() {
    stop_.store(true);
    if (thread_.joinable()) thread_.join();
  }
  std::uint16_t port() const { return socket_.local_address().port(); }
  std::uint64_t received() const { return received_.load(); }
  std::int64_t last_delay() const { return last_delay_.load(); }
  bool delay_monotonic() const { return delay_monotonic_.load(); }

 private:
  void run() {
    std::array<char, 8192> rx;
    std::array<char, 1024> tx;
    std::uint64_t cycle = 0;
    std::int64_t prev_delay = 0;
    while (!stop_.load()) {
      net::SocketAddress from;
      net::ReceiveResult r = socket_.receive(rx, from, 20'000'000);
      if (r.status != net::IoStatus::kOk) continue;
      RsiRobotState rob;
      if (!codec_.parse_rob(std::string_view(rx.data(), r.size), rob).ok()) continue;
      received_.fetch_add(1);
      if (rob.delay < prev_delay) delay_monotonic_.store(false);
      prev_delay = rob.delay;
      last_delay_.store(rob.delay);
      const std::uint64_t c = cycle++;
      if (answer_every_ > 1 && c % static_cast<std::uint64_t>(answer_every_) != 0) continue;
      if (delay_s_ > 0) sleep_until_ns(monotonic_ns() + static_cast<std::int64_t>(delay_s_ * 1e9));
      RsiCorrection corr;
      corr.values = correction_(c, rob);
      corr.ipoc = rob.ipoc;
      std::size_t n = 0;
      if (codec_.encode_sen(corr, tx, n).ok()) socket_.send_to(std::span<const char>(tx.data(), n), from);
    }
  }

  RsiCodec codec_;
  CorrectionFn correction_;
  double delay_s_;
  int answer_every_;
  net::UdpSocket socket_;
  std::atomic<bool> stop_{false};
  std::atomic<std::uint64_t> received_{0};
  std::atomic<std::int64_t> last_delay_{0};
  std::atomic<bool> delay_monotonic_{true};
  std::thread thread_;
};

inline RsiClientOptions loopback_client_options() {
  RsiClientOptions o;
  o.listen_address = "127.0.0.1";
  o.listen_port = 0;
  o.controller_address = "127.0.0.1";
  o.guard.limits = domain::kr6r900sixx_joint_limits();
  o.realtime_priority = 50;  // best effort: SCHED_FIFO when the process may
  return o;
}

inline KrC4SimulatorOptions loopback_sim_options(std::uint16_t client_port) {
  KrC4SimulatorOptions o;
  o.interface = SimInterface::kRsi;
  o.rsi.client_address = "127.0.0.1";
  o.rsi.client_port = client_port;
  o.rsi.local_address = "127.0.0.1";
  o.rsi.local_port = 0;
  o.model = std::make_shared<const domain::RobotModel>(domain::kr6r900sixx_default_options());
  o.realtime_priority = 50;
  return o;
}

// True when the client saw the host fail to run its thread in time after a datagram's arrival
// (RsiClientStats::host_stalls: a late reply that is not the client's doing, e.g. a
// non-preemptible kernel on shared vCPUs). Tests that need a real-time host skip with this
// explanation instead of failing.
// Only when every late reply the controller counted is explained by such a stall.
inline bool host_stalled(const RsiClientStats& st, std::uint64_t late_replies, std::string* why) {
  if (st.host_stalls == 0 || late_replies > st.host_stalls) return false;
  if (why) {
    *why = "host scheduling stall: the RSI thread ran " + std::to_string(st.max_wakeup_latency_us / 1000.0) +
           " ms after a datagram arrived (cycle 4 ms); this machine cannot hold a 4 ms real-time loop";
  }
  return true;
}

// Sleeps in small steps until `done()` or `timeout_s`.
inline bool wait_until(const std::function<bool()>& done, double timeout_s) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (std::chrono::steady_clock::now() < end) {
    if (done()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  return done();
}

// Waits until the client has run `cycles` controller cycles, or the controller stopped first.
inline bool ran_cycles(const RsiClient& client, const KrC4Simulator& sim, std::uint64_t cycles, double timeout_s = 10.0) {
  wait_until([&] { return client.state().cycle >= cycles || sim.report().status == SimStatus::kStopped; }, timeout_s);
  return client.state().cycle >= cycles;
}

}  // namespace topspin::kuka::test

// In a test body: runs until `cycles` controller cycles. A controller that stopped early is a
// failure naming its error - unless every late reply is explained by a measured host stall (the
// KR C4 holds the last correction for a late cycle, which for a moving robot is an acceleration
// step of its own), in which case the test is skipped with the reason, like the soak tests.
#define TOPSPIN_RUN_CYCLES_OR_SKIP_ON_HOST_STALL(client, sim, cycles)                                          \
  do {                                                                                                          \
    if (!::topspin::kuka::test::ran_cycles((client), (sim), (cycles))) {                                        \
      const auto report_ = (sim).report();                                                                      \
      /* The client counts a stall when its delayed thread finally runs, which can be after the */            \
      /* controller has already stopped on the late reply: give it that moment (bounded). */                  \
      if (report_.late_replies > 0)                                                                             \
        ::topspin::kuka::test::wait_until(                                                                      \
            [&] { return (client).stats().host_stalls >= report_.late_replies; }, 0.5);                        \
      if (std::string why_; report_.late_replies > 0 &&                                                         \
                            ::topspin::kuka::test::host_stalled((client).stats(), report_.late_replies, &why_)) \
        GTEST_SKIP() << why_;                                                                                   \
      FAIL() << "only " << (client).state().cycle << " of " << (cycles) << " cycles: " << report_.error        \
             << " (late replies " << report_.late_replies << ", client: host stalls " << (client).stats().host_stalls \
             << ", held cycles " << (client).stats().held_cycles << ", max wake-up "                                 \
             << (client).stats().max_wakeup_latency_us << " us)";                                                    \
    }                                                                                                           \
  } while (0)
