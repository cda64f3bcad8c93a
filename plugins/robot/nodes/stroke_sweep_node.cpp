// robot/StrokeSweep — a scripted source of stroke targets for soak tests and demonstrations of the
// robot chain without a ball world: one stroke every `period`, its hitting point moving across
// the hitting area from stroke to stroke (a Lissajous sequence in y and z), each announced `lead`
// before its hitting time and updated every `update_period` the way a predictor's output
// improves: the predicted point and time start off by a seeded random error that shrinks
// linearly to zero at the hit.
//
//   produces  targets : topspin.StrokeTarget  flight = stroke number (1, 2, ...)
//   params    start_time, period, lead, stop_before, update_period, center, amplitude, velocity,
//             pitch_deg (cycled per stroke), position_noise, time_noise, strokes
// Random draws come from a generator seeded with the node's seed: runs are reproducible.
#include <cmath>
#include <random>
#include <vector>

#include <topspin/plugin.h>

#include "robot_nodes.h"

namespace topspin::robot::nodes {
namespace {

constexpr Output<msg::StrokeTarget> kTargets{"targets", "Stroke targets and their updates."};

class StrokeSweepNode final : public Node {
 public:
  static NodeSpec spec() {
    return NodeSpec("robot/StrokeSweep",
                    "Scripted stroke targets (one stroke per period, moving hitting point, improving updates) for soak "
                    "tests and demos.")
        .output(kTargets)
        .param(ParamSpec::real("start_time", 1.0).unit("s").range(0, 1e6).doc("First announcement."))
        .param(ParamSpec::real("period", 1.2).unit("s").range(0.05, 60).doc("Time between hitting times."))
        .param(ParamSpec::real("lead", 0.6).unit("s").range(0.01, 10).doc("A stroke is announced this long before its hitting time."))
        .param(ParamSpec::real("stop_before", 0.05).unit("s").range(0, 10).doc("Last update this long before the hit."))
        .param(ParamSpec::real("update_period", 0.004).unit("s").range(0.001, 1).doc("Updates of the current stroke's target."))
        .param(ParamSpec::reals("center", {0.10, 0.0, 0.30}).size(3).unit("m").range(-2, 3).doc("Centre of the hitting points."))
        .param(ParamSpec::reals("amplitude", {0.0, 0.35, 0.08}).size(3).unit("m").range(0, 2).doc("Half ranges of the hitting points in x, y, z."))
        .param(ParamSpec::reals("velocity", {1.0, 0.0, 0.0}).size(3).unit("m/s").range(-5, 5).doc("Racket velocity at the hit."))
        .param(ParamSpec::reals("pitch_deg", {15.0, -15.0}).unit("deg").range(-60, 60).doc("Racket pitch per stroke, cycled (topspin/backspin-like)."))
        .param(ParamSpec::real("position_noise", 0.05).unit("m").range(0, 1).doc("Initial error of the predicted hitting point."))
        .param(ParamSpec::real("time_noise", 0.02).unit("s").range(0, 1).doc("Initial error of the predicted hitting time."))
        .param(ParamSpec::integer("strokes", 0).range(0, 1000000).doc("Number of strokes (0: until the run ends)."))
        .rule([](const Params& p) {
          if (!(p.real("stop_before") < p.real("lead")))
            throw std::invalid_argument("parameter 'stop_before' must be below 'lead'");
        });
  }

  void configure(NodeContext& ctx) override {
    const Params& p = ctx.params();
    start_ = p.real("start_time");
    period_ = p.real("period");
    lead_ = p.real("lead");
    stop_before_ = p.real("stop_before");
    center_ = vector3(p.reals("center"));
    amplitude_ = vector3(p.reals("amplitude"));
    velocity_ = vector3(p.reals("velocity"));
    pitch_ = p.reals("pitch_deg");
    if (pitch_.empty()) pitch_ = {0.0};
    pos_noise_ = p.real("position_noise");
    time_noise_ = p.real("time_noise");
    strokes_ = p.integer("strokes");
    rng_.seed(ctx.seed());
    ctx.add_timer(Duration::seconds(p.real("update_period")), [this, &ctx] { on_tick(ctx); });
  }

  void stop(NodeContext& ctx) override {
    ctx.report("strokes_announced", announced_);
    ctx.report("updates", updates_);
  }

 private:
  void new_stroke(std::int64_t n) {
    current_ = n;
    std::normal_distribution<double> g(0.0, 1.0);
    err_p_ = Eigen::Vector3d(g(rng_), g(rng_), g(rng_)) * pos_noise_;
    err_t_ = g(rng_) * time_noise_;
    const double k = static_cast<double>(n);
    point_ = center_ + Eigen::Vector3d(amplitude_.x() * std::sin(2 * M_PI * 0.13 * k), amplitude_.y() * std::sin(2 * M_PI * 0.37 * k),
                                       amplitude_.z() * std::sin(2 * M_PI * 0.23 * k + 1.0));
    const double pitch = pitch_[static_cast<std::size_t>(n) % pitch_.size()] * M_PI / 180.0;
    const Eigen::Matrix3d tool = Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()).toRotationMatrix();
    orientation_ = message_orientation_from_tool(tool);
    ++announced_;
  }

  void on_tick(NodeContext& ctx) {
    const double now = ctx.now().to_seconds();
    if (now < start_) return;
    const std::int64_t n = static_cast<std::int64_t>(std::floor((now - start_) / period_));  // 0-based stroke
    if (strokes_ > 0 && n >= strokes_) {
      ctx.finish();
      return;
    }
    const double hit = start_ + lead_ + static_cast<double>(n) * period_;
    const double left = hit - now;
    if (left < stop_before_ || left > lead_) return;
    if (n + 1 != current_) new_stroke(n + 1);
    const double f = left / lead_;  // 1 at the announcement, 0 at the hit
    msg::StrokeTarget t;
    t.valid = true;
    t.hitting_time = Time::from_seconds(hit + err_t_ * f);
    t.position = point_ + err_p_ * f;
    t.orientation = orientation_;
    t.velocity = velocity_;
    t.flight = current_;
    t.note = "sweep";
    ++updates_;
    ctx.publish(kTargets, ctx.now(), std::move(t));
  }

  double start_ = 1, period_ = 1.2, lead_ = 0.6, stop_before_ = 0.05, pos_noise_ = 0.05, time_noise_ = 0.02;
  Eigen::Vector3d center_, amplitude_, velocity_;
  std::vector<double> pitch_;
  std::int64_t strokes_ = 0, current_ = 0, announced_ = 0, updates_ = 0;
  std::mt19937_64 rng_;
  Eigen::Vector3d err_p_ = Eigen::Vector3d::Zero(), point_ = Eigen::Vector3d::Zero();
  double err_t_ = 0;
  Eigen::Quaterniond orientation_ = Eigen::Quaterniond::Identity();
};

TOPSPIN_REGISTER_NODE(StrokeSweepNode);

}  // namespace
}  // namespace topspin::robot::nodes
