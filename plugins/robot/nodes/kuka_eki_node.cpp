// robot/KukaEki — the EthernetKRL client with the approximate-PTP stroke strategy as a node
// (dissertation 4.5 and Appendix A 2.3). Wraps topspin::kuka::EkiClient and
// ApproxPtpStrategy (plugins/robot/kuka/include/topspin/kuka/eki_client.h, eki_stroke.h): with EKI
// the KR C4 plans every motion itself (PTP, approximated with C_PTP), so this node turns stroke
// targets into a few PTP targets - an early first guess, 2-4 corrections while the prediction
// improves, then two poses around the hitting point that make the robot pass it with roughly the
// wanted velocity - and sends them to our KRL program (plugins/robot/krl/TopspinEki*.src).
//
//   consumes  targets   : topspin.StrokeTarget  racket pose and velocity at the hitting time (and
//                                               updates); a target slower than block_speed is a
//                                               block: the target pose itself, exact
//             setpoints : topspin.JointSetpoint optional, ignored: declared so that robot/KukaEki
//                                               and robot/KukaRsi are interchangeable by one line
//   produces  state     : topspin.RobotState    per EKI state message: actual joints, racket pose
//                                               (forward kinematics), status "moving" | "standing"
//             link      : robot.KukaLink        announces the client to robot/KukaSimulator (and,
//                                               in virtual time, each connection and each write)
//             events    : robot.InterfaceEvent  (robot_events.h) EKI command (what was sent:
//                                               joint targets, and what for), target refused
//                                               (why), returning, connect failed
//   params    robot_address/port, transport, state_period, strategy (leads, corrections,
//             heuristic, offsets), stroke (model | heuristic), the controller model
//             (settings group eki_model: read latency, approximation fraction, overrides, axis
//             lag), block_speed, return_delay, ready pose, limits, robot model
//
// stroke = model: the stroke's two targets are optimised with the controller model
// (kuka/eki_motion_model.h, a replica of the KR C4's PTP execution fed with every command sent) so
// that the predicted racket passes the hitting point at the hitting time with the wanted velocity;
// the heuristic's poses are the start, and are sent when the optimum is not close enough.
// The replica is checked against every state message (model_error_* in the summary) and
// re-synchronised when it drifts further than model_resync_deg.
//
// After a stroke the robot returns to the ready pose return_delay after the hitting time. Every
// target is checked before it is sent (finite, inside the position limits minus a margin, the
// collision predicate); an unreachable or unsafe target is refused with the reason, nothing sent.
// Clocks: real time - the client's receive thread, the node polls; virtual time - no thread: the
// node reads exactly the state messages the simulator sent on the state_period grid, and tells
// the simulator how many bytes it wrote, so every byte is exchanged at a fixed virtual time.
#include <sys/socket.h>
#include <netinet/in.h>
#include <unistd.h>

#include <cmath>
#include <memory>
#include <optional>
#include <string>

#include <topspin/domain/ball_flight_model.h>
#include <topspin/domain_params/table_params.h>
#include <topspin/plugin.h>

#include "robot_events.h"
#include "robot_nodes.h"
#include <deque>

#include <topspin/param_struct.h>

#include "topspin/kuka/eki_client.h"
#include "topspin/kuka/eki_motion_model.h"
#include "topspin/kuka/eki_stroke.h"
#include "topspin/robot/collision.h"
#include "topspin/robot/motion_planner.h"

namespace topspin::robot::nodes {
namespace {

constexpr Input<msg::StrokeTarget> kTargets{"targets", "Racket pose and velocity wanted at the hitting time (and updates).", true};
constexpr Input<msg::JointSetpoint> kSetpoints{"setpoints", "Ignored (for interchangeability with robot/KukaRsi).", true};
constexpr Output<msg::RobotState> kState{"state", "Robot state per EKI state message."};
constexpr Output<KukaLink> kLink{"link", "Announces this client to robot/KukaSimulator."};
constexpr Output<InterfaceEvent> kEvents{"events", "Commands sent, refusals, returns."};

using namespace topspin::kuka;

// A free TCP/UDP port on the loopback interface (for simulation graphs that leave the port 0).
std::uint16_t free_port(bool tcp) {
  const int fd = ::socket(AF_INET, tcp ? SOCK_STREAM : SOCK_DGRAM, 0);
  if (fd < 0) throw std::runtime_error("socket() failed while looking for a free port");
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  a.sin_port = 0;
  socklen_t len = sizeof a;
  if (::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0 || ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len) != 0) {
    ::close(fd);
    throw std::runtime_error("no free port on 127.0.0.1");
  }
  ::close(fd);
  return ntohs(a.sin_port);
}

// The controller model's parameters, a settings group (eki_model.<name>) so that a graph sets the
// calibrated values of its robot once. Limits and cycle come from the robot model and `cycle`.
struct EkiModelParams {
  using Options = EkiMotionModelOptions;
  template <class Self, class V>
  static void params(Self& o, V& v) {
    v("read_latency", o.read_latency_s).unit("s").range(0, 1).doc("A command is read by the first controller cycle this long after it was sent.");
    v("cycle_phase", o.cycle_phase_s).unit("s").range(0, 0.1).doc("The controller's cycles lie at cycle_phase + k * cycle on this node's clock.");
    v("approximation_fraction", o.program.approximation_fraction).range(0.01, 0.99).doc("C_PTP: fraction of the leading axis' motion after which the next target is blended in.");
    v("velocity_override", o.program.velocity_override).range(0.01, 1).doc("$OV_PRO on the axis velocity limits.");
    v("acceleration_override", o.program.acceleration_override).range(0.01, 1).doc("Override on the axis acceleration limits.");
    v("delay_cycles", o.tracking.delay_cycles).range(0, 50).doc("Cycles between a command and its effect on the axes.");
    v("follower", o.tracking.model)
        .choices(enum_choices<FollowerModel>({{FollowerModel::kNone, "none"}, {FollowerModel::kFirstOrder, "first_order"}, {FollowerModel::kSecondOrder, "second_order"}}))
        .doc("Axis lag model after the delay.");
    v("natural_frequency", o.tracking.natural_frequency_hz).unit("Hz").range(0.5, 200).doc("Second-order lag: natural frequency.");
    v("damping", o.tracking.damping).range(0.1, 5).doc("Second-order lag: damping ratio.");
    v("time_constant", o.tracking.time_constant_s).unit("s").range(0.0005, 1).doc("First-order lag: time constant.");
  }
};

EkiMotionModelOptions model_options(const Params& p, const domain::RobotModel& robot) {
  EkiMotionModelOptions o = param_group_as<EkiModelParams>(p, "eki_model");
  o.cycle_s = p.real("cycle");
  o.program.limits = robot.limits();
  return o;
}

// The stroke strategy's options and the ready pose's joints for these parameters: the spec's rules
// and configure() both build them here, so validation refuses exactly what configure would.
ApproxPtpOptions strategy_options(const Params& p) {
  ApproxPtpOptions a;
  a.first_guess_lead_s = p.real("first_guess_lead");
  a.stroke_lead_s = p.real("stroke_lead");
  a.max_corrections = static_cast<int>(p.integer("max_corrections"));
  a.min_correction_m = p.real("min_correction");
  a.heuristic = p.text("heuristic") == "preparation_hit" ? VelocityHeuristic::kPreparationAndHit : VelocityHeuristic::kBeforeAndAfter;
  a.preparation_time_s = p.real("preparation_time");
  a.before_time_s = p.real("before_time");
  a.after_time_s = p.real("after_time");
  a.min_offset_m = p.real("min_offset");
  return a;
}

domain::JointVector ready_joints(const Params& p, const domain::RobotModel& model) {
  const domain::JointVector q = default_motion_planner_options(model).ready_q;
  const Eigen::Vector3d rp = vector3(p.reals("ready_position"));
  if ((rp - Eigen::Vector3d(0.05, 0, 0.25)).norm() <= 1e-12) return q;
  Eigen::Isometry3d ready = Eigen::Isometry3d::Identity();
  ready.translation() = rp;
  const domain::IkSolution ik = model.inverse_nearest(ready, q);
  if (!ik.ok) throw std::invalid_argument("parameter 'ready_position': the ready pose is " + ik.message);
  return ik.q;
}

class KukaEkiNode final : public Node {
 public:
  static NodeSpec spec() {
    const ApproxPtpOptions d;
    NodeSpec s("robot/KukaEki",
               "KUKA EKI client with the approximate-PTP stroke strategy: stroke targets in (first guess, corrections, "
               "two-pose stroke), robot state out.");
    s.input(kTargets)
        .input(kSetpoints)
        .output(kState)
        .output(kLink)
        .output(kEvents)
        .param(ParamSpec::text("robot_address", "127.0.0.1").doc("The controller's EKI address (INTERNAL IP of TopspinEki.xml)."))
        .param(ParamSpec::integer("robot_port", 54600).range(0, 65535).doc("Its port; 0 picks a free loopback port (simulation)."))
        .param(ParamSpec::choice("transport", "tcp", {"tcp", "udp"}).doc("EKI channel protocol (<PROTOCOL> of TopspinEki.xml)."))
        .param(ParamSpec::real("connect_timeout", 1.0).unit("s").range(0.01, 30).doc("TCP connect timeout."))
        .param(ParamSpec::real("state_period", 0.012).unit("s").range(0.001, 1).doc("Period of the robot's <TopspinState> messages."))
        .param(ParamSpec::real("cycle", 0.004).unit("s").range(0.001, 0.1).doc("Controller cycle (the simulator must use the same)."))
        .param(ParamSpec::real("first_guess_lead", d.first_guess_lead_s).unit("s").range(0.01, 5).doc("Send the first guess this long before the hit."))
        .param(ParamSpec::real("stroke_lead", d.stroke_lead_s).unit("s").range(0.005, 5).doc("Send the stroke this long before the hit."))
        .param(ParamSpec::integer("max_corrections", d.max_corrections).range(0, 100).doc("Corrections of the guess before the stroke."))
        .param(ParamSpec::real("min_correction", d.min_correction_m).unit("m").range(0, 1).doc("A correction is sent when the guess moved this far."))
        .param(ParamSpec::choice("heuristic", "before_after", {"before_after", "preparation_hit"})
                   .doc("Two-pose velocity heuristic: poses before and after the hitting point (ch. 4.5), or a preparation "
                        "pose and the hitting point (Appendix A)."))
        .param(ParamSpec::real("preparation_time", d.preparation_time_s).unit("s").range(0, 2).doc("preparation_hit: |v| * this behind."))
        .param(ParamSpec::real("before_time", d.before_time_s).unit("s").range(0, 2).doc("before_after: |v| * this before the point."))
        .param(ParamSpec::real("after_time", d.after_time_s).unit("s").range(0, 2).doc("before_after: |v| * this after the point."))
        .param(ParamSpec::real("min_offset", d.min_offset_m).unit("m").range(0.001, 1).doc("Smallest offset of the two poses."))
        .param(ParamSpec::choice("stroke", "model", {"model", "heuristic"})
                   .doc("model: the two stroke targets optimised with the controller model (eki_model.*) so that the racket "
                        "passes the hitting point at the hitting time with the wanted velocity; heuristic: the two poses "
                        "of `heuristic` as they are."))
        .param(ParamSpec::real("model_accept_position", EkiStrokeOptimizerOptions{}.accept_position_m).unit("m").range(0.001, 1)
                   .doc("stroke = model: the optimum is sent when the predicted racket passes this close to the target."))
        .param(ParamSpec::real("model_accept_velocity", EkiStrokeOptimizerOptions{}.accept_velocity_mps).unit("m/s").range(0.01, 10)
                   .doc("stroke = model: ... and this close to the wanted velocity."))
        .param(ParamSpec::reals("strike_time_shifts", {0.02, 0.04}).unit("s").range(0.001, 0.2)
                   .doc("stroke = model: where the strike would miss the predicted point, also try the stroke these "
                        "times later along the ball's path (in order) and send the one the model predicts best."))
        .param(ParamSpec::real("strike_shift_miss", 0.07).unit("m").range(0, 1)
                   .doc("strike_time_shifts: tried where the model predicts the racket this far or further across the ball's path."))
        .param(ParamSpec::real("model_resync_deg", 0.5).unit("deg").range(0.001, 90)
                   .doc("The controller model is reset to the measured axes when it deviates more than this."))
        .param(ParamSpec::real("block_speed", 0.05).unit("m/s").range(0, 1).doc("Slower targets are blocks: the pose itself, exact."))
        .param(ParamSpec::real("return_delay", 0.3).unit("s").range(0, 10).doc("Return to the ready pose this long after the hitting time."))
        .param(ParamSpec::boolean("home_on_connect", true).doc("Send the ready pose once connected."))
        .param(ParamSpec::real("velocity_percent", 100).range(1, 100).doc("PTP velocity, % of the axis limits."))
        .param(ParamSpec::real("acceleration_percent", 100).range(1, 100).doc("PTP acceleration, % of the axis limits."))
        .param(ParamSpec::reals("ready_position", {0.05, 0.0, 0.25}).size(3).unit("m").range(-2, 3).doc("Racket centre at the ready pose."))
        .param(ParamSpec::real("position_margin_deg", 1.0).unit("deg").range(0, 20).doc("Targets stay this far inside the position limits."))
        .param(ParamSpec::boolean("check_collisions", true).doc("Refuse targets in collision with table, net, floor."))
        .param(ParamSpec::real("collision_margin", 0.02).unit("m").range(0.014, 0.3).doc("Clearance required of a target pose."))
        .param(ParamSpec::real("poll_period", 0.001).unit("s").range(0.0002, 0.05).doc("Real time: how often the state is read."))
        .param(ParamSpec::real("virtual_wait", 2.0).unit("s").range(0.001, 60).doc("Virtual time: real-time bound on waiting for a state message."));
    domain_params::add_robot_model_params(s);
    domain_params::add_table_params(s, /*surface_z_supported=*/false);  // the collision model's table and net
    add_param_group<EkiModelParams>(s, "eki_model");
    s.doc("See plugins/robot/kuka/include/topspin/kuka/eki_stroke.h, plugins/robot/krl/README.md and docs/robot.md.");
    s.rule([](const Params& p) {
      try {
        strategy_options(p).validate();
      } catch (const std::invalid_argument& e) {
        throw std::invalid_argument(
            "parameters 'first_guess_lead', 'stroke_lead', 'max_corrections', 'min_correction', 'preparation_time', "
            "'before_time', 'after_time', 'min_offset': " +
            std::string(e.what()));
      }
    });
    s.rule([](const Params& p) { (void)ready_joints(p, domain_params::robot_model_from_params(p)); });
    s.rule([](const Params& p) {
      try {
        model_options(p, domain_params::robot_model_from_params(p)).validate();
      } catch (const std::invalid_argument& e) {
        throw std::invalid_argument(std::string("eki_model: ") + e.what());
      }
    });
    return s;
  }

  void configure(NodeContext& ctx) override {
    const Params& p = ctx.params();
    model_ = std::make_shared<const domain::RobotModel>(domain_params::robot_model_from_params(p));
    realtime_ = ctx.realtime();
    cycle_ = p.real("cycle");
    state_period_ = p.real("state_period");
    virtual_wait_ = p.real("virtual_wait");
    strategy_ = std::make_unique<ApproxPtpStrategy>(strategy_options(p));  // checked by validation (spec rule)
    block_speed_ = p.real("block_speed");
    return_delay_ = p.real("return_delay");
    home_on_connect_ = p.boolean("home_on_connect");
    velocity_percent_ = p.real("velocity_percent");
    acceleration_percent_ = p.real("acceleration_percent");
    ready_q_ = ready_joints(p, *model_);  // checked by validation (spec rule)
    EkiClientOptions o;
    o.transport = p.text("transport") == "udp" ? EkiTransport::kUdp : EkiTransport::kTcp;
    o.robot_address = p.text("robot_address");
    const std::int64_t port = p.integer("robot_port");
    o.robot_port = port == 0 ? free_port(o.transport == EkiTransport::kTcp) : static_cast<std::uint16_t>(port);
    o.connect_timeout_s = p.real("connect_timeout");
    o.limits = model_->limits();
    o.position_margin_rad = p.real("position_margin_deg") * M_PI / 180.0;
    if (p.boolean("check_collisions")) {
      CollisionOptions co = default_collision_options(domain_params::table_from_params(p));
      co.margin = p.real("collision_margin");
      auto c = std::make_shared<const CollisionChecker>(*model_, co);
      o.collides = [c](const domain::JointVector& q, std::string* why) { return c->collides(q, why); };
    }
    o.receive_thread = realtime_;
    options_ = o;
    client_ = std::make_unique<EkiClient>(o);
    model_options_ = model_options(p, *model_);  // checked by validation (spec rule)
    use_model_ = p.text("stroke") == "model";
    resync_rad_ = p.real("model_resync_deg") * M_PI / 180.0;
    EkiStrokeOptimizerOptions so;
    so.accept_position_m = p.real("model_accept_position");
    so.accept_velocity_mps = p.real("model_accept_velocity");
    strike_time_shifts_ = p.reals("strike_time_shifts");
    strike_shift_miss_ = p.real("strike_shift_miss");
    so.position_margin_rad = std::max(so.position_margin_rad, o.position_margin_rad);
    optimizer_ = std::make_unique<EkiStrokeOptimizer>(*model_, so, o.collides);

    ctx.on(kTargets, [this, &ctx](const msg::StrokeTarget& t, Time) { on_target(ctx, t); });
    ctx.on(kSetpoints, [this](const msg::JointSetpoint&, Time) { ++ignored_setpoints_; });
    if (realtime_) {
      ctx.add_timer(Duration::seconds(p.real("poll_period")), [this, &ctx] { on_tick(ctx); });
    } else {
      ctx.add_timer(Duration::seconds(cycle_), [this, &ctx] { on_tick(ctx); }, Duration::seconds(kInterfacePhase * cycle_));
    }
  }

  void start(NodeContext& ctx) override {
    KukaLink link;
    link.interface = "eki";
    link.event = "announce";
    link.address = options_.robot_address;
    link.port = options_.robot_port;
    link.transport = options_.transport == EkiTransport::kUdp ? "udp" : "tcp";
    link.cycle = cycle_;
    link.state_period = state_period_;
    publish_link(ctx, link);
  }

  void stop(NodeContext& ctx) override {
    const EkiClientStats st = client_->stats();
    client_->close();
    ctx.report("connected", connected_once_);
    ctx.report("commands_sent", st.commands_sent);
    ctx.report("commands_refused", st.commands_refused);
    ctx.report("targets_refused", refused_);
    ctx.report("states_received", st.states_received);
    ctx.report("bad_messages", st.bad_messages);
    ctx.report("last_error", st.last_error);
    ctx.report("strokes", strokes_);
    ctx.report("guesses", guesses_);
    ctx.report("corrections", corrections_);
    ctx.report("returns", returns_);
    ctx.report("invalid_targets", invalid_);
    ctx.report("stale_targets", stale_);
    ctx.report("ignored_setpoints", ignored_setpoints_);
    ctx.report("connect_failures", connect_failures_);
    ctx.report("state_wait_timeouts", wait_timeouts_);
    ctx.report("model_strokes", model_strokes_);
    ctx.report("model_strokes_accepted", model_strokes_accepted_);
    ctx.report("strike_unreachable", strike_unreachable_);
    ctx.report("later_strikes", later_strikes_);
    ctx.report("heuristic_strokes", heuristic_strokes_);
    ctx.report("model_error_max_deg", model_error_max_ * 180.0 / M_PI);
    ctx.report("model_error_rms_deg", model_checks_ ? std::sqrt(model_error_sq_ / static_cast<double>(model_checks_)) * 180.0 / M_PI : 0.0);
    ctx.report("model_checks", model_checks_);
    ctx.report("model_resyncs", model_resyncs_);
  }

 private:
  void publish_link(NodeContext& ctx, KukaLink link) {
    Time stamp = ctx.now();
    if (stamp < last_link_) stamp = last_link_;
    last_link_ = stamp;
    ctx.publish(kLink, stamp, std::move(link));
  }

  void event(NodeContext& ctx, InterfaceEvent e) {
    Time stamp = ctx.now();
    e.time = stamp.to_seconds();
    if (stamp < last_event_) stamp = last_event_;
    last_event_ = stamp;
    ctx.publish(kEvents, stamp, std::move(e));
  }

  void refusal(NodeContext& ctx, std::int64_t flight, InterfaceEvent::EkiRefusal why, std::string message,
               kuka::StrokeRefusal strategy = kuka::StrokeRefusal::kNone) {
    InterfaceEvent e;
    e.kind = InterfaceEvent::Kind::kTargetRefused;
    e.flight = flight;
    e.eki_refusal = why;
    e.stroke_refusal = strategy;
    e.message = std::move(message);
    event(ctx, std::move(e));
  }

  // Virtual time: tell the simulator about every byte written, so it reads them now.
  void announce_bytes(NodeContext& ctx) {
    const std::uint64_t total = client_->bytes_sent();
    if (realtime_ || total == announced_bytes_) return;
    KukaLink link;
    link.interface = "eki";
    link.event = "sent";
    link.bytes = static_cast<std::int64_t>(total - announced_bytes_);
    announced_bytes_ = total;
    publish_link(ctx, link);
  }

  // Sends the command; `e` says what it is for (command, flight, hitting time, block) and is
  // published with the targets and the sequence number once sent; `why` is its text for people.
  bool send(NodeContext& ctx, const std::vector<EkiJointTarget>& targets, const std::string& why, InterfaceEvent e) {
    EkiSendResult r = client_->send(targets);
    announce_bytes(ctx);
    if (!r.sent) {
      ++refused_;
      refusal(ctx, e.flight, InterfaceEvent::EkiRefusal::kClientRefused, clip(why + ": " + r.message));
      ctx.log().warn("EKI command refused ({}): {}", why, r.message);
      return false;
    }
    tell_model(ctx.now().to_seconds(), targets);
    e.kind = InterfaceEvent::Kind::kEkiCommand;
    e.seq = static_cast<std::int64_t>(r.seq);
    for (const EkiJointTarget& x : targets) e.targets.push_back(EkiTarget{x.q, x.approximate, x.velocity_percent, x.acceleration_percent});
    e.message = why;
    event(ctx, std::move(e));
    return true;
  }

  // The controller model: every command sent goes to the replica (or waits for its first state).
  void tell_model(double sent_s, const std::vector<EkiJointTarget>& targets) {
    if (replica_) replica_->command(sent_s, to_program_targets(targets));
    else early_commands_.push_back({sent_s, targets});
  }

  void advance_model(double now) {
    if (!replica_) return;
    for (const EkiModelSample& m : replica_->run_until(now)) {
      history_.push_back(m);
      if (history_.size() > 64) history_.pop_front();
    }
  }

  // When the state message received now was sent by the controller: virtual time, the cycle of
  // its state_period grid (as due_states counts them); real time, now.
  double state_sent_time(double now) const {
    if (realtime_) return now;
    for (double k = std::floor(now / state_period_) + 1; k >= 0; --k) {
      const double sent = state_send_time(k);
      if (sent <= now + 1e-12) return sent;
    }
    return now;
  }

  // Virtual time: when the simulator sends the k-th state message, at its first step (a multiple
  // of cycle) at or after k * state_period.
  double state_send_time(double k) const { return std::ceil(k * state_period_ / cycle_ - 1e-9) * cycle_; }

  // Compares the replica with a measured state; starts it at the first state.
  void check_model(const EkiStateSample& s, double now) {
    const double sent = state_sent_time(now);
    if (!replica_) {
      replica_.emplace(model_options_);
      replica_->reset(s.axes, connected_at_);
      for (const auto& [t, targets] : early_commands_) replica_->command(t, to_program_targets(targets));
      early_commands_.clear();
    }
    advance_model(now);
    for (auto it = history_.rbegin(); it != history_.rend(); ++it) {
      if (std::abs(it->time_s - sent) > 0.25 * cycle_) continue;
      const double e = (it->actual - s.axes).cwiseAbs().maxCoeff();
      model_error_max_ = std::max(model_error_max_, e);
      model_error_sq_ += e * e;
      ++model_checks_;
      if (e > resync_rad_ && !s.state.moving && replica_->idle()) {
        replica_->reset(s.axes, now);
        history_.clear();
        ++model_resyncs_;
      }
      break;
    }
  }

  void go_ready(NodeContext& ctx, InterfaceEvent::EkiCommand what, const std::string& why) {
    EkiJointTarget t;
    t.q = ready_q_;
    t.approximate = false;
    t.velocity_percent = velocity_percent_;
    t.acceleration_percent = acceleration_percent_;
    InterfaceEvent e;
    e.command = what;
    if (what == InterfaceEvent::EkiCommand::kReturn) e.flight = stroke_flight_;
    if (send(ctx, {t}, why, std::move(e))) ++returns_;
  }

  void on_target(NodeContext& ctx, const msg::StrokeTarget& t) {
    if (!t.valid) {
      ++invalid_;
      return;
    }
    if (!client_->connected()) {
      ++refused_;
      if (refusal_events_++ < 20) refusal(ctx, t.flight, InterfaceEvent::EkiRefusal::kNotConnected, "EKI not connected");
      return;
    }
    if (t.flight >= 0 && t.flight == completed_flight_) {
      ++stale_;
      return;
    }
    if (t.flight != current_flight_) {
      strategy_->reset();
      strike_phase_ = StrokePhase::kIdle;
      latest_request_.reset();
      current_flight_ = t.flight;
    }
    const double now = ctx.now().to_seconds();
    StrokeRequest req;
    req.time_s = now;
    req.hit_time_s = t.hitting_time.to_seconds();
    req.racket_pose = Eigen::Isometry3d::Identity();
    req.racket_pose.linear() = tool_rotation_from_message(t.orientation);
    req.racket_pose.translation() = t.position;
    req.racket_velocity = t.velocity;
    req.ball_velocity = t.ball_velocity;
    if (use_model_ && t.velocity.norm() >= block_speed_) {
      std::string problem;
      const kuka::StrokeRefusal bad = strategy_->refusal_for(req, &problem);
      if (bad == kuka::StrokeRefusal::kHitTimePassed && strike_phase_ == StrokePhase::kStrokeSent && t.flight == stroke_flight_) {
        // The policy goes on predicting the flight after its hit: nothing to refuse, the flight
        // is played (as after the return to the ready pose).
        ++stale_;
        return;
      }
      if (bad != kuka::StrokeRefusal::kNone) {
        ++refused_;
        if (refusal_events_++ < 200) refusal(ctx, t.flight, InterfaceEvent::EkiRefusal::kInvalidTarget, clip("refused: " + problem), bad);
        return;
      }
      latest_request_ = req;
      latest_flight_ = t.flight;
      strike_step(ctx, req, t.flight);
      return;
    }
    const StrokePhase before = strategy_->phase();
    const kuka::StrokeDecision d = strategy_->update(req);
    if (d.refused) {
      ++refused_;
      if (refusal_events_++ < 200) refusal(ctx, t.flight, InterfaceEvent::EkiRefusal::kInvalidTarget, clip(d.reason), d.refusal);
      return;
    }
    if (!d.send) return;
    const bool block = t.velocity.norm() < block_speed_;
    const bool stroke = strategy_->phase() == StrokePhase::kStrokeSent;
    std::vector<Eigen::Isometry3d> poses = d.poses;
    std::vector<bool> approx = d.approximate;
    if (block) {
      // A block: the pose itself - approximated while it is a guess, exact for the stroke.
      poses = {req.racket_pose};
      approx = {!stroke};
    }
    std::string why;
    const auto latest = client_->latest_state();
    const domain::JointVector near = latest ? latest->axes : ready_q_;
    auto targets = to_joint_targets(*model_, poses, approx, near, &why);
    if (!targets) {
      ++refused_;
      refusal(ctx, t.flight, InterfaceEvent::EkiRefusal::kUnreachable, "unreachable: " + clip(why));
      return;
    }
    for (EkiJointTarget& x : *targets) {
      x.velocity_percent = velocity_percent_;
      x.acceleration_percent = acceleration_percent_;
    }
    InterfaceEvent e;
    if (stroke && !block) {
      e.stroke_source = InterfaceEvent::StrokeSource::kHeuristic;
      ++heuristic_strokes_;
    }
    e.flight = t.flight;
    e.hitting_time = req.hit_time_s;
    e.block = block;
    e.command = stroke ? InterfaceEvent::EkiCommand::kStroke
                : before == StrokePhase::kIdle ? InterfaceEvent::EkiCommand::kFirstGuess
                                               : InterfaceEvent::EkiCommand::kCorrection;
    if (!send(ctx, *targets, d.reason, std::move(e))) return;
    if (stroke) {
      ++strokes_;
      return_at_ = req.hit_time_s + return_delay_;
      stroke_flight_ = t.flight;
    } else if (before == StrokePhase::kIdle) {
      ++guesses_;
    } else {
      ++corrections_;
    }
  }

  // The strike's target as sent: the strike's PTP velocity within the node's, its acceleration.
  EkiJointTarget through_target(const EkiStrike& st) const {
    EkiJointTarget t = st.through;
    t.velocity_percent = std::min(t.velocity_percent, velocity_percent_);
    t.acceleration_percent = acceleration_percent_;
    return t;
  }

  // The strike `through` for `req` optimised on the model from where the controller is now; the
  // optimum where the model scores it better than the strike alone.
  struct StrikeChoice {
    EkiStrokePlan plan;
    EkiJointTarget alone;
    bool optimised = false;
    EkiStrokePrediction used;  // what the model predicts for what is sent
  };
  StrikeChoice optimised_strike(const StrokeRequest& req, const EkiJointTarget& through) const {
    StrikeChoice c;
    c.plan = optimizer_->plan(*replica_, req, {through});
    c.alone = through;
    c.optimised = optimizer_->score(c.plan.predicted) < optimizer_->score(c.plan.initial);
    c.used = c.optimised ? c.plan.predicted : c.plan.initial;
    return c;
  }

  // stroke = model: the preparation pose as first guess and corrections, then the strike when the
  // controller model says that sending it any later would pass the hitting point after the
  // hitting time; its target and velocity optimised on the model.
  void strike_step(NodeContext& ctx, StrokeRequest req, std::int64_t flight) {
    if (strike_phase_ == StrokePhase::kStrokeSent || !replica_) return;
    const double now = req.time_s, lead = req.hit_time_s - now;
    if (strike_phase_ == StrokePhase::kIdle && lead > strategy_->options().first_guess_lead_s) return;
    const auto latest = client_->latest_state();
    const domain::JointVector near = latest ? latest->axes : ready_q_;
    const std::optional<EkiStrike> st = optimizer_->strike(req, near, strike_margin_);
    if (!st) {
      // Unreachable, singular, or a pose beyond a limit or in collision: said once per flight.
      ++strike_unreachable_;
      if (flight != unreachable_flight_) {
        unreachable_flight_ = flight;
        ++refused_;
        refusal(ctx, flight, InterfaceEvent::EkiRefusal::kUnreachable,
                "unreachable: no strike through the hitting point (IK, a singularity, a position limit or a collision)");
      }
      return;
    }
    EkiJointTarget prep = st->preparation;
    prep.velocity_percent = velocity_percent_;
    prep.acceleration_percent = acceleration_percent_;
    const EkiJointTarget through = through_target(*st);
    InterfaceEvent e;
    e.flight = flight;
    e.hitting_time = req.hit_time_s;
    if (strike_phase_ == StrokePhase::kIdle) {
      e.command = InterfaceEvent::EkiCommand::kFirstGuess;
      if (send(ctx, {prep}, "preparation pose", std::move(e))) {
        ++guesses_;
        strike_phase_ = StrokePhase::kApproaching;
        last_prep_ = model_->tool_in_table(prep.q).translation();
        strike_corrections_ = 0;
      }
      return;
    }
    advance_model(now);
    const double pass = optimizer_->pass_time(*replica_, req, {through}, lead + 0.3);
    if (pass >= req.hit_time_s - 0.5 * cycle_ || lead <= min_strike_lead_) {
      // The strike's target and velocity optimised on the model from where the controller is now
      // (a two-target stroke, a pose before the hitting point approximated into the strike's
      // target, was measured no better, also only where the strike alone would miss: docs/robot.md).
      StrikeChoice choice = optimised_strike(req, through);
      // Where the strike would miss the point: the same stroke a little later along the ball's
      // path, where the robot has more time, if the model says the racket meets the ball better there.
      bool shifted = false;
      for (const double dt : req.ball_velocity.squaredNorm() > 0 ? strike_time_shifts_ : std::vector<double>{}) {
        if (!(choice.used.across_path_error_m > strike_shift_miss_)) break;
        const StrokeRequest later = later_along_ball_path(req, dt, Eigen::Vector3d(0, 0, -domain::BallPhysicsOptions{}.gravity));
        std::string problem;
        if (strategy_->refusal_for(later, &problem) != kuka::StrokeRefusal::kNone) continue;
        const std::optional<EkiStrike> st2 = optimizer_->strike(later, near, strike_margin_);
        if (!st2) continue;
        StrikeChoice c2 = optimised_strike(later, through_target(*st2));
        if (c2.used.across_path_error_m < choice.used.across_path_error_m && optimizer_->score(c2.used) < optimizer_->score(choice.used)) {
          choice = std::move(c2);
          req = later;
          shifted = true;
        }
      }
      if (shifted) ++later_strikes_;
      const EkiStrokePrediction& used = choice.used;
      e.command = InterfaceEvent::EkiCommand::kStroke;
      e.stroke_source = InterfaceEvent::StrokeSource::kModel;
      e.hitting_time = req.hit_time_s;
      if (std::isfinite(used.position_error_m)) e.predicted_position_error = used.position_error_m;
      if (std::isfinite(used.velocity_error_mps)) e.predicted_velocity_error = used.velocity_error_mps;
      // A command the client refuses (a target too close to an obstacle) is not tried again every
      // cycle: the strike alone is sent instead, or nothing.
      bool sent = send(ctx, choice.optimised ? choice.plan.targets : std::vector<EkiJointTarget>{choice.alone}, "strike", e);
      if (!sent && choice.optimised) sent = send(ctx, {choice.alone}, "strike (the optimum was refused)", e);
      strike_phase_ = StrokePhase::kStrokeSent;
      sent_request_ = req;
      return_at_ = req.hit_time_s + return_delay_;
      stroke_flight_ = flight;
      if (sent) {
        ++strokes_;
        ++model_strokes_;
        if (choice.plan.accepted && choice.optimised) ++model_strokes_accepted_;
      }
      return;
    }
    const Eigen::Vector3d p = model_->tool_in_table(prep.q).translation();
    if (strike_corrections_ < strategy_->options().max_corrections && (p - last_prep_).norm() >= strategy_->options().min_correction_m) {
      e.command = InterfaceEvent::EkiCommand::kCorrection;
      if (send(ctx, {prep}, "preparation pose, corrected", std::move(e))) {
        ++corrections_;
        ++strike_corrections_;
        last_prep_ = p;
      }
    }
  }

  void try_connect(NodeContext& ctx) {
    if (!realtime_ && next_connect_tick_ > ticks_) return;
    try {
      client_->connect();
    } catch (const std::exception& e) {
      ++connect_failures_;
      next_connect_tick_ = ticks_ + 250;  // virtual time: try again a second later
      if (connect_failures_ <= 3) {
        ctx.log().warn("EKI connect: {}", e.what());
        InterfaceEvent f;
        f.kind = InterfaceEvent::Kind::kConnectFailed;
        f.message = e.what();
        event(ctx, std::move(f));
      }
      return;
    }
    connected_once_ = true;
    connected_at_ = ctx.now().to_seconds();
    KukaLink link;
    link.interface = "eki";
    link.event = "connected";
    publish_link(ctx, link);
    announce_bytes(ctx);  // UDP: the hello
    if (home_on_connect_) go_ready(ctx, InterfaceEvent::EkiCommand::kReadyPose, "ready pose on connect");
  }

  // Virtual time: how many state messages the simulator sent since the last tick. It sends one
  // at its first step at or after each multiple of state_period (steps at multiples of cycle),
  // once a client is connected.
  std::size_t due_states(double prev, double now) const {
    std::size_t n = 0;
    const double first = std::floor(prev / state_period_) + 1;
    for (double k = std::max(first - 2, 0.0);; ++k) {
      const double sent = state_send_time(k);
      if (sent > now + 1e-12) break;
      if (sent > prev + 1e-12 && sent > connected_at_ + 1e-12) ++n;
    }
    return n;
  }

  void on_tick(NodeContext& ctx) {
    ++ticks_;
    const double now = ctx.now().to_seconds();
    if (!client_->connected()) {
      if (!connected_once_ || realtime_) try_connect(ctx);
      prev_tick_ = now;
      if (!client_->connected()) return;
    }
    if (!realtime_) {
      const std::size_t due = due_states(prev_tick_, now);
      if (due > 0 && client_->poll_states(due, virtual_wait_) < due) ++wait_timeouts_;
    }
    prev_tick_ = now;
    const EkiClientStats st = client_->stats();
    if (st.states_received != last_received_) {
      last_received_ = st.states_received;
      if (const auto s = client_->latest_state()) {
        check_model(*s, now);
        publish_state(ctx, *s, now);
      }
    }
    if (use_model_ && latest_request_ && strike_phase_ == StrokePhase::kApproaching && client_->connected()) {
      StrokeRequest req = *latest_request_;
      req.time_s = now;
      if (req.hit_time_s > now) strike_step(ctx, req, latest_flight_);
    }
    if (return_at_ && now >= *return_at_) {
      return_at_.reset();
      completed_flight_ = stroke_flight_;
      strategy_->reset();
      strike_phase_ = StrokePhase::kIdle;
      latest_request_.reset();
      InterfaceEvent e;
      e.kind = InterfaceEvent::Kind::kReturning;
      e.flight = stroke_flight_;
      event(ctx, std::move(e));
      go_ready(ctx, InterfaceEvent::EkiCommand::kReturn, "return to the ready pose");
    }
  }

  void publish_state(NodeContext& ctx, const EkiStateSample& s, double now) {
    msg::RobotState r;
    r.position = s.axes;
    if (have_state_ && now > last_state_time_) r.velocity = (s.axes - last_axes_) / (now - last_state_time_);
    r.commanded = s.axes;  // EKI reports no commanded axes
    r.racket = racket_from_joints(*model_, r.position, r.velocity);
    r.ok = client_->connected();
    r.status = s.state.moving ? "moving" : "standing";
    r.cycle = static_cast<std::int64_t>(last_received_);
    have_state_ = true;
    last_axes_ = s.axes;
    last_state_time_ = now;
    Time stamp = ctx.now();
    if (stamp < last_state_) stamp = last_state_;
    last_state_ = stamp;
    ctx.publish(kState, stamp, std::move(r));
  }

  std::shared_ptr<const domain::RobotModel> model_;
  std::unique_ptr<ApproxPtpStrategy> strategy_;
  // The controller model and the stroke optimiser on it.
  EkiMotionModelOptions model_options_;
  std::optional<EkiMotionModel> replica_;
  std::vector<std::pair<double, std::vector<EkiJointTarget>>> early_commands_;
  std::deque<EkiModelSample> history_;
  std::unique_ptr<EkiStrokeOptimizer> optimizer_;
  bool use_model_ = true;
  double resync_rad_ = 0;
  double model_error_max_ = 0, model_error_sq_ = 0;
  std::int64_t model_checks_ = 0, model_resyncs_ = 0, model_strokes_ = 0, heuristic_strokes_ = 0;
  StrokePhase strike_phase_ = StrokePhase::kIdle;
  std::optional<StrokeRequest> latest_request_, sent_request_;
  std::int64_t latest_flight_ = -1;
  Eigen::Vector3d last_prep_ = Eigen::Vector3d::Zero();
  int strike_corrections_ = 0;
  double strike_margin_ = 0.03, min_strike_lead_ = 0.05;
  std::vector<double> strike_time_shifts_;
  double strike_shift_miss_ = 0.07;
  std::int64_t later_strikes_ = 0;
  std::int64_t model_strokes_accepted_ = 0, strike_unreachable_ = 0, unreachable_flight_ = -2;
  std::unique_ptr<EkiClient> client_;
  EkiClientOptions options_;
  bool realtime_ = false;
  double cycle_ = 0.004, state_period_ = 0.012, virtual_wait_ = 2.0;
  double block_speed_ = 0.05, return_delay_ = 0.3;
  bool home_on_connect_ = true;
  double velocity_percent_ = 100, acceleration_percent_ = 100;
  domain::JointVector ready_q_ = domain::JointVector::Zero();

  bool connected_once_ = false;
  double connected_at_ = 0, prev_tick_ = 0;
  std::int64_t ticks_ = 0, next_connect_tick_ = 0;
  std::uint64_t announced_bytes_ = 0, last_received_ = 0;
  std::int64_t current_flight_ = -2, completed_flight_ = -2, stroke_flight_ = -1;
  std::optional<double> return_at_;
  bool have_state_ = false;
  domain::JointVector last_axes_ = domain::JointVector::Zero();
  double last_state_time_ = 0;
  Time last_state_{}, last_event_{}, last_link_{};
  int refusal_events_ = 0;
  std::int64_t refused_ = 0, strokes_ = 0, guesses_ = 0, corrections_ = 0, returns_ = 0, invalid_ = 0, stale_ = 0,
               ignored_setpoints_ = 0, connect_failures_ = 0, wait_timeouts_ = 0;
};

TOPSPIN_REGISTER_NODE(KukaEkiNode);

}  // namespace
}  // namespace topspin::robot::nodes
