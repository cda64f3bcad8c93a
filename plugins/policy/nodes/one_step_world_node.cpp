// policy/OneStepWorld — the paper's one-step simulation (Appendix C IV-A) as a graph node, with the
// ports of the rally graph, so that a stroke policy can be run and trained in a graph before
// the closed-loop simulator exists (graphs/learning_one_step.yaml).
//   produces  trajectory : topspin.PredictedTrajectory  `predictions` per ball, refined (the
//                                                         early ones with position noise)
//   consumes  target     : topspin.StrokeTarget          the policy's racket state per ball
//   produces  outcome    : topspin.StrokeOutcome         the referee's verdict, outcome_delay
//                                                         after the hit
//   params    balls, period, predictions, prediction_lead, early_position_noise, goals,
//             outcome_delay, refuse_speed_above (a stand-in for the robot layer's refusal),
//             hit_window, table_bounce
// Per ball: an incoming human-like stroke is drawn (IncomingBallGenerator, seeded from the
// node's seed); predictions are published prediction_lead .. 0.1 s before the hit; at the hit
// the last valid StrokeTarget for the ball's flight is executed with the elastic racket bounce
// (its face normal = the target's orientation z axis, its velocity = the target's velocity);
// a target whose hitting time is off by more than hit_window misses, and one faster than
// refuse_speed_above is refused (hit = false, as the robot layer would report it).
#include <topspin/plugin.h>

#include <algorithm>
#include <deque>
#include <random>

#include "policy_nodes.h"
#include "stroke_messages.h"
#include "topspin/policy/paper_simulation.h"

namespace topspin::policy {
namespace {

class OneStepWorldNode final : public Node {
 public:
  static constexpr Output<msg::PredictedTrajectory> kTrajectory{"trajectory", "Predictions of each ball at the hitting plane."};
  static constexpr Input<msg::StrokeTarget> kTarget{"target", "The policy's stroke targets."};
  static constexpr Output<msg::StrokeOutcome> kOutcome{"outcome", "Result of each stroke."};

  static NodeSpec spec() {
    return NodeSpec("policy/OneStepWorld",
                    "The one-step simulation of Appendix C IV-A: human-like incoming balls, predictions, elastic racket "
                    "bounce, referee verdicts.")
        .output(kTrajectory)
        .input(kTarget)
        .output(kOutcome)
        .param(ParamSpec::integer("balls", 200).min(1).doc("Balls to play."))
        .param(ParamSpec::real("period", 1.5).unit("s").range(0.02, 60).doc("Time between launches (flights may overlap)."))
        .param(ParamSpec::integer("predictions", 3).min(1).max(20).doc("Predictions per ball."))
        .param(ParamSpec::real("prediction_lead", 0.3).unit("s").range(0.1, 0.4).doc("First prediction this long before the hit."))
        .param(ParamSpec::real("early_position_noise", 0.01).unit("m").range(0, 0.5)
                   .doc("Position noise of the first prediction (decreasing linearly to 0 for the last)."))
        .param(ParamSpec::reals("goals", {2.4, 0.0}).unit("m").doc("Goal schedule x0, y0, ... cycled per ball."))
        .param(ParamSpec::real("outcome_delay", 0.5).unit("s").range(0.01, 1.0).doc("Outcome published this long after the hit."))
        .param(ParamSpec::real("refuse_speed_above", 0.0).unit("m/s").min(0)
                   .doc("Refuse strokes faster than this (the robot layer's refusal); 0: never."))
        .param(ParamSpec::real("hit_window", 0.02).unit("s").positive().doc("Largest hitting-time error that still hits."))
        .param(ParamSpec::choice("table_bounce", "elastic", {"elastic", "eq38"})
                   .doc("Incoming ball's table bounce: the paper's elastic model or eq. 3.8."))
        .rule([](const Params& p) { (void)goals_from_param(p.reals("goals")); });
  }

  void configure(NodeContext& ctx) override {
    const Params& p = ctx.params();
    balls_ = p.integer("balls");
    period_ = Duration::seconds(p.real("period"));
    predictions_ = static_cast<int>(p.integer("predictions"));
    lead_ = p.real("prediction_lead");
    early_noise_ = p.real("early_position_noise");
    goals_ = goals_from_param(p.reals("goals"));  // valid: a rule of the spec
    outcome_delay_ = Duration::seconds(p.real("outcome_delay"));
    refuse_above_ = p.real("refuse_speed_above");
    hit_window_ = p.real("hit_window");
    PaperSimulationOptions so;
    if (p.text("table_bounce") == "eq38") so.incoming.table_bounce = domain::BounceOptions{};
    sim_ = std::make_unique<PaperSimulation>(so);
    rng_.seed(ctx.seed());
    ctx.on(kTarget, [this](const msg::StrokeTarget& t, Time) {
      if (t.valid) targets_[t.flight] = t;
    });
    ctx.add_timer(period_, [this, &ctx] { launch(ctx); });
  }

  void stop(NodeContext& ctx) override {
    ctx.report("balls", launched_);
    ctx.report("strokes", strokes_);
    ctx.report("hits", hits_);
    ctx.report("returns", returns_);
    ctx.report("refused", refused_);
    ctx.report("refused_balls", refused_balls_);
    ctx.report("no_target", no_target_);
    ctx.report("return_rate", strokes_ ? static_cast<double>(returns_) / static_cast<double>(strokes_) : 0.0);
    auto mean_mm = [](const std::vector<double>& e, std::size_t last) {
      if (e.empty()) return 0.0;
      const std::size_t from = e.size() > last ? e.size() - last : 0;
      double s = 0;
      for (std::size_t i = from; i < e.size(); ++i) s += e[i];
      return 1000.0 * s / static_cast<double>(e.size() - from);
    };
    ctx.report("error_to_target_mean_mm", mean_mm(errors_, errors_.size()));
    ctx.report("error_to_target_last50_mm", mean_mm(errors_, 50));
  }

 private:
  void launch(NodeContext& ctx) {
    if (launched_ >= balls_) return;
    const std::int64_t flight = launched_++;
    const Time t0 = ctx.now();
    const IncomingBall ball = sim_->incoming_sampler().sample(rng_);
    const Time t_hit = t0 + Duration::seconds(ball.hit.t);
    std::normal_distribution<double> g(0.0, 1.0);
    for (int k = 0; k < predictions_; ++k) {
      const double before = predictions_ == 1 ? 0.1 : lead_ - (lead_ - 0.1) * k / (predictions_ - 1);
      const double sigma = predictions_ == 1 ? 0.0 : early_noise_ * (1.0 - static_cast<double>(k) / (predictions_ - 1));
      msg::PredictedTrajectory p;
      p.status = msg::PredictedTrajectory::Status::kOk;
      p.flight = flight;
      p.has_bounce = true;
      p.bounce_point = ball.bounce.position;
      p.bounce_time = t0 + Duration::seconds(ball.bounce.t);
      p.hitting_point = ball.hit.position + Eigen::Vector3d(sigma * g(rng_), sigma * g(rng_), sigma * g(rng_));
      p.hitting_time = t_hit;
      p.hitting_velocity = ball.hit.velocity;
      p.hitting_spin = ball.hit.spin;
      p.hitting_plane_x = ball.hit.position.x();
      p.note = "prediction " + std::to_string(k + 1) + "/" + std::to_string(predictions_);
      const Time at = std::max(t0, t_hit - Duration::seconds(before));
      ctx.call_at(at, [this, &ctx, p, at] {
        last_prediction_ = std::max(at, last_prediction_);
        ctx.publish(kTrajectory, last_prediction_, p);
      });
    }
    const GoalVector goal = goals_[static_cast<std::size_t>(flight % static_cast<std::int64_t>(goals_.size()))];
    ctx.call_at(t_hit, [this, &ctx, ball, flight, goal, t_hit] { execute(ctx, ball, flight, goal, t_hit); });
  }

  void execute(NodeContext& ctx, const IncomingBall& ball, std::int64_t flight, const GoalVector& goal, Time t_hit) {
    ++strokes_;
    msg::StrokeOutcome o;
    o.flight = flight;
    o.target = goal;
    o.ball_state_at_hit << ball.hit.position, ball.hit.velocity, ball.hit.spin;
    auto it = targets_.find(flight);
    if (it == targets_.end()) {
      ++no_target_;
      o.note = "missed: no stroke target";
    } else {
      const msg::StrokeTarget t = it->second;
      targets_.erase(it);
      const double speed = t.velocity.norm();
      if (refuse_above_ > 0 && speed > refuse_above_) {
        ++refused_;
        refused_balls_.push_back(flight);
        o.note = "refused: racket speed " + std::to_string(speed) + " m/s above the robot's limit";
      } else if (std::abs((t.hitting_time - t_hit).to_seconds()) > hit_window_) {
        o.note = "missed: racket at the wrong time";
      } else {
        const Eigen::Vector3d n = t.orientation.normalized() * Eigen::Vector3d::UnitZ();
        const StrokeResult r = simulate_return(sim_->model(), ball.hit, n, t.velocity, sim_->options().flight);
        if (r.landed()) {
          ++hits_;
          o.hit = true;
          o.returned = r.returned();
          o.landing_point = r.outcome.head<2>();
          o.height_halfway = r.outcome.z();
          o.error_to_target = (goal - o.landing_point).norm();
          if (o.returned) ++returns_;
          errors_.push_back(o.error_to_target);
          o.landed = true;
          // The one-step simulation tells whether the ball cleared the net (not cleared: kNet,
          // whether it touched the net or fell short) and where it landed (beyond it but off the
          // opponent's half: kOut).
          o.result = o.returned ? msg::StrokeOutcome::Result::kReturned
                     : r.over_net ? msg::StrokeOutcome::Result::kOut
                                  : msg::StrokeOutcome::Result::kNet;
          o.note = r.note;
        } else {
          o.note = "missed: " + r.note;
        }
      }
    }
    if (!o.hit) errors_.push_back((goal - ball.hit.position.head<2>()).norm());
    while (targets_.size() > 64) targets_.erase(targets_.begin());
    ctx.call_at(t_hit + outcome_delay_, [this, &ctx, o, t_hit] {
      last_outcome_ = std::max(last_outcome_, t_hit);  // overlapping flights: keep stamps monotonic
      ctx.publish(kOutcome, last_outcome_, o);
      if (++published_ >= balls_) ctx.finish();
    });
  }

  std::int64_t balls_ = 0, launched_ = 0, published_ = 0;
  Duration period_;
  int predictions_ = 3;
  double lead_ = 0.3, early_noise_ = 0.01, refuse_above_ = 0, hit_window_ = 0.02;
  Duration outcome_delay_;
  std::vector<GoalVector> goals_;
  std::unique_ptr<PaperSimulation> sim_;
  std::mt19937_64 rng_;
  std::map<std::int64_t, msg::StrokeTarget> targets_;
  Time last_prediction_, last_outcome_;
  std::int64_t strokes_ = 0, hits_ = 0, returns_ = 0, refused_ = 0, no_target_ = 0;
  std::vector<double> errors_;
  std::vector<std::int64_t> refused_balls_;
};

TOPSPIN_REGISTER_NODE(OneStepWorldNode);

}  // namespace

}  // namespace topspin::policy
