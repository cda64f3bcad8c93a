// KR C4 controller simulator; see kuka_sim.h.
#include "topspin/kuka/kuka_sim.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <deque>
#include <limits>
#include <memory>
#include <optional>
#include <stdexcept>

#include "cartesian_correction.h"
#include "topspin/kuka/eki_protocol.h"
#include "topspin/kuka/net.h"
#include "topspin/kuka/ptp_program.h"
#include "topspin/kuka/realtime.h"

namespace topspin::kuka {
namespace {

std::string format(const char* fmt, ...) __attribute__((format(printf, 1, 2)));
std::string format(const char* fmt, ...) {
  char buf[256];
  va_list args;
  va_start(args, fmt);
  std::vsnprintf(buf, sizeof buf, fmt, args);
  va_end(args);
  return buf;
}

// Position, velocity and acceleration monitoring of the commanded axis positions, as the
// controller does every interpolation cycle.
class CommandMonitor {
 public:
  CommandMonitor(const JointLimits& limits, double cycle_s, double tolerance, double quantization_rad)
      : limits_(limits), T_(cycle_s), tol_(tolerance), quant_(quantization_rad) {}

  void reset(const JointVector& q) { prev_ = prev2_ = q; }

  // Appends the violations of q as the next command to `out`; returns how many.
  int check(std::uint64_t cycle, double t, const JointVector& q, std::vector<Violation>& out) {
    int n = 0;
    for (int i = 0; i < 6; ++i) {
      auto add = [&](ViolationKind kind, double value, double limit, const char* what, const char* unit) {
        Violation v;
        v.cycle = cycle;
        v.time_s = t;
        v.kind = kind;
        v.joint = i;
        v.value = value;
        v.limit = limit;
        v.message = format("%s A%d = %.4f %s exceeds %.4f %s (cycle %llu)", what, i + 1, value, unit, limit, unit,
                           static_cast<unsigned long long>(cycle));
        out.push_back(std::move(v));
        ++n;
      };
      if (q[i] < limits_.position_min[i] - 1e-9 || q[i] > limits_.position_max[i] + 1e-9) {
        const double lim = q[i] < limits_.position_min[i] ? limits_.position_min[i] : limits_.position_max[i];
        add(ViolationKind::kPositionLimit, q[i] * kDegPerRad, lim * kDegPerRad, "software limit switch: position", "deg");
      }
      const double v = (q[i] - prev_[i]) / T_;
      const double vmax = limits_.velocity_max[i] * (1 + tol_) + 2 * quant_ / T_;
      max_v_ratio = std::max(max_v_ratio, std::abs(v) / limits_.velocity_max[i]);
      if (std::abs(v) > vmax) add(ViolationKind::kVelocityLimit, std::abs(v) * kDegPerRad, limits_.velocity_max[i] * kDegPerRad, "velocity", "deg/s");
      const double a = (q[i] - 2 * prev_[i] + prev2_[i]) / (T_ * T_);
      const double amax = limits_.acceleration_max[i] * (1 + tol_) + 4 * quant_ / (T_ * T_);
      max_a_ratio = std::max(max_a_ratio, std::abs(a) / limits_.acceleration_max[i]);
      if (std::abs(a) > amax) add(ViolationKind::kAccelerationLimit, std::abs(a) * kDegPerRad, limits_.acceleration_max[i] * kDegPerRad, "acceleration", "deg/s^2");
    }
    return n;
  }
  void commit(const JointVector& q) {
    prev2_ = prev_;
    prev_ = q;
  }
  const JointVector& last() const { return prev_; }
  JointVector velocity() const { return (prev_ - prev2_) / T_; }

  double max_v_ratio = 0, max_a_ratio = 0;

 private:
  JointLimits limits_;
  double T_, tol_, quant_;
  JointVector prev_ = JointVector::Zero(), prev2_ = JointVector::Zero();
};

}  // namespace

const char* to_string(ViolationKind kind) {
  switch (kind) {
    case ViolationKind::kPositionLimit: return "position limit";
    case ViolationKind::kVelocityLimit: return "velocity limit";
    case ViolationKind::kAccelerationLimit: return "acceleration limit";
    case ViolationKind::kCorrectionWindow: return "correction window";
    case ViolationKind::kRsiTimeout: return "RSI timeout";
    case ViolationKind::kUnreachable: return "unreachable";
    case ViolationKind::kProtocol: return "protocol";
  }
  return "unknown";
}

const char* to_string(AsposMode m) {
  switch (m) {
    case AsposMode::kTracking: return "tracking";
    case AsposMode::kFrozen: return "frozen";
    case AsposMode::kAbsent: return "absent";
    case AsposMode::kRounded: return "rounded";
  }
  return "unknown";
}

CyclePeriods::CyclePeriods(const KrC4SimulatorOptions& o)
    : mean_(o.period_s > 0 ? o.period_s : o.cycle_s), jitter_(o.period_jitter_s), rng_(o.period_seed) {}

double CyclePeriods::next() {
  if (jitter_ <= 0) return mean_;
  // Cycle k leaves at k * period + j_k (a clock whose wake-ups jitter, not one whose phase
  // wanders): the interval is period + j_{k+1} - j_k.
  const double u = static_cast<double>(rng_() >> 11) * 0x1.0p-53;  // [0, 1), the same everywhere
  const double j = jitter_ * (2 * u - 1);
  const double interval = mean_ + j - last_jitter_;
  last_jitter_ = j;
  return interval;
}

const std::vector<SimModeParam>& sim_mode_params() {
  using K = SimModeParam::Kind;
  static const std::vector<SimModeParam> params = {
      {"aspos", K::kChoice, "tracking", 0, 0, {"tracking", "frozen", "absent", "rounded"}, "",
       "RSI: what <ASPos> reports: the command applied (a KR C4), the start pose every cycle (frozen), nothing "
       "(absent), or the command rounded to aspos_precision decimals."},
      {"aspos_precision", K::kInteger, "2", 0, 9, {}, "", "RSI, aspos rounded: decimals of <ASPos>."},
      {"period", K::kReal, "0", 0, 0.2, {}, "s",
       "RSI: period of the controller's clock; 0: the interpolation cycle, else within 25 % of it (a PC-based "
       "controller: 0.0039 - 0.0041)."},
      {"period_jitter", K::kReal, "0", 0, 0.05, {}, "s",
       "RSI: uniform jitter +- this of every cycle's time (seeded by period_seed; it does not accumulate), below a quarter of the period."},
      {"period_seed", K::kInteger, "1", 0, 4294967295.0, {}, "", "RSI: seed of the period jitter."},
  };
  return params;
}

void set_sim_mode_param(KrC4SimulatorOptions& o, const std::string& name, const std::string& value) {
  const std::vector<SimModeParam>& ps = sim_mode_params();
  auto it = std::find_if(ps.begin(), ps.end(), [&](const SimModeParam& p) { return p.name == name; });
  if (it == ps.end()) throw std::invalid_argument("unknown controller mode parameter '" + name + "'");
  auto bad = [&](const std::string& why) { throw std::invalid_argument(name + ": '" + value + "' " + why); };
  if (it->kind == SimModeParam::Kind::kChoice) {
    if (std::find(it->choices.begin(), it->choices.end(), value) == it->choices.end()) bad("is not one of tracking, frozen, absent, rounded");
    o.rsi.aspos = value == "frozen" ? AsposMode::kFrozen : value == "absent" ? AsposMode::kAbsent
                  : value == "rounded" ? AsposMode::kRounded : AsposMode::kTracking;
    return;
  }
  double v = 0;
  try {
    std::size_t used = 0;
    v = std::stod(value, &used);
    if (used != value.size()) bad("is not a number");
  } catch (const std::invalid_argument&) {
    bad("is not a number");
  } catch (const std::out_of_range&) {
    bad("is out of range");
  }
  if (!std::isfinite(v) || v < it->min || v > it->max) bad("is outside [" + format("%g", it->min) + ", " + format("%g", it->max) + "]");
  if (it->kind == SimModeParam::Kind::kInteger && v != std::floor(v)) bad("is not an integer");
  if (name == "aspos_precision") o.rsi.aspos_precision = static_cast<int>(v);
  else if (name == "period") o.period_s = v;
  else if (name == "period_jitter") o.period_jitter_s = v;
  else if (name == "period_seed") o.period_seed = static_cast<std::uint64_t>(v);
}

JointVector KrC4SimulatorOptions::default_start_pose() {
  JointVector q;
  q << 0.0, -90.0, 90.0, 0.0, 45.0, 0.0;
  return q * kRadPerDeg;
}

void KrC4SimulatorOptions::validate() const {
  auto bad = [](const std::string& m) { throw std::invalid_argument("KrC4SimulatorOptions: " + m); };
  if (!(cycle_s > 0) || cycle_s > 1) bad("cycle_s must be in (0, 1]");
  domain::validate_joint_limits(limits);
  if (!(limit_tolerance >= 0) || limit_tolerance > 0.1) bad("limit_tolerance must be in [0, 0.1]");
  if (!start_pose.allFinite()) bad("start_pose must be finite");
  for (int i = 0; i < 6; ++i) {
    if (start_pose[i] < limits.position_min[i] || start_pose[i] > limits.position_max[i]) {
      bad("start_pose A" + std::to_string(i + 1) + " is outside the position limits");
    }
  }
  tracking.validate();
  if (!(duration_s >= 0) || !std::isfinite(duration_s)) bad("duration_s must be >= 0");
  if (!std::isfinite(period_s) || (period_s != 0 && std::abs(period_s - cycle_s) > 0.25 * cycle_s))
    bad("period_s must be 0 (the cycle) or within 25 % of cycle_s");
  const double period = period_s > 0 ? period_s : cycle_s;
  if (!(period_jitter_s >= 0) || !(period_jitter_s < 0.25 * period)) bad("period_jitter_s must be in [0, period / 4)");
  if (rsi.aspos_precision < 0 || rsi.aspos_precision > 9) bad("rsi.aspos_precision must be in [0, 9]");
  if (interface == SimInterface::kRsi) {
    rsi.protocol.validate();
    if (rsi.timeout_packets < 1) bad("rsi.timeout_packets must be >= 1");
    if (rsi.ipoc_increment == 0) bad("rsi.ipoc_increment must be > 0");
    if (rsi.protocol.correction_space == CorrectionSpace::kCartesian && !model) bad("Cartesian RSI corrections need a RobotModel");
    for (std::size_t i = 0; i < 6; ++i) {
      if (!(rsi.axiscorr_lower_deg[i] < rsi.axiscorr_upper_deg[i])) bad("rsi.axiscorr_lower_deg must be below axiscorr_upper_deg");
      if (!(rsi.axiscorrmon_max_deg[i] > 0)) bad("rsi.axiscorrmon_max_deg must be > 0");
      if (!(rsi.poscorrmon_max[i] > 0)) bad("rsi.poscorrmon_max must be > 0");
    }
  } else {
    if (!(eki.state_period_s > 0)) bad("eki.state_period_s must be > 0");
    if (!(eki.read_latency_s >= 0)) bad("eki.read_latency_s must be >= 0");
    if (!(eki.approximation_fraction > 0 && eki.approximation_fraction < 1)) bad("eki.approximation_fraction must be in (0, 1)");
    if (!(eki.velocity_override > 0 && eki.velocity_override <= 1)) bad("eki.velocity_override must be in (0, 1]");
    if (!(eki.acceleration_override > 0 && eki.acceleration_override <= 1)) bad("eki.acceleration_override must be in (0, 1]");
    if (eki.max_message_bytes < 64) bad("eki.max_message_bytes must be >= 64");
  }
}

namespace {

struct PendingMessage {
  std::int64_t visible_ns;
  EkiCommand command;
};

// The RSI loop's state between cycles (controller thread, or the caller of step()).
struct RsiLoop {
  std::unique_ptr<RsiCodec> codec;
  bool axis = true;
  bool absolute = true;
  Wire6 start_axis{};
  Wire6 start_cart{};
  Wire6 total{};     // total correction applied (axis: deg; Cartesian: as RKorr)
  Wire6 cmd_cart{};  // commanded Cartesian pose (relative Cartesian mode)
  std::array<char, 8192> rx{};
  std::array<char, 2048> tx{};
  std::uint64_t late_total = 0, late_consecutive = 0;
  bool expecting = false;
  std::uint64_t expected_ipoc = 0;
  bool got = false;
  RsiCorrection reply;
  std::int64_t last_sent_ns = 0;
};

// The EKI program's state between cycles.
struct EkiLoop {
  EkiCodec codec;
  std::unique_ptr<XmlStreamFramer> framer;
  std::int64_t latency_ns = 0;
  std::int64_t state_period_ns = 0;
  std::deque<PendingMessage> buffer;
  std::optional<PtpProgram> program;        // the KRL program's motions (ptp_program.h)
  std::int64_t next_state_ns = 0;
  bool state_grid_set = false;
  std::uint64_t last_seq = 0;
  std::array<char, 4096> rx{};
  std::string message, out;
};

}  // namespace

struct KrC4Simulator::Impl {
  explicit Impl(const KrC4SimulatorOptions& o)
      : options(o),
        follower(o.tracking),
        monitor(o.limits, o.cycle_s, o.limit_tolerance,
                o.interface == SimInterface::kRsi ? 0.5 * std::pow(10.0, -o.rsi.protocol.precision) * kRadPerDeg *
                                                        (o.rsi.protocol.correction_space == CorrectionSpace::kCartesian ? 10.0 : 1.0)
                                                  : 0.0) {}

  KrC4SimulatorOptions options;
  JointFollower follower;
  CommandMonitor monitor;
  std::thread thread;
  std::atomic<bool> stop_requested{false};
  std::atomic<bool> halted{false};

  // Sockets.
  bool sockets_open = false;
  net::UdpSocket rsi_socket;
  net::SocketAddress rsi_client;
  net::TcpListener eki_listener;
  net::TcpStream eki_stream;
  net::UdpSocket eki_udp;
  net::SocketAddress eki_udp_peer;
  bool eki_udp_has_peer = false;

  // Shared with readers.
  mutable std::mutex mutex;
  SimRobotState latest;
  SimReport report;

  // Controller state (thread only, or the caller of step()).
  JointVector q_cmd = JointVector::Zero();
  bool stopped = false;
  std::uint64_t cycle = 0;
  double time_s = 0;
  bool initialised = false;
  bool ended = false;
  std::uint64_t next_step = 0;  // external clock: the next cycle index
  RsiLoop rsi;
  EkiLoop eki;

  void init();  // start pose, follower, monitor, loop state
  void run();
  void run_rsi();
  void run_eki();
  // Records violations; stops when configured. Returns true when the robot stopped.
  bool record(std::vector<Violation>& found, const std::string& stop_message = {});
  // Monitors q, moves the axes, publishes the state. Returns false when a violation stopped it.
  bool step_axes(const JointVector& q, std::uint64_t ipoc);
  void publish(std::uint64_t ipoc);
  void finish(SimStatus status);

  // RSI, one datagram from the sensor: a reply to the expected IPOC that arrived by `deadline`
  // (CLOCK_MONOTONIC ns) is taken for the next cycle; everything else is counted.
  void rsi_take(const net::ReceiveResult& r, std::int64_t arrival, std::int64_t deadline);
  // RSI cycle k: late accounting, correction, monitoring, axes, <Rob>. tick: the cycle's
  // deadline for the overrun count (< 0: external clock, not counted).
  void rsi_cycle(std::uint64_t k, std::int64_t tick);

  // EKI.
  void eki_protocol_error(const std::string& m, bool fatal);
  void eki_accept_message(std::string_view text, std::int64_t now);
  std::optional<JointVector> eki_to_joints(const EkiTarget& t, const JointVector& near);
  void eki_read_network(std::int64_t now);  // internal clock: whatever arrived
  void eki_cycle(std::uint64_t k, std::int64_t now);
};

bool KrC4Simulator::Impl::record(std::vector<Violation>& found, const std::string& stop_message) {
  if (found.empty()) return false;
  std::lock_guard<std::mutex> lock(mutex);
  for (Violation& v : found) report.violations.push_back(std::move(v));
  if (options.stop_on_violation && !stopped) {
    stopped = true;
    halted.store(true);
    report.status = SimStatus::kStopped;
    report.error = stop_message.empty() ? report.violations[report.violations.size() - found.size()].message : stop_message;
  }
  found.clear();
  return stopped;
}

bool KrC4Simulator::Impl::step_axes(const JointVector& q, std::uint64_t ipoc) {
  std::vector<Violation> found;
  JointVector cmd = q;
  if (!stopped) {
    monitor.check(cycle, time_s, cmd, found);
    if (!found.empty()) {
      const bool now_stopped = record(found);
      if (now_stopped) cmd = monitor.last();  // the drives stop: the command freezes
    }
  } else {
    cmd = monitor.last();
  }
  monitor.commit(cmd);
  q_cmd = cmd;
  follower.step(cmd, options.cycle_s);
  publish(ipoc);
  return !stopped;
}

void KrC4Simulator::Impl::publish(std::uint64_t ipoc) {
  SimRobotState s;
  s.time_s = time_s;
  s.cycle = cycle;
  s.ipoc = ipoc;
  s.commanded = q_cmd;
  s.actual = follower.position();
  s.actual_velocity = follower.velocity();
  s.stopped = stopped;
  if (options.model) {
    s.has_pose = true;
    s.flange_in_table = options.model->options().table_from_base * options.model->flange_in_base(s.actual);
    s.tool_in_table = s.flange_in_table * options.model->options().flange_from_tool;
  }
  {
    std::lock_guard<std::mutex> lock(mutex);
    latest = s;
    report.cycles = cycle + 1;
    report.final_commanded = q_cmd;
    report.final_actual = s.actual;
    report.max_velocity_ratio = monitor.max_v_ratio;
    report.max_acceleration_ratio = monitor.max_a_ratio;
  }
  if (options.on_state) options.on_state(s);
}

void KrC4Simulator::Impl::finish(SimStatus status) {
  std::lock_guard<std::mutex> lock(mutex);
  if (report.status == SimStatus::kRunning) report.status = status;
}

void KrC4Simulator::Impl::init() {
  if (initialised) return;
  initialised = true;
  q_cmd = options.start_pose;
  follower.reset(q_cmd);
  monitor.reset(q_cmd);
  if (options.interface == SimInterface::kRsi) {
    const RsiSimOptions& ro = options.rsi;
    rsi.codec = std::make_unique<RsiCodec>(ro.protocol);
    rsi.axis = ro.protocol.correction_space == CorrectionSpace::kAxis;
    rsi.absolute = ro.protocol.correction_mode == CorrectionMode::kAbsolute;
    rsi.start_axis = joints_to_wire(options.start_pose, options.axis_convention);
    if (options.model) rsi.start_cart = detail::flange_pose_to_wire(options.model->flange_in_base(options.start_pose));
    rsi.cmd_cart = rsi.start_cart;
  } else {
    const EkiSimOptions& eo = options.eki;
    eki.framer = std::make_unique<XmlStreamFramer>(eo.max_message_bytes);
    eki.latency_ns = static_cast<std::int64_t>(eo.read_latency_s * 1e9);
    eki.state_period_ns = static_cast<std::int64_t>(eo.state_period_s * 1e9);
    PtpProgramOptions po;
    po.limits = options.limits;
    po.approximation_fraction = eo.approximation_fraction;
    po.velocity_override = eo.velocity_override;
    po.acceleration_override = eo.acceleration_override;
    eki.program.emplace(po);
    eki.program->reset(q_cmd);
  }
}

void KrC4Simulator::Impl::run() {
  (void)try_set_realtime_priority(options.realtime_priority);
  init();
  try {
    if (options.interface == SimInterface::kRsi) run_rsi();
    else run_eki();
  } catch (const std::exception& e) {
    std::lock_guard<std::mutex> lock(mutex);
    report.status = SimStatus::kStopped;
    report.error = std::string("controller thread failed: ") + e.what();
  }
  finish(SimStatus::kFinished);
}

// ------------------------------------------------------------------------------------------ RSI

void KrC4Simulator::Impl::rsi_take(const net::ReceiveResult& r, std::int64_t arrival, std::int64_t deadline) {
  std::lock_guard<std::mutex> lock(mutex);
  if (r.status == net::IoStatus::kTruncated) {
    ++report.malformed_replies;
    report.last_reply_error = "reply of " + std::to_string(r.full_size) + " bytes exceeds the receive buffer";
    return;
  }
  RsiCorrection c;
  RsiResult pr = rsi.codec->parse_sen(std::string_view(rsi.rx.data(), r.size), c);
  if (!pr.ok()) {
    ++report.malformed_replies;
    report.last_reply_error = pr.message;
    return;
  }
  if (rsi.expecting && !rsi.got && c.ipoc == rsi.expected_ipoc && arrival <= deadline) {
    rsi.got = true;
    rsi.reply = c;
  } else {
    ++report.stale_replies;
  }
}

void KrC4Simulator::Impl::run_rsi() {
  const std::int64_t T = static_cast<std::int64_t>(std::llround(options.cycle_s * 1e9));
  const std::int64_t duration_ns = static_cast<std::int64_t>(options.duration_s * 1e9);
  const std::int64_t t0 = monotonic_ns() + 1'000'000;
  rsi.last_sent_ns = t0;
  CyclePeriods periods(options);
  std::int64_t tick = t0, period_ns = T;
  for (std::uint64_t k = 0;; ++k) {
    // Strict clock: cycle k is processed at t0 + k T (T the period: the cycle, or the periods
    // drawn for a controller off it). The sensor has one period from the moment its datagram
    // left; when this (not hard real-time) thread sent it late, the reply may still come after
    // the tick, and the cycle waits for it until sent + T.
    if (k > 0) tick += period_ns;
    const std::int64_t reply_deadline = rsi.expecting ? std::max(tick, rsi.last_sent_ns + period_ns) : tick;
    period_ns = static_cast<std::int64_t>(std::llround(periods.next() * 1e9));  // to cycle k + 1
    // Collect the reply to the previous datagram. A reply counts as on time when the kernel
    // received it before the deadline (its timestamp), even if this thread wakes up late; after
    // the deadline the socket is drained without waiting.
    for (int after_deadline = 0; after_deadline < 64;) {
      const std::int64_t limit = rsi.got || !rsi.expecting ? tick : reply_deadline;
      const std::int64_t left = limit - monotonic_ns();
      if (left <= 0) ++after_deadline;
      net::SocketAddress from;
      net::ReceiveResult r = rsi_socket.receive(rsi.rx, from, left > 0 ? left : 0);
      if (r.status == net::IoStatus::kTimeout) {
        if (monotonic_ns() >= (rsi.got || !rsi.expecting ? tick : reply_deadline)) break;
        continue;
      }
      if (r.status == net::IoStatus::kError) continue;
      const std::int64_t arrival = r.kernel_time_ns != 0 ? r.kernel_time_ns : monotonic_ns();
      rsi_take(r, arrival, reply_deadline);
    }
    if (stop_requested.load(std::memory_order_relaxed)) return;
    time_s = static_cast<double>(k) * options.cycle_s;
    cycle = k;
    if (duration_ns > 0 && static_cast<std::int64_t>(k) * T > duration_ns) return;
    rsi_cycle(k, tick);
  }
}

void KrC4Simulator::Impl::rsi_cycle(std::uint64_t k, std::int64_t tick) {
  const RsiSimOptions& ro = options.rsi;
  const std::int64_t T = static_cast<std::int64_t>(std::llround(options.cycle_s * 1e9));
  JointVector q = q_cmd;
  if (!stopped) {
    if (rsi.expecting) {
      if (rsi.got) {
        rsi.late_consecutive = 0;
        std::lock_guard<std::mutex> lock(mutex);
        ++report.replies_on_time;
      } else {
        ++rsi.late_total;
        ++rsi.late_consecutive;
        std::lock_guard<std::mutex> lock(mutex);
        report.late_replies = rsi.late_total;
      }
      const std::uint64_t count = ro.timeout_counting == TimeoutCounting::kCumulative ? rsi.late_total : rsi.late_consecutive;
      if (count >= static_cast<std::uint64_t>(ro.timeout_packets)) {
        std::vector<Violation> v(1);
        v[0].cycle = k;
        v[0].time_s = time_s;
        v[0].kind = ViolationKind::kRsiTimeout;
        v[0].value = static_cast<double>(count);
        v[0].limit = ro.timeout_packets;
        v[0].message = format("RSI stopped: %llu late sensor replies reached the ETHERNET Timeout of %d", static_cast<unsigned long long>(count), ro.timeout_packets);
        const bool keep = options.stop_on_violation;
        record(v);
        if (!keep) {
          rsi.late_total = 0;
          rsi.late_consecutive = 0;
        }
      }
    }
    if (!stopped && rsi.expecting) {
      // Apply the correction (HOLDON: a missing absolute correction keeps the last value; a
      // missing relative one adds nothing).
      Wire6 inc{};
      if (rsi.got) {
        if (rsi.absolute) rsi.total = rsi.reply.values;
        else inc = rsi.reply.values;
      }
      if (rsi.axis) {
        if (!rsi.absolute) {
          for (std::size_t i = 0; i < 6; ++i) rsi.total[i] += inc[i];
        }
        bool clamped = false;
        for (std::size_t i = 0; i < 6; ++i) {
          const double c = std::clamp(rsi.total[i], ro.axiscorr_lower_deg[i], ro.axiscorr_upper_deg[i]);
          clamped = clamped || c != rsi.total[i];
          rsi.total[i] = c;
        }
        if (clamped) {
          std::lock_guard<std::mutex> lock(mutex);
          ++report.clamped_corrections;
        }
        std::vector<Violation> v;
        for (std::size_t i = 0; i < 6; ++i) {
          if (std::abs(rsi.total[i]) > ro.axiscorrmon_max_deg[i]) {
            Violation x;
            x.cycle = k;
            x.time_s = time_s;
            x.kind = ViolationKind::kCorrectionWindow;
            x.joint = static_cast<int>(i);
            x.value = rsi.total[i];
            x.limit = ro.axiscorrmon_max_deg[i];
            x.message = format("AXISCORRMON: correction A%zu = %.4f deg exceeds MaxA%zu = %.4f deg", i + 1, rsi.total[i], i + 1, ro.axiscorrmon_max_deg[i]);
            v.push_back(std::move(x));
          }
        }
        if (!record(v)) {
          Wire6 cmd;
          for (std::size_t i = 0; i < 6; ++i) cmd[i] = rsi.start_axis[i] + rsi.total[i];
          q = wire_to_joints(cmd, options.axis_convention);
        }
      } else {
        Wire6 pose;
        if (rsi.absolute) {
          pose = detail::apply_cartesian_correction(rsi.start_cart, rsi.total);
        } else {
          pose = detail::apply_cartesian_correction(rsi.cmd_cart, inc);
          rsi.total = detail::cartesian_correction(rsi.start_cart, pose);
        }
        std::vector<Violation> v;
        for (std::size_t i = 0; i < 6; ++i) {
          if (std::abs(rsi.total[i]) > ro.poscorrmon_max[i]) {
            Violation x;
            x.cycle = k;
            x.time_s = time_s;
            x.kind = ViolationKind::kCorrectionWindow;
            x.component = static_cast<int>(i);
            x.value = rsi.total[i];
            x.limit = ro.poscorrmon_max[i];
            x.message = format("Cartesian correction component %zu = %.4f exceeds %.4f", i + 1, rsi.total[i], ro.poscorrmon_max[i]);
            v.push_back(std::move(x));
          }
        }
        if (!record(v)) {
          const domain::IkSolution ik = options.model->inverse_nearest_flange(detail::wire_to_flange_pose(pose), q_cmd);
          if (!ik.ok) {
            std::vector<Violation> u(1);
            u[0].cycle = k;
            u[0].time_s = time_s;
            u[0].kind = ViolationKind::kUnreachable;
            u[0].message = "Cartesian correction not reachable: " + ik.message;
            record(u);
          } else {
            q = ik.q;
            rsi.cmd_cart = pose;
          }
        }
      }
    }
  }
  rsi.got = false;
  step_axes(q, ro.ipoc_start + k * ro.ipoc_increment);

  if (stopped) {
    rsi.expecting = false;
    return;  // RSI is off: no more datagrams, the axes come to rest
  }
  // Send <Rob> for this cycle.
  RsiRobotState s;
  s.ipoc = ro.ipoc_start + k * ro.ipoc_increment;
  s.aipos = joints_to_wire(follower.position(), options.axis_convention);
  s.aspos = ro.aspos == AsposMode::kFrozen ? rsi.start_axis : joints_to_wire(q_cmd, options.axis_convention);
  if (ro.aspos == AsposMode::kRounded) {
    const double scale = std::pow(10.0, ro.aspos_precision);
    for (double& v : s.aspos) v = std::round(v * scale) / scale;
  }
  s.delay = static_cast<std::int64_t>(rsi.late_total);
  s.present = kRobAIPos | kRobDelay | kRobIpoc | (ro.aspos == AsposMode::kAbsent ? 0u : static_cast<unsigned>(kRobASPos));
  if (options.model) {
    s.rist = detail::flange_pose_to_wire(options.model->flange_in_base(follower.position()));
    s.rsol = detail::flange_pose_to_wire(options.model->flange_in_base(q_cmd));
    s.present |= kRobRIst | kRobRSol;
  }
  std::size_t n = 0;
  if (rsi.codec->encode_rob(s, rsi.tx, n).ok() && rsi_socket.send_to(std::span<const char>(rsi.tx.data(), n), rsi_client)) {
    rsi.last_sent_ns = monotonic_ns();
    std::lock_guard<std::mutex> lock(mutex);
    ++report.datagrams_sent;
    if (tick >= 0 && rsi.last_sent_ns - tick > T / 4) ++report.controller_overruns;
  }
  rsi.expecting = true;
  rsi.expected_ipoc = s.ipoc;
}

// ------------------------------------------------------------------------------------------ EKI

void KrC4Simulator::Impl::eki_protocol_error(const std::string& m, bool fatal) {
  std::lock_guard<std::mutex> lock(mutex);
  ++report.eki_bad_messages;
  report.last_eki_error = m;
  if (fatal) {
    Violation v;
    v.cycle = cycle;
    v.time_s = time_s;
    v.kind = ViolationKind::kProtocol;
    v.message = "EKI channel closed: " + m;
    report.violations.push_back(v);
  }
}

void KrC4Simulator::Impl::eki_accept_message(std::string_view text, std::int64_t now) {
  EkiCommand c;
  EkiResult r = eki.codec.parse_command(text, c);
  if (!r.ok) {
    eki_protocol_error(r.message, false);
    return;
  }
  eki.buffer.push_back(PendingMessage{now + eki.latency_ns, std::move(c)});
  std::lock_guard<std::mutex> lock(mutex);
  ++report.eki_messages;
}

// Converts a message target into joint space (IK for Cartesian ones); nullopt stops the program
// like a KRL runtime error.
std::optional<JointVector> KrC4Simulator::Impl::eki_to_joints(const EkiTarget& t, const JointVector& near) {
  if (t.frame == EkiFrame::kAxis) return wire_to_joints(t.values, options.axis_convention);
  if (!options.model) return std::nullopt;
  const domain::IkSolution ik = options.model->inverse_nearest_flange(detail::wire_to_flange_pose(t.values), near);
  if (!ik.ok) return std::nullopt;
  return ik.q;
}

void KrC4Simulator::Impl::eki_read_network(std::int64_t now) {
  if (options.eki.transport == EkiTransport::kTcp) {
    if (!eki_stream.is_open()) {
      eki_stream = eki_listener.accept(0);
      eki.framer->reset();
    }
    while (eki_stream.is_open()) {
      net::ReceiveResult r = eki_stream.receive(eki.rx, 0);
      if (r.status == net::IoStatus::kTimeout) break;
      if (r.status != net::IoStatus::kOk) {
        eki_stream.close();
        break;
      }
      eki.framer->feed(std::string_view(eki.rx.data(), r.size));
      while (eki.framer->next(eki.message)) eki_accept_message(eki.message, now);
      if (eki.framer->failed()) {
        eki_protocol_error(eki.framer->error(), true);
        eki_stream.close();
        break;
      }
    }
  } else {
    for (;;) {
      net::SocketAddress from;
      net::ReceiveResult r = eki_udp.receive(eki.rx, from, 0);
      if (r.status == net::IoStatus::kTimeout || r.status == net::IoStatus::kError) break;
      eki_udp_peer = from;
      eki_udp_has_peer = true;
      if (r.status == net::IoStatus::kTruncated) {
        eki_protocol_error("datagram of " + std::to_string(r.full_size) + " bytes exceeds the EKI buffer", false);
        continue;
      }
      eki_accept_message(std::string_view(eki.rx.data(), r.size), now);
    }
  }
}

void KrC4Simulator::Impl::run_eki() {
  const std::int64_t T = static_cast<std::int64_t>(std::llround(options.cycle_s * 1e9));
  const std::int64_t duration_ns = static_cast<std::int64_t>(options.duration_s * 1e9);
  const std::int64_t t0 = monotonic_ns() + 1'000'000;
  for (std::uint64_t k = 0;; ++k) {
    const std::int64_t deadline = t0 + static_cast<std::int64_t>(k) * T;
    sleep_until_ns(deadline);
    if (stop_requested.load(std::memory_order_relaxed)) return;
    const std::int64_t now = deadline;
    time_s = static_cast<double>(k) * options.cycle_s;
    cycle = k;
    if (duration_ns > 0 && static_cast<std::int64_t>(k) * T > duration_ns) return;
    eki_read_network(now);
    eki_cycle(k, now);
  }
}

void KrC4Simulator::Impl::eki_cycle(std::uint64_t k, std::int64_t now) {
  const EkiSimOptions& eo = options.eki;
  JointVector q = q_cmd;
  if (!stopped) {
    PtpProgram& program = *eki.program;
    if (program.wants_command()) {
      // The program reads the newest visible message; older ones are superseded.
      std::optional<EkiCommand> newest;
      while (!eki.buffer.empty() && eki.buffer.front().visible_ns <= now) {
        if (newest) {
          std::lock_guard<std::mutex> lock(mutex);
          ++report.eki_skipped_messages;
        }
        newest = std::move(eki.buffer.front().command);
        eki.buffer.pop_front();
      }
      if (newest) {
        eki.last_seq = newest->seq;
        JointVector near = program.ik_seed();
        std::vector<PtpProgramTarget> targets;
        for (std::size_t i = 0; i < newest->targets.size(); ++i) {
          const EkiTarget& t = newest->targets[i];
          std::optional<JointVector> qt = eki_to_joints(t, near);
          bool within = qt.has_value();
          if (qt) {
            for (int j = 0; j < 6; ++j) within = within && (*qt)[j] >= options.limits.position_min[j] && (*qt)[j] <= options.limits.position_max[j];
          }
          if (!within) {
            std::vector<Violation> v(1);
            v[0].cycle = k;
            v[0].time_s = time_s;
            v[0].kind = qt ? ViolationKind::kPositionLimit : ViolationKind::kUnreachable;
            v[0].message = format("KRL program stopped: target T%zu of command %llu is %s", i + 1,
                                  static_cast<unsigned long long>(newest->seq), qt ? "beyond the software limit switches" : "not reachable");
            record(v);
            targets.clear();
            break;
          }
          targets.push_back(PtpProgramTarget{*qt, t.approximate, t.velocity_percent / 100.0, t.acceleration_percent / 100.0,
                                             newest->seq, i + 1 == newest->targets.size()});
          near = *qt;
        }
        if (!stopped) program.load(targets);
      }
    }
    if (!stopped) {
      q = program.cycle(now);
      std::lock_guard<std::mutex> lock(mutex);
      report.eki_motions = program.motions();
      report.eki_blends = program.blends();
    }
  }
  step_axes(q, 0);
  {
    std::lock_guard<std::mutex> lock(mutex);
    report.eki_last_seq = eki.last_seq;
    report.eki_done_seq = eki.program->done_seq();
  }

  // Robot state to the PC. External clock: on the grid n * state_period of the caller's clock.
  if (options.clock == SimClock::kExternal && !eki.state_grid_set) {
    eki.state_grid_set = true;
    eki.next_state_ns = eki.state_period_ns > 0 ? ((now + eki.state_period_ns - 1) / eki.state_period_ns) * eki.state_period_ns : now;
  }
  if (now >= eki.next_state_ns) {
    eki.next_state_ns = options.clock == SimClock::kExternal ? eki.next_state_ns + eki.state_period_ns : now + eki.state_period_ns;
    EkiRobotState st;
    st.seq = eki.last_seq;
    st.done = eki.program->done_seq();
    st.moving = eki.program->moving() && !stopped;
    st.blends = eki.program->blends();
    st.axis_act = joints_to_wire(follower.position(), options.axis_convention);
    if (options.model) st.pos_act = detail::flange_pose_to_wire(options.model->flange_in_base(follower.position()));
    eki.out.clear();
    if (eki.codec.encode_state(st, eki.out).ok) {
      bool sent = false;
      if (eo.transport == EkiTransport::kTcp && eki_stream.is_open()) {
        sent = eki_stream.send_all(std::span<const char>(eki.out.data(), eki.out.size()), 0.002);
        if (!sent) eki_stream.close();
      } else if (eo.transport == EkiTransport::kUdp && eki_udp_has_peer) {
        sent = eki_udp.send_to(std::span<const char>(eki.out.data(), eki.out.size()), eki_udp_peer);
      }
      if (sent) {
        std::lock_guard<std::mutex> lock(mutex);
        ++report.eki_states_sent;
      }
    }
  }
}

// ------------------------------------------------------------------------------------ public

KrC4Simulator::KrC4Simulator(KrC4SimulatorOptions options) : options_(std::move(options)) {
  options_.validate();
  impl_ = std::make_unique<Impl>(options_);
}

KrC4Simulator::~KrC4Simulator() { stop(); }

void KrC4Simulator::open() {
  Impl& m = *impl_;
  if (m.sockets_open) return;
  if (options_.interface == SimInterface::kRsi) {
    m.rsi_socket = net::UdpSocket(net::SocketAddress::resolve(options_.rsi.local_address, options_.rsi.local_port));
    m.rsi_client = net::SocketAddress::resolve(options_.rsi.client_address, options_.rsi.client_port);
    rsi_port_ = m.rsi_socket.local_address().port();
  } else if (options_.eki.transport == EkiTransport::kTcp) {
    m.eki_listener = net::TcpListener(net::SocketAddress::resolve(options_.eki.bind_address, options_.eki.port));
    eki_port_ = m.eki_listener.local_address().port();
  } else {
    m.eki_udp = net::UdpSocket(net::SocketAddress::resolve(options_.eki.bind_address, options_.eki.port));
    eki_port_ = m.eki_udp.local_address().port();
  }
  m.sockets_open = true;
}

void KrC4Simulator::start() {
  if (running_.load()) return;
  Impl& m = *impl_;
  open();
  {
    std::lock_guard<std::mutex> lock(m.mutex);
    m.report = SimReport{};
    m.report.status = SimStatus::kRunning;
  }
  m.stop_requested.store(false);
  m.halted.store(false);
  running_.store(true);
  if (options_.clock == SimClock::kExternal) {
    m.init();
    return;
  }
  m.thread = std::thread([this] {
    impl_->run();
    running_.store(false);
  });
}

bool KrC4Simulator::step(double now_s, double reply_timeout_s) {
  if (options_.clock != SimClock::kExternal) throw std::logic_error("KrC4Simulator::step() needs the external clock");
  Impl& m = *impl_;
  if (!running_.load() || m.ended) return false;
  if (m.stop_requested.load()) {
    m.ended = true;
    m.finish(SimStatus::kFinished);
    running_.store(false);
    return false;
  }
  const std::uint64_t k = m.next_step;
  if (options_.duration_s > 0 && static_cast<double>(k) * options_.cycle_s > options_.duration_s + 1e-12) {
    m.ended = true;
    m.finish(SimStatus::kFinished);
    running_.store(false);
    return false;
  }
  m.time_s = now_s;
  m.cycle = k;
  ++m.next_step;
  const std::int64_t now_ns = static_cast<std::int64_t>(std::llround(now_s * 1e9));
  if (options_.interface == SimInterface::kEki) {
    m.eki_cycle(k, now_ns);
    return true;
  }
  m.rsi_cycle(k, -1);
  if (!m.rsi.expecting) return true;  // stopped: no datagram sent
  // Wait for the reply to this cycle's datagram (the client answers from precomputed state).
  const std::int64_t deadline = monotonic_ns() + static_cast<std::int64_t>(std::max(0.0, reply_timeout_s) * 1e9);
  while (!m.rsi.got) {
    const std::int64_t left = deadline - monotonic_ns();
    if (left <= 0) break;
    net::SocketAddress from;
    net::ReceiveResult r = m.rsi_socket.receive(m.rsi.rx, from, left);
    if (r.status == net::IoStatus::kTimeout) break;
    if (r.status == net::IoStatus::kError) continue;
    m.rsi_take(r, 0, std::numeric_limits<std::int64_t>::max());
  }
  return true;
}

bool KrC4Simulator::accept_eki_client(double timeout_s) {
  Impl& m = *impl_;
  if (options_.interface != SimInterface::kEki) return false;
  if (options_.eki.transport == EkiTransport::kUdp) return true;
  if (m.eki_stream.is_open()) return true;
  if (!m.sockets_open) return false;
  m.eki_stream = m.eki_listener.accept(static_cast<std::int64_t>(std::max(0.0, timeout_s) * 1e9));
  if (m.eki.framer) m.eki.framer->reset();
  return m.eki_stream.is_open();
}

bool KrC4Simulator::receive_eki_bytes(std::size_t bytes, double now_s, double timeout_s) {
  if (options_.clock != SimClock::kExternal) throw std::logic_error("KrC4Simulator::receive_eki_bytes() needs the external clock");
  Impl& m = *impl_;
  if (options_.interface != SimInterface::kEki || !m.initialised) return false;
  EkiLoop& eki = m.eki;
  const std::int64_t now = static_cast<std::int64_t>(std::llround(now_s * 1e9));
  const std::int64_t deadline = monotonic_ns() + static_cast<std::int64_t>(std::max(0.0, timeout_s) * 1e9);
  std::size_t got = 0;
  while (got < bytes) {
    const std::int64_t left = deadline - monotonic_ns();
    if (left <= 0) return false;
    if (options_.eki.transport == EkiTransport::kTcp) {
      if (!m.eki_stream.is_open()) return false;
      // Never read past the announced bytes: what follows belongs to a later message.
      const std::size_t want = std::min(bytes - got, eki.rx.size());
      net::ReceiveResult r = m.eki_stream.receive(std::span<char>(eki.rx.data(), want), left);
      if (r.status == net::IoStatus::kTimeout) continue;
      if (r.status != net::IoStatus::kOk) {
        m.eki_stream.close();
        return false;
      }
      got += r.size;
      eki.framer->feed(std::string_view(eki.rx.data(), r.size));
      while (eki.framer->next(eki.message)) m.eki_accept_message(eki.message, now);
      if (eki.framer->failed()) {
        m.eki_protocol_error(eki.framer->error(), true);
        m.eki_stream.close();
        return false;
      }
    } else {
      net::SocketAddress from;
      net::ReceiveResult r = m.eki_udp.receive(eki.rx, from, left);
      if (r.status == net::IoStatus::kTimeout) continue;
      if (r.status == net::IoStatus::kError) continue;
      m.eki_udp_peer = from;
      m.eki_udp_has_peer = true;
      got += r.full_size;
      if (r.status == net::IoStatus::kTruncated) {
        m.eki_protocol_error("datagram of " + std::to_string(r.full_size) + " bytes exceeds the EKI buffer", false);
        continue;
      }
      m.eki_accept_message(std::string_view(eki.rx.data(), r.size), now);
    }
  }
  return true;
}

void KrC4Simulator::stop() {
  Impl& m = *impl_;
  m.stop_requested.store(true);
  if (m.thread.joinable()) m.thread.join();
  if (options_.clock == SimClock::kExternal && running_.load()) {
    m.ended = true;
    m.finish(SimStatus::kFinished);
  }
  m.rsi_socket.close();
  m.eki_stream.close();
  m.eki_listener.close();
  m.eki_udp.close();
  m.sockets_open = false;
  running_.store(false);
}

bool KrC4Simulator::wait(double timeout_s) {
  const std::int64_t deadline = monotonic_ns() + static_cast<std::int64_t>(timeout_s * 1e9);
  while (running_.load()) {
    if (monotonic_ns() > deadline) return false;
    sleep_until_ns(monotonic_ns() + 2'000'000);
  }
  if (impl_->thread.joinable()) impl_->thread.join();
  return true;
}

bool KrC4Simulator::halted() const { return impl_->halted.load(); }

SimRobotState KrC4Simulator::state() const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  return impl_->latest;
}

SimReport KrC4Simulator::report() const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  return impl_->report;
}

}  // namespace topspin::kuka
