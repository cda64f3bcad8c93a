// RSI client; see rsi_client.h.
#include "topspin/kuka/rsi_client.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <cstring>
#include <limits>
#include <stdexcept>

#include "cartesian_correction.h"
#include "topspin/kuka/realtime.h"

namespace topspin::kuka {
namespace {

struct RawSegment {
  std::uint64_t first_ipoc = 0;
  std::uint32_t count = 0;
  double q[kMaxSegmentPoints][6] = {};
};

struct RawState {
  bool valid = false;
  bool holding = false;
  bool aspos_present = false;
  int aspos_tracking = 0;
  std::uint64_t session = 0, ipoc = 0, first_ipoc = 0, cycle = 0;
  std::int64_t arrival_ns = 0, delay = 0;
  double actual[6], commanded[6], aspos[6], start[6], sent[6], sent_velocity[6], sent_acceleration[6];
  double rist[6], rsol[6];
};

struct RawEvent {
  RsiEventKind kind = RsiEventKind::kSessionStarted;
  std::uint64_t ipoc = 0;
  std::int64_t time_ns = 0;
  GuardVerdict verdict = GuardVerdict::kOk;
  int joint = -1;
  double value = 0, limit = 0;
  char message[200] = {};
};

void to_raw(const JointVector& v, double* out) {
  for (int i = 0; i < 6; ++i) out[i] = v[i];
}
JointVector from_raw(const double* in) {
  JointVector v;
  for (int i = 0; i < 6; ++i) v[i] = in[i];
  return v;
}

}  // namespace

const char* to_string(RsiEventKind kind) {
  switch (kind) {
    case RsiEventKind::kSessionStarted: return "session started";
    case RsiEventKind::kSessionEnded: return "session ended";
    case RsiEventKind::kMalformedDatagram: return "malformed datagram";
    case RsiEventKind::kOversizedDatagram: return "oversized datagram";
    case RsiEventKind::kUnknownSender: return "unknown sender";
    case RsiEventKind::kIpocNotIncreasing: return "IPOC not increasing";
    case RsiEventKind::kIpocGap: return "IPOC gap";
    case RsiEventKind::kControllerReportedLate: return "controller reported late replies";
    case RsiEventKind::kSegmentRefused: return "segment refused";
    case RsiEventKind::kCommandRefused: return "command refused";
    case RsiEventKind::kHoldStarted: return "hold started";
    case RsiEventKind::kHoldEnded: return "hold ended";
    case RsiEventKind::kSendFailed: return "send failed";
    case RsiEventKind::kReplyOverBudget: return "reply over budget";
    case RsiEventKind::kEncodeFailed: return "encode failed";
    case RsiEventKind::kSchedulingStall: return "scheduling stall";
    case RsiEventKind::kCommandNotApplied: return "command not applied";
    case RsiEventKind::kAsposTracking: return "ASPos tracking";
  }
  return "unknown";
}

const char* to_string(AsposTracking t) {
  switch (t) {
    case AsposTracking::kUndecided: return "undecided";
    case AsposTracking::kTracking: return "tracking";
    case AsposTracking::kNotTracking: return "not tracking";
  }
  return "unknown";
}

namespace {
// <ASPos> is optional for the client whatever the Ethernet config says: a controller that does
// not send it is guarded on the client's own command history (the session starts from AIPos).
RsiProtocolOptions client_protocol(RsiProtocolOptions p) {
  p.required_rob_elements &= ~static_cast<unsigned>(kRobASPos);
  return p;
}
// Cycles of agreement (while the commands move) that confirm a tracking <ASPos>, and consecutive
// cycles of disagreement that rule it out.
constexpr int kAsposConfirmCycles = 5;
constexpr int kAsposRejectCycles = 3;
constexpr int kCommandHistory = 16;  // > aspos_max_lag_cycles + 1 (validated)
}  // namespace

struct RsiClient::Impl {
  explicit Impl(const RsiClientOptions& o)
      : options(o),
        codec(client_protocol(o.protocol)),
        hist(static_cast<std::int64_t>(o.reply_budget_s * 1e9)),
        processing_hist(static_cast<std::int64_t>(o.reply_budget_s * 1e9)),
        guard(make_guard_options(o, codec)),
        submit_guard(make_guard_options(o, codec)),
        ring(o.event_capacity == 0 ? 1 : o.event_capacity) {}

  static SetpointGuardOptions make_guard_options(const RsiClientOptions& o, const RsiCodec& codec) {
    SetpointGuardOptions g = o.guard;
    g.cycle_s = o.guard.cycle_s;
    // Half a wire step; for Cartesian corrections the step is converted through the arm's
    // Jacobian, which we bound generously by 1 mm -> 0.01 rad.
    const double step = std::pow(10.0, -codec.options().precision);
    g.quantization_rad = std::max(g.quantization_rad, 0.5 * step * kRadPerDeg *
                                                          (o.protocol.correction_space == CorrectionSpace::kCartesian ? 10.0 : 1.0));
    return g;
  }

  RsiClientOptions options;
  RsiCodec codec;
  net::UdpSocket socket;
  std::thread thread;
  std::atomic<bool> stop{false};
  std::atomic<bool> realtime_ready{false};
  LatencyHistogram hist;             // kernel arrival -> sendto returned
  LatencyHistogram processing_hist;  // this thread woke up -> sendto returned
  std::string realtime_error;

  // Socket-thread state.
  SetpointGuard guard;
  RawSegment segment;           // cached copy of the slot
  RawSegment scratch_segment;
  std::uint64_t segment_version = 0;
  bool session_active = false;
  std::uint64_t session = 0;
  std::uint64_t last_ipoc = 0;
  std::uint64_t first_ipoc = 0;
  std::uint64_t cycle = 0;
  std::int64_t last_rx_ns = 0;
  std::int64_t last_delay = 0;
  net::SocketAddress peer;
  bool peer_locked = false;
  net::SocketAddress expected;  // resolved controller_address
  bool has_expected = false;
  bool holding = false;
  std::uint64_t refused_in_hold = 0;  // refused commands since the current hold began
  JointVector start = JointVector::Zero();
  Wire6 start_axis{};           // start pose in wire units (deg), as received
  Wire6 start_cart{};           // start pose for Cartesian corrections (mm, deg)
  Wire6 last_wire{};            // last sent command in wire units (relative mode)
  Wire6 prev_wire{};            // the one sent before it (what a held correction keeps)
  // The <ASPos> check: the commands sent (effective, rad), newest at history_head - 1.
  std::array<JointVector, kCommandHistory> history{};
  std::size_t history_count = 0, history_head = 0;
  AsposTracking tracking = AsposTracking::kUndecided;
  int aspos_agree = 0, aspos_disagree_run = 0;
  std::array<int, kCommandHistory> lag_votes{};
  int tracking_lag = -1;
  double residual_max_rad = 0;
  std::array<char, 8192> rx{};
  std::array<char, 1024> tx{};

  // Hand-over slots.
  Seqlock<RawSegment> segment_slot;
  Seqlock<RawState> state_slot;
  std::mutex submit_mutex;      // serialises submitters
  SetpointGuard submit_guard;   // static checks on the submitting side
  std::uint64_t submit_guard_session = 0;

  // Event ring (single producer: socket thread) plus a list for submit-side events.
  std::vector<RawEvent> ring;
  std::atomic<std::size_t> ring_head{0}, ring_tail{0};
  std::mutex drain_mutex;
  std::mutex submit_events_mutex;
  std::vector<RsiEvent> submit_events;

  // Counters.
  std::atomic<std::uint64_t> cycles{0}, missed{0}, refused_segments{0}, refused_commands{0}, held{0},
      malformed{0}, rebased{0}, aspos_mismatch{0}, unknown_sender{0}, ipoc_bad{0}, ipoc_gaps{0}, send_failures{0}, sessions{0}, dropped{0}, host_stalls{0};
  std::atomic<std::int64_t> max_wakeup_ns{0};
  std::atomic<int> tracking_pub{0}, tracking_lag_pub{-1};
  std::atomic<double> residual_max_pub{0};
  // Datagrams taken off the socket, and those whose handling (reply, state) is complete.
  std::atomic<std::uint64_t> received{0}, handled{0};

  void event(RsiEventKind kind, std::uint64_t ipoc, const char* fmt, ...) __attribute__((format(printf, 4, 5)));
  // An event with the guard's verdict and numbers (a refused command).
  void check_event(RsiEventKind kind, std::uint64_t ipoc, const GuardCheck& check, const char* fmt, ...)
      __attribute__((format(printf, 5, 6)));
  void vevent(RsiEventKind kind, std::uint64_t ipoc, const GuardCheck* check, const char* fmt, va_list args);

  void run();
  // One datagram: the steps below in order (see handle()).
  void handle(std::size_t size, const net::SocketAddress& from, std::int64_t arrival, std::int64_t wake);
  // The sender filter: the configured controller, else the peer that owns the session.
  bool accept_sender(const net::SocketAddress& from);
  bool parse_datagram(std::size_t size, const net::SocketAddress& from, RsiRobotState& s);
  // A first datagram (or one after the session timeout): the start pose and a fresh history.
  bool start_session(const RsiRobotState& s, const net::SocketAddress& from);
  // Within a session: IPOC order and gaps, and the late replies the controller counted.
  bool check_sequence(const RsiRobotState& s, std::int64_t& late_now);
  // A correction the controller held (late reply) re-bases the guard on what it applied.
  void rebase_on_held_correction(const RsiRobotState& s, std::int64_t late_now);
  // The submitted segment's point for this IPOC, if there is one.
  bool setpoint_for(std::uint64_t ipoc, JointVector& cmd);
  // A joint command as the wire correction (`values`), the command the controller will apply in
  // wire units (returned) and in radians (`effective`).
  Wire6 correction_for(const JointVector& q, Wire6& values, JointVector& effective);
  // The setpoint if the guard accepts it, else the brake (hold); commits it to the history.
  void choose_command(const RsiRobotState& s, RsiCorrection& corr);
  bool send_reply(const RsiCorrection& corr, std::uint64_t ipoc, const net::SocketAddress& to);
  // Arrival -> send and wake-up -> send into the histograms; stalls and replies over budget.
  void record_reply_time(std::uint64_t ipoc, std::int64_t arrival, std::int64_t wake);
  void publish(const RsiRobotState& s, std::int64_t arrival);
  // The command sent k cycles ago (0: the last); k < history_count.
  const JointVector& history_at(std::size_t k) const {
    return history[(history_head + kCommandHistory - 1 - k) % kCommandHistory];
  }
  void remember(const JointVector& q) {
    history[history_head] = q;
    history_head = (history_head + 1) % kCommandHistory;
    history_count = std::min<std::size_t>(history_count + 1, kCommandHistory);
  }
  void set_tracking(AsposTracking t, std::uint64_t ipoc, const char* why);
  // Compares this datagram's <ASPos> with the commands sent; decides AsposTracking.
  void check_aspos(const RsiRobotState& s);
};

void RsiClient::Impl::set_tracking(AsposTracking t, std::uint64_t ipoc, const char* why) {
  if (tracking == t) return;
  tracking = t;
  tracking_pub.store(static_cast<int>(t), std::memory_order_relaxed);
  tracking_lag_pub.store(t == AsposTracking::kTracking ? tracking_lag : -1, std::memory_order_relaxed);
  if (t == AsposTracking::kTracking) {
    event(RsiEventKind::kAsposTracking, ipoc, "<ASPos> tracks the corrections (lag %d cycle%s, largest difference %.6f deg)",
          tracking_lag, tracking_lag == 1 ? "" : "s", residual_max_rad * kDegPerRad);
  } else {
    event(RsiEventKind::kAsposTracking, ipoc, "<ASPos> does not track the corrections (%s): guarding on the commands sent and <AIPos>",
          why);
  }
}

void RsiClient::Impl::check_aspos(const RsiRobotState& s) {
  if (tracking == AsposTracking::kNotTracking) return;  // for the rest of the session
  if (!(s.present & kRobASPos)) {
    set_tracking(AsposTracking::kNotTracking, s.ipoc, "the controller sends no <ASPos>");
    return;
  }
  if (history_count == 0) return;
  const JointVector a = wire_to_joints(s.aspos, options.axis_convention);
  const double tol = options.aspos_tolerance_deg * kRadPerDeg;
  const std::size_t lags = std::min<std::size_t>(history_count, static_cast<std::size_t>(options.aspos_max_lag_cycles) + 1);
  std::size_t best = 0;
  double dmin = std::numeric_limits<double>::infinity();
  for (std::size_t k = 0; k < lags && a.allFinite(); ++k) {
    const double d = (a - history_at(k)).cwiseAbs().maxCoeff();
    if (d < dmin) {
      dmin = d;
      best = k;
    }
  }
  if (!(dmin <= tol)) {
    aspos_mismatch.fetch_add(1, std::memory_order_relaxed);
    if (++aspos_disagree_run >= kAsposRejectCycles) {
      char why[160];
      std::snprintf(why, sizeof why, "%d cycles %.4f deg or more from each of the last %zu commands", aspos_disagree_run,
                    dmin * kDegPerRad, lags);
      set_tracking(AsposTracking::kNotTracking, s.ipoc, a.allFinite() ? why : "not finite");
    }
    return;
  }
  aspos_disagree_run = 0;
  // Agreement says something only when the matched command differs from the one before it by
  // more than twice the tolerance: a value that stands still cannot match such a command.
  if (best + 1 >= history_count) return;
  if ((history_at(best) - history_at(best + 1)).cwiseAbs().maxCoeff() <= 2 * tol) return;
  ++lag_votes[best];
  residual_max_rad = std::max(residual_max_rad, dmin);
  residual_max_pub.store(residual_max_rad * kDegPerRad, std::memory_order_relaxed);
  if (tracking == AsposTracking::kUndecided && ++aspos_agree >= kAsposConfirmCycles) {
    tracking_lag = static_cast<int>(std::max_element(lag_votes.begin(), lag_votes.end()) - lag_votes.begin());
    set_tracking(AsposTracking::kTracking, s.ipoc, "");
  }
}

void RsiClient::Impl::event(RsiEventKind kind, std::uint64_t ipoc, const char* fmt, ...) {
  va_list args;
  va_start(args, fmt);
  vevent(kind, ipoc, nullptr, fmt, args);
  va_end(args);
}

void RsiClient::Impl::check_event(RsiEventKind kind, std::uint64_t ipoc, const GuardCheck& check, const char* fmt, ...) {
  va_list args;
  va_start(args, fmt);
  vevent(kind, ipoc, &check, fmt, args);
  va_end(args);
}

void RsiClient::Impl::vevent(RsiEventKind kind, std::uint64_t ipoc, const GuardCheck* check, const char* fmt, va_list args) {
  const std::size_t head = ring_head.load(std::memory_order_relaxed);
  const std::size_t tail = ring_tail.load(std::memory_order_acquire);
  if (head - tail >= ring.size()) {
    dropped.fetch_add(1, std::memory_order_relaxed);
    return;
  }
  RawEvent& e = ring[head % ring.size()];
  e.kind = kind;
  e.ipoc = ipoc;
  e.time_ns = monotonic_ns();
  e.verdict = check ? check->verdict : GuardVerdict::kOk;
  e.joint = check ? check->joint : -1;
  e.value = check ? check->value : 0;
  e.limit = check ? check->limit : 0;
  std::vsnprintf(e.message, sizeof e.message, fmt, args);
  ring_head.store(head + 1, std::memory_order_release);
}

void RsiClient::Impl::run() {
  realtime_error = try_set_realtime_priority(options.realtime_priority);
  realtime_ready.store(true);
  const std::int64_t poll_ns = 20'000'000;
  // A wake-up later than 3/4 of a cycle after the arrival is the host's: with the quarter cycle of
  // wall time the reply rule below allows, every reply sent more than a cycle after its datagram
  // arrived counts as a host stall (a wake-up of 3.99 ms plus 44 us of work was a late reply that
  // neither rule caught when this was a full cycle).
  const std::int64_t stall_ns = static_cast<std::int64_t>(options.guard.cycle_s * 1e9) * 3 / 4;
  const std::int64_t session_timeout_ns = static_cast<std::int64_t>(options.session_timeout_s * 1e9);
  while (!stop.load(std::memory_order_relaxed)) {
    net::SocketAddress from;
    net::ReceiveResult r = socket.receive(rx, from, poll_ns);
    // Arrival: when the kernel received the datagram (so time spent waiting for this thread to
    // be scheduled counts against the reply budget); user-space time if there is no timestamp.
    const std::int64_t wake = monotonic_ns();
    const std::int64_t now = r.kernel_time_ns != 0 && r.kernel_time_ns <= wake ? r.kernel_time_ns : wake;
    if (r.status == net::IoStatus::kTimeout || r.status == net::IoStatus::kError) {
      if (session_active && now - last_rx_ns > session_timeout_ns) {
        session_active = false;
        peer_locked = false;
        event(RsiEventKind::kSessionEnded, last_ipoc, "no datagram for %.0f ms: session %llu ended after %llu cycles",
              options.session_timeout_s * 1e3, static_cast<unsigned long long>(session), static_cast<unsigned long long>(cycle));
      }
      continue;
    }
    received.fetch_add(1, std::memory_order_acq_rel);
    if (r.status == net::IoStatus::kTruncated) {
      malformed.fetch_add(1, std::memory_order_relaxed);
      event(RsiEventKind::kOversizedDatagram, last_ipoc, "datagram of %zu bytes from %s exceeds %zu bytes; not answered",
            r.full_size, from.to_string().c_str(), rx.size());
      handled.fetch_add(1, std::memory_order_release);
      continue;
    }
    if (wake - now > stall_ns) {
      host_stalls.fetch_add(1, std::memory_order_relaxed);
      event(RsiEventKind::kSchedulingStall, last_ipoc, "the RSI thread ran %.2f ms after the datagram arrived (cycle %.1f ms)",
            static_cast<double>(wake - now) / 1e6, options.guard.cycle_s * 1e3);
    }
    if (wake - now > max_wakeup_ns.load(std::memory_order_relaxed)) max_wakeup_ns.store(wake - now, std::memory_order_relaxed);
    handle(r.size, from, now, wake);
    handled.fetch_add(1, std::memory_order_release);
  }
}

// One datagram, in the order the reply depends on: who sent it, what it says, where it stands in
// the session, what the controller applied, the command for this cycle, the reply and its timing.
// Every step that refuses the datagram counts and logs why and returns false: it is not answered.
void RsiClient::Impl::handle(std::size_t size, const net::SocketAddress& from, std::int64_t arrival, std::int64_t wake) {
  if (!accept_sender(from)) return;
  RsiRobotState s;
  if (!parse_datagram(size, from, s)) return;

  std::int64_t late_now = 0;  // late replies the controller counted since the previous datagram
  const std::int64_t session_timeout_ns = static_cast<std::int64_t>(options.session_timeout_s * 1e9);
  if (!session_active || arrival - last_rx_ns > session_timeout_ns) {
    if (!start_session(s, from)) return;
  } else if (!check_sequence(s, late_now)) {
    return;
  }
  last_ipoc = s.ipoc;
  last_rx_ns = arrival;

  if (cycle > 0) {
    check_aspos(s);
    rebase_on_held_correction(s, late_now);
  }

  RsiCorrection corr;
  corr.ipoc = s.ipoc;
  choose_command(s, corr);
  if (!send_reply(corr, s.ipoc, from)) return;
  record_reply_time(s.ipoc, arrival, wake);
  ++cycle;
  cycles.fetch_add(1, std::memory_order_relaxed);
  publish(s, arrival);
}

bool RsiClient::Impl::accept_sender(const net::SocketAddress& from) {
  if (has_expected) {
    if (!from.same_host(expected) || (options.controller_port != 0 && from.port() != options.controller_port)) {
      unknown_sender.fetch_add(1, std::memory_order_relaxed);
      event(RsiEventKind::kUnknownSender, 0, "datagram from %s refused: expected %s", from.to_string().c_str(), expected.to_string().c_str());
      return false;
    }
  } else if (peer_locked && session_active && !(from == peer)) {
    unknown_sender.fetch_add(1, std::memory_order_relaxed);
    event(RsiEventKind::kUnknownSender, 0, "datagram from %s refused: the session belongs to %s", from.to_string().c_str(), peer.to_string().c_str());
    return false;
  }
  return true;
}

bool RsiClient::Impl::parse_datagram(std::size_t size, const net::SocketAddress& from, RsiRobotState& s) {
  RsiResult pr = codec.parse_rob(std::string_view(rx.data(), size), s);
  if (!pr.ok()) {
    malformed.fetch_add(1, std::memory_order_relaxed);
    event(RsiEventKind::kMalformedDatagram, 0, "from %s: %s", from.to_string().c_str(), pr.message.c_str());
    return false;
  }
  return true;
}

bool RsiClient::Impl::start_session(const RsiRobotState& s, const net::SocketAddress& from) {
  if (!(s.present & (kRobASPos | kRobAIPos))) {
    malformed.fetch_add(1, std::memory_order_relaxed);
    event(RsiEventKind::kMalformedDatagram, s.ipoc, "cannot start a session without <ASPos> or <AIPos>");
    return false;
  }
  // Without <ASPos> the start pose is the measured one: the robot stands when RSI starts, so
  // the two differ by the drives' standstill error only.
  const Wire6 start_wire = (s.present & kRobASPos) ? s.aspos : s.aipos;
  session_active = true;
  ++session;
  sessions.fetch_add(1, std::memory_order_relaxed);
  cycle = 0;
  first_ipoc = s.ipoc;
  last_delay = s.delay;
  peer = from;
  peer_locked = true;
  start = wire_to_joints(start_wire, options.axis_convention);
  start_axis = start_wire;
  start_cart = s.rsol;
  guard.reset(start);
  last_wire = options.protocol.correction_space == CorrectionSpace::kAxis ? start_wire : s.rsol;
  prev_wire = last_wire;
  holding = false;
  refused_in_hold = 0;
  history_count = history_head = 0;
  tracking = AsposTracking::kUndecided;
  tracking_pub.store(0, std::memory_order_relaxed);
  tracking_lag_pub.store(-1, std::memory_order_relaxed);
  residual_max_pub.store(0, std::memory_order_relaxed);
  aspos_agree = aspos_disagree_run = 0;
  lag_votes.fill(0);
  tracking_lag = -1;
  residual_max_rad = 0;
  event(RsiEventKind::kSessionStarted, s.ipoc, "session %llu with %s, start pose (%s) A1..A6 = %.4f %.4f %.4f %.4f %.4f %.4f deg",
        static_cast<unsigned long long>(session), from.to_string().c_str(), (s.present & kRobASPos) ? "ASPos" : "AIPos",
        start_wire[0], start_wire[1], start_wire[2], start_wire[3], start_wire[4], start_wire[5]);
  return true;
}

bool RsiClient::Impl::check_sequence(const RsiRobotState& s, std::int64_t& late_now) {
  if (s.ipoc <= last_ipoc) {
    ipoc_bad.fetch_add(1, std::memory_order_relaxed);
    event(RsiEventKind::kIpocNotIncreasing, s.ipoc, "IPOC %llu after %llu: not answered",
          static_cast<unsigned long long>(s.ipoc), static_cast<unsigned long long>(last_ipoc));
    return false;
  }
  if (s.ipoc != last_ipoc + options.ipoc_increment) {
    const std::uint64_t skipped = (s.ipoc - last_ipoc) / options.ipoc_increment - 1;
    ipoc_gaps.fetch_add(skipped, std::memory_order_relaxed);
    event(RsiEventKind::kIpocGap, s.ipoc, "IPOC jumped from %llu to %llu (%llu cycles without datagram)",
          static_cast<unsigned long long>(last_ipoc), static_cast<unsigned long long>(s.ipoc), static_cast<unsigned long long>(skipped));
  }
  if (s.delay > last_delay) {
    late_now = s.delay - last_delay;
    missed.fetch_add(static_cast<std::uint64_t>(s.delay - last_delay), std::memory_order_relaxed);
    event(RsiEventKind::kControllerReportedLate, s.ipoc, "controller reports %lld late replies (was %lld)",
          static_cast<long long>(s.delay), static_cast<long long>(last_delay));
    last_delay = s.delay;
  }
  return true;
}

void RsiClient::Impl::rebase_on_held_correction(const RsiRobotState& s, std::int64_t late_now) {
  // What the controller applied. After a late (or lost) reply it held the previous correction
  // for a cycle (HOLDON): <ASPos> is then an older command than the one sent last, and the
  // dynamic checks of the next command (and the brake) must start from the controller's real
  // history, or the next command would be an acceleration jump for the controller. Only an
  // <ASPos> known to report the applied command without lag says that: a frozen one equals the
  // previous command whenever the robot starts from the start pose.
  const bool aspos_reports_applied = (s.present & kRobASPos) && tracking == AsposTracking::kTracking && tracking_lag == 0;
  if (aspos_reports_applied) {
    const JointVector applied_now = wire_to_joints(s.aspos, options.axis_convention);
    const double tol = 4 * guard.options().quantization_rad + 1e-6 + 2 * residual_max_rad;
    auto near = [&](const JointVector& q) { return (applied_now - q).cwiseAbs().maxCoeff() <= tol; };
    if (applied_now.allFinite() && !near(guard.sent(0)) && (near(guard.sent(1)) || near(guard.sent(2)))) {
      const bool one = near(guard.sent(1));
      event(RsiEventKind::kCommandNotApplied, s.ipoc,
            "the controller held the correction of %d cycle%s ago (a late reply): checks re-based on A1..A6 = %.4f %.4f "
            "%.4f %.4f %.4f %.4f deg",
            one ? 1 : 2, one ? "" : "s", s.aspos[0], s.aspos[1], s.aspos[2], s.aspos[3], s.aspos[4], s.aspos[5]);
      const JointVector q3 = guard.sent(2), q2 = one ? guard.sent(1) : guard.sent(2);
      guard.rebase(q3, q2, q2);
      rebased.fetch_add(1, std::memory_order_relaxed);
      if (options.protocol.correction_space == CorrectionSpace::kAxis) last_wire = s.aspos;
      // The segment's next point is checked against this history: accepted when the controller
      // can follow it (slow motion), else refused and the robot brakes from what was applied.
    }
  } else if (late_now > 0) {
    // Without an <ASPos> that reports the applied command (absent, frozen, lagging, undecided)
    // the controller's <Delay> says the same: the cycle that counted a late reply kept the
    // previous correction (HOLDON; a relative one added nothing). The checks continue from that
    // history, so the next command never adds an acceleration jump to the controller's hold.
    const JointVector q3 = guard.sent(2), q2 = guard.sent(1);
    guard.rebase(q3, q2, q2);
    rebased.fetch_add(1, std::memory_order_relaxed);
    last_wire = prev_wire;
    event(RsiEventKind::kCommandNotApplied, s.ipoc,
          "the controller counted %lld late repl%s (<Delay> %lld): it held the previous correction; checks re-based on "
          "the command sent before the last one",
          static_cast<long long>(late_now), late_now == 1 ? "y" : "ies", static_cast<long long>(s.delay));
  }
}

bool RsiClient::Impl::setpoint_for(std::uint64_t ipoc, JointVector& cmd) {
  // Never wait for a submitter in the middle of a write: keep the previous segment (it has
  // lookahead) and take the new one next cycle.
  if (segment_slot.version() != segment_version) {
    const std::uint64_t v = segment_slot.try_load(scratch_segment);
    if (v != 0) {
      segment = scratch_segment;
      segment_version = v;
    }
  }
  if (segment.count > 0 && ipoc >= segment.first_ipoc) {
    const std::uint64_t index = (ipoc - segment.first_ipoc) / options.ipoc_increment;
    if (index < segment.count) {
      cmd = from_raw(segment.q[index]);
      return true;
    }
  }
  return false;
}

Wire6 RsiClient::Impl::correction_for(const JointVector& q, Wire6& values, JointVector& effective) {
  const bool absolute = options.protocol.correction_mode == CorrectionMode::kAbsolute;
  Wire6 applied{};
  if (options.protocol.correction_space == CorrectionSpace::kAxis) {
    const Wire6 wire = joints_to_wire(q, options.axis_convention);
    const Wire6& base = absolute ? start_axis : last_wire;
    for (std::size_t i = 0; i < 6; ++i) {
      values[i] = codec.quantize(wire[i] - base[i]);
      applied[i] = base[i] + values[i];
    }
    effective = wire_to_joints(applied, options.axis_convention);
    return applied;
  }
  const Wire6 pose = detail::flange_pose_to_wire(options.flange_in_base(q));
  const Wire6& base = absolute ? start_cart : last_wire;
  values = detail::cartesian_correction(base, pose);
  for (double& v : values) v = codec.quantize(v);
  applied = detail::apply_cartesian_correction(base, values);
  effective = q;  // the controller maps `applied` back to this configuration (to the precision)
  return applied;
}

void RsiClient::Impl::choose_command(const RsiRobotState& s, RsiCorrection& corr) {
  JointVector cmd;
  const bool have = setpoint_for(s.ipoc, cmd);
  Wire6 applied{};
  JointVector effective = guard.last();
  bool refused = false;
  if (have) {
    applied = correction_for(cmd, corr.values, effective);
    GuardCheck check = guard.check_transition(effective);
    if (check.ok()) check = guard.check_static(effective, /*with_collision=*/false);
    if (!check.ok()) {
      refused = true;
      refused_commands.fetch_add(1, std::memory_order_relaxed);
      // Log the first refusals of a hold episode; a planner that keeps streaming a trajectory
      // that no longer starts from the held pose would otherwise flood the log every cycle.
      if (refused_in_hold++ < 3) {
        check_event(RsiEventKind::kCommandRefused, s.ipoc, check, "%s: %s", to_string(check.verdict), check.message.c_str());
      }
      // The rest of this segment continues from a history it was not planned for: drop it.
      segment.count = 0;
    }
  }
  const bool fallback = !have || refused;
  if (fallback) {
    const JointVector brake = guard.brake_command();
    applied = correction_for(brake, corr.values, effective);
    held.fetch_add(1, std::memory_order_relaxed);
    if (!holding) {
      event(RsiEventKind::kHoldStarted, s.ipoc, have ? "holding after a refused command" : "holding: no setpoint for this cycle");
    }
  } else if (holding) {
    event(RsiEventKind::kHoldEnded, s.ipoc, "setpoints accepted again after %llu refused commands",
          static_cast<unsigned long long>(refused_in_hold));
    refused_in_hold = 0;
  }
  holding = fallback;
  guard.commit(effective);
  remember(effective);
  prev_wire = last_wire;
  last_wire = applied;
}

bool RsiClient::Impl::send_reply(const RsiCorrection& corr, std::uint64_t ipoc, const net::SocketAddress& to) {
  std::size_t n = 0;
  RsiResult er = codec.encode_sen(corr, tx, n);
  if (!er.ok()) {
    event(RsiEventKind::kEncodeFailed, ipoc, "%s", er.message.c_str());
    return false;
  }
  if (!socket.send_to(std::span<const char>(tx.data(), n), to)) {
    send_failures.fetch_add(1, std::memory_order_relaxed);
    event(RsiEventKind::kSendFailed, ipoc, "sendto %s failed: %s", to.to_string().c_str(), std::strerror(errno));
    return false;
  }
  return true;
}

void RsiClient::Impl::record_reply_time(std::uint64_t ipoc, std::int64_t arrival, std::int64_t wake) {
  const std::int64_t sent_ns = monotonic_ns();
  hist.record_ns(sent_ns - arrival);
  processing_hist.record_ns(sent_ns - wake);
  // The reply build costs a few µs of CPU; a quarter cycle means the thread lost the CPU.
  if (sent_ns - wake > static_cast<std::int64_t>(options.guard.cycle_s * 1e9) / 4) {
    host_stalls.fetch_add(1, std::memory_order_relaxed);
    event(RsiEventKind::kSchedulingStall, ipoc, "the reply took %.2f ms of wall time after the thread woke up",
          static_cast<double>(sent_ns - wake) / 1e6);
  }
  if (sent_ns - arrival > static_cast<std::int64_t>(options.reply_budget_s * 1e9)) {
    event(RsiEventKind::kReplyOverBudget, ipoc, "reply took %.1f us", static_cast<double>(sent_ns - arrival) / 1e3);
  }
}

void RsiClient::Impl::publish(const RsiRobotState& s, std::int64_t arrival) {
  RawState st;
  st.valid = true;
  st.holding = holding;
  st.aspos_present = (s.present & kRobASPos) != 0;
  st.aspos_tracking = static_cast<int>(tracking);
  st.session = session;
  st.ipoc = s.ipoc;
  st.first_ipoc = first_ipoc;
  st.cycle = cycle;
  st.arrival_ns = arrival;
  st.delay = s.delay;
  to_raw(wire_to_joints(s.aipos, options.axis_convention), st.actual);
  const JointVector aspos = st.aspos_present ? wire_to_joints(s.aspos, options.axis_convention) : JointVector::Zero();
  to_raw(aspos, st.aspos);
  to_raw(st.aspos_present && tracking == AsposTracking::kTracking ? aspos : guard.last(), st.commanded);
  to_raw(start, st.start);
  to_raw(guard.last(), st.sent);
  to_raw(guard.velocity(), st.sent_velocity);
  to_raw(guard.acceleration(), st.sent_acceleration);
  for (std::size_t i = 0; i < 6; ++i) {
    st.rist[i] = s.rist[i];
    st.rsol[i] = s.rsol[i];
  }
  state_slot.store(st);
}

RsiClient::RsiClient(RsiClientOptions options) : options_(std::move(options)) {
  options_.protocol.validate();
  options_.guard.validate();
  if (options_.ipoc_increment == 0) throw std::invalid_argument("RsiClientOptions: ipoc_increment must be > 0");
  if (!(options_.session_timeout_s > 0)) throw std::invalid_argument("RsiClientOptions: session_timeout_s must be > 0");
  if (!(options_.reply_budget_s > 0)) throw std::invalid_argument("RsiClientOptions: reply_budget_s must be > 0");
  if (!(options_.aspos_tolerance_deg > 0) || !std::isfinite(options_.aspos_tolerance_deg))
    throw std::invalid_argument("RsiClientOptions: aspos_tolerance_deg must be > 0");
  if (options_.aspos_max_lag_cycles < 0 || options_.aspos_max_lag_cycles > kCommandHistory - 2)
    throw std::invalid_argument("RsiClientOptions: aspos_max_lag_cycles must be in [0, " + std::to_string(kCommandHistory - 2) + "]");
  if (options_.protocol.correction_space == CorrectionSpace::kCartesian && !options_.flange_in_base) {
    throw std::invalid_argument("RsiClientOptions: Cartesian corrections need flange_in_base (forward kinematics)");
  }
  impl_ = std::make_unique<Impl>(options_);
}

RsiClient::~RsiClient() { stop(); }

void RsiClient::start() {
  if (running_.load()) return;
  if (!options_.controller_address.empty()) {
    impl_->expected = net::SocketAddress::resolve(options_.controller_address, options_.controller_port);
    impl_->has_expected = true;
  }
  impl_->socket = net::UdpSocket(net::SocketAddress::resolve(options_.listen_address, options_.listen_port));
  local_port_ = impl_->socket.local_address().port();
  impl_->stop.store(false);
  running_.store(true);
  impl_->thread = std::thread([this] { impl_->run(); });
}

void RsiClient::stop() {
  if (!running_.load()) return;
  impl_->stop.store(true);
  if (impl_->thread.joinable()) impl_->thread.join();
  impl_->socket.close();
  running_.store(false);
}

SubmitResult RsiClient::submit_segment(const SetpointSegment& seg) {
  std::lock_guard<std::mutex> lock(impl_->submit_mutex);
  Impl& m = *impl_;
  SubmitResult result;
  auto refuse = [&](int point, GuardCheck check) {
    result.accepted = false;
    result.point = point;
    result.check = std::move(check);
    m.refused_segments.fetch_add(1, std::memory_order_relaxed);
    RawSegment empty;
    m.segment_slot.store(empty);
    RsiEvent e{RsiEventKind::kSegmentRefused, seg.first_ipoc, monotonic_ns(),
               "point " + std::to_string(point) + " of " + std::to_string(seg.points.size()) + " (IPOC " +
                   std::to_string(seg.first_ipoc + static_cast<std::uint64_t>(point < 0 ? 0 : point) * options_.ipoc_increment) +
                   "): " + to_string(result.check.verdict) + ": " + result.check.message,
               result.check.verdict, result.check.joint, result.check.value, result.check.limit, point};
    std::lock_guard<std::mutex> l2(m.submit_events_mutex);
    if (m.submit_events.size() < options_.event_capacity) m.submit_events.push_back(std::move(e));
    else m.dropped.fetch_add(1, std::memory_order_relaxed);
    return result;
  };
  if (seg.points.empty()) {
    GuardCheck c;
    c.verdict = GuardVerdict::kNotFinite;
    c.message = "empty segment";
    return refuse(-1, c);
  }
  if (seg.points.size() > static_cast<std::size_t>(kMaxSegmentPoints)) {
    GuardCheck c;
    c.verdict = GuardVerdict::kNotFinite;
    c.message = "segment of " + std::to_string(seg.points.size()) + " points exceeds " + std::to_string(kMaxSegmentPoints);
    return refuse(kMaxSegmentPoints, c);
  }
  const RsiCycleState st = state();
  if (!st.valid) {
    GuardCheck c;
    c.verdict = GuardVerdict::kNoSession;
    c.message = "no RSI session yet: the start pose is unknown";
    return refuse(0, c);
  }
  if (m.submit_guard_session != st.session) {
    m.submit_guard.reset(st.start);
    m.submit_guard_session = st.session;
  }
  for (std::size_t i = 0; i < seg.points.size(); ++i) {
    GuardCheck c = m.submit_guard.check_static(seg.points[i]);
    if (!c.ok()) return refuse(static_cast<int>(i), c);
    if (i >= 2) {
      c = m.submit_guard.check_triple(seg.points[i - 2], seg.points[i - 1], seg.points[i]);
      if (!c.ok()) return refuse(static_cast<int>(i), c);
    }
  }
  RawSegment raw;
  raw.first_ipoc = seg.first_ipoc;
  raw.count = static_cast<std::uint32_t>(seg.points.size());
  for (std::size_t i = 0; i < seg.points.size(); ++i) to_raw(seg.points[i], raw.q[i]);
  m.segment_slot.store(raw);
  result.accepted = true;
  return result;
}

SubmitResult RsiClient::submit(const JointVector& q) {
  const RsiCycleState st = state();
  SetpointSegment seg;
  seg.first_ipoc = st.ipoc + options_.ipoc_increment;
  seg.points.push_back(q);
  return submit_segment(seg);
}

void RsiClient::clear_setpoints() {
  std::lock_guard<std::mutex> lock(impl_->submit_mutex);
  RawSegment empty;
  impl_->segment_slot.store(empty);
}

RsiCycleState RsiClient::state() const {
  RawState raw;
  RsiCycleState s;
  if (impl_->state_slot.load(raw) == 0) return s;
  s.valid = raw.valid;
  s.holding = raw.holding;
  s.session = raw.session;
  s.ipoc = raw.ipoc;
  s.first_ipoc = raw.first_ipoc;
  s.cycle = raw.cycle;
  s.arrival_ns = raw.arrival_ns;
  s.delay = raw.delay;
  s.actual = from_raw(raw.actual);
  s.commanded = from_raw(raw.commanded);
  s.aspos = from_raw(raw.aspos);
  s.aspos_present = raw.aspos_present;
  s.aspos_tracking = static_cast<AsposTracking>(raw.aspos_tracking);
  s.start = from_raw(raw.start);
  s.sent = from_raw(raw.sent);
  s.sent_velocity = from_raw(raw.sent_velocity);
  s.sent_acceleration = from_raw(raw.sent_acceleration);
  for (std::size_t i = 0; i < 6; ++i) {
    s.rist[i] = raw.rist[i];
    s.rsol[i] = raw.rsol[i];
  }
  return s;
}

RsiClientStats RsiClient::stats() const {
  const Impl& m = *impl_;
  RsiClientStats s;
  s.cycles = m.cycles.load();
  s.missed_cycles = m.missed.load();
  s.refused_segments = m.refused_segments.load();
  s.refused_commands = m.refused_commands.load();
  s.refused_setpoints = s.refused_segments + s.refused_commands;
  s.held_cycles = m.held.load();
  s.rebased_cycles = m.rebased.load();
  s.aspos_tracking = static_cast<AsposTracking>(m.tracking_pub.load());
  s.aspos_lag_cycles = m.tracking_lag_pub.load();
  s.aspos_residual_max_deg = m.residual_max_pub.load();
  s.aspos_mismatch_cycles = m.aspos_mismatch.load();
  s.malformed_datagrams = m.malformed.load();
  s.unknown_sender = m.unknown_sender.load();
  s.ipoc_not_increasing = m.ipoc_bad.load();
  s.ipoc_gaps = m.ipoc_gaps.load();
  s.send_failures = m.send_failures.load();
  s.sessions = m.sessions.load();
  s.dropped_events = m.dropped.load();
  s.host_stalls = m.host_stalls.load();
  s.max_wakeup_latency_us = static_cast<double>(m.max_wakeup_ns.load()) / 1e3;
  s.reply_time = m.hist.summary();
  s.processing_time = m.processing_hist.summary();
  if (m.realtime_ready.load()) s.realtime_error = m.realtime_error;
  s.reply_time_p99_us = s.reply_time.p99_us;
  s.replies_over_budget = s.reply_time.over_budget;
  return s;
}

const LatencyHistogram& RsiClient::reply_histogram() const { return impl_->hist; }

bool RsiClient::wait_idle(double timeout_s) const {
  const Impl& m = *impl_;
  const std::int64_t deadline = monotonic_ns() + static_cast<std::int64_t>(std::max(0.0, timeout_s) * 1e9);
  for (int spin = 0;; ++spin) {
    if (m.handled.load(std::memory_order_acquire) == m.received.load(std::memory_order_acquire)) return true;
    if (monotonic_ns() > deadline) return false;
    if (spin > 64) sleep_until_ns(monotonic_ns() + 5'000);
  }
}

std::vector<RsiEvent> RsiClient::drain_events() {
  Impl& m = *impl_;
  std::vector<RsiEvent> out;
  {
    std::lock_guard<std::mutex> lock(m.submit_events_mutex);
    out.swap(m.submit_events);
  }
  std::lock_guard<std::mutex> lock(m.drain_mutex);
  const std::size_t head = m.ring_head.load(std::memory_order_acquire);
  std::size_t tail = m.ring_tail.load(std::memory_order_relaxed);
  for (; tail != head; ++tail) {
    const RawEvent& e = m.ring[tail % m.ring.size()];
    out.push_back(RsiEvent{e.kind, e.ipoc, e.time_ns, std::string(e.message), e.verdict, e.joint, e.value, e.limit, -1});
  }
  m.ring_tail.store(tail, std::memory_order_release);
  return out;
}

}  // namespace topspin::kuka
