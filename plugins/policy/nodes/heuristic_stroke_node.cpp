// policy/HeuristicStroke — the hand-made stroke of dissertation Appendix B VI.
//   consumes  trajectory : topspin.PredictedTrajectory
//             outcome    : topspin.StrokeOutcome (optional, ignored: declared so that
//                          policy/HeuristicStroke and policy/LearnedStroke are interchangeable
//                          by one YAML line in graphs/sim_rally.yaml; counted in the summary)
//   produces  target     : topspin.StrokeTarget (one per prediction, same stamp)
//   params    target, spin end points and their pitch angles, yaw gain/offset, roll, speed;
//             the ball physics group ball.* (domain_params/ball_physics_params.h) of which only
//             `ball.radius` matters here: racket centre = hitting point - radius * face normal
// The rule and the choice of the spin end points: plugins/policy/lib/include/topspin/policy/
// heuristic_stroke.h and docs/learning.md.
#include <topspin/domain_params/ball_physics_params.h>
#include <topspin/plugin.h>

#include "policy_nodes.h"
#include "stroke_messages.h"
#include "topspin/policy/heuristic_stroke.h"

namespace topspin::policy {
namespace {

class HeuristicStrokeNode final : public Node {
 public:
  static constexpr const auto& kTrajectory = kRuleStrokeTrajectory;
  static constexpr const auto& kOutcome = kRuleStrokeOutcome;
  static constexpr const auto& kTarget = kRuleStrokeTarget;

  static NodeSpec spec() {
    const HeuristicOptions d;
    NodeSpec s = NodeSpec("policy/HeuristicStroke",
                          "Heuristic stroke of Appendix B VI: pitch linear in the ball's y spin, yaw and roll from the "
                          "hitting point's y, ~1 m/s toward the opponent.")
        .input(kTrajectory)
        .input(kOutcome)
        .output(kTarget)
        .param(ParamSpec::reals("target", {2.4, 0.0}).size(2).unit("m").doc("Target point (x, y) on the opponent's half."))
        .param(ParamSpec::real("topspin_spin_y", d.topspin_spin_y).unit("rad/s").max(0)
                   .doc("Topspin end point of the interpolation (w_y < 0). Default: mean of Table 4.5's topspin medians "
                        "(-24.4 rev/s); the text's -360 deg/s is -6.283 rad/s."))
        .param(ParamSpec::real("topspin_pitch_deg", 28.0).unit("deg").range(-80, 80).doc("Pitch (y angle) at the topspin end point."))
        .param(ParamSpec::real("backspin_spin_y", d.backspin_spin_y).unit("rad/s").min(0)
                   .doc("Backspin end point (w_y > 0). Default: mean of Table 4.5's backspin medians (+18.5 rev/s); the "
                        "text's +360 deg/s is 6.283 rad/s."))
        .param(ParamSpec::real("backspin_pitch_deg", -40.0).unit("deg").range(-80, 80).doc("Pitch at the backspin end point."))
        .param(ParamSpec::real("yaw_gain", d.yaw_gain).range(-2, 2).doc("Yaw = gain * atan2(target_y - y, target_x - x) + offset."))
        .param(ParamSpec::real("yaw_offset_deg", 0.0).unit("deg").range(-60, 60).doc("Yaw offset."))
        .param(ParamSpec::real("roll_deg", 0.0).unit("deg").range(-180, 180).doc("Roll (x angle) at y = 0."))
        .param(ParamSpec::real("roll_per_m_deg", 0.0).unit("deg/m").range(-360, 360).doc("Roll change per metre of hitting y."))
        .param(ParamSpec::real("speed", d.speed).unit("m/s").range(0.05, 5.0).doc("Racket speed toward the opponent (+x)."))
        .rule([](const Params& p) { options_from(p).validate(); });
    // The group every stroke and estimator declares, so that one graph value (radius) means the
    // same ball to all of them; the heuristic reads only the radius.
    domain_params::add_ball_physics_params(s);
    return s;
  }

  // The options for validated parameters; validation checks them (a rule of the spec) before
  // configure builds them again.
  static HeuristicOptions options_from(const Params& p) {
    HeuristicOptions o;
    o.target = GoalVector(p.reals("target")[0], p.reals("target")[1]);
    o.topspin_spin_y = p.real("topspin_spin_y");
    o.topspin_pitch = deg_to_rad(p.real("topspin_pitch_deg"));
    o.backspin_spin_y = p.real("backspin_spin_y");
    o.backspin_pitch = deg_to_rad(p.real("backspin_pitch_deg"));
    o.yaw_gain = p.real("yaw_gain");
    o.yaw_offset = deg_to_rad(p.real("yaw_offset_deg"));
    o.roll.offset = deg_to_rad(p.real("roll_deg"));
    o.roll.per_metre = deg_to_rad(p.real("roll_per_m_deg"));
    o.speed = p.real("speed");
    return o;
  }

  void configure(NodeContext& ctx) override {
    const Params& p = ctx.params();
    o_ = options_from(p);  // valid: a rule of the spec
    radius_ = domain_params::ball_physics_from_params(p).radius;
    auto stroke = [this](const msg::PredictedTrajectory& pred, const StateVector& state) {
      const HeuristicStrokeResult h = heuristic_stroke(state, o_);
      char note[96];
      std::snprintf(note, sizeof(note), "heuristic: w_y %.1f rad/s -> pitch %.1f deg", state(7), rad_to_deg(h.action(kPitch)));
      return make_stroke_target(pred, h.action, h.roll, radius_, note);
    };
    publish_stroke_per_prediction(ctx, kTrajectory, kOutcome, kTarget, counters_, stroke);
  }

  void stop(NodeContext& ctx) override { counters_.report(ctx); }

 private:
  HeuristicOptions o_;
  double radius_ = 0.02;
  StrokeCounters counters_;
};

TOPSPIN_REGISTER_NODE(HeuristicStrokeNode);

}  // namespace

}  // namespace topspin::policy
