// policy/ModelStroke — the face angle that lands the return on the target, by inverting the
//   racket rebound and flight model (plugins/policy/lib/include/topspin/policy/model_stroke.h).
//   consumes  trajectory : topspin.PredictedTrajectory
//             outcome    : topspin.StrokeOutcome (optional, ignored: interchangeable with
//                          policy/HeuristicStroke and policy/LearnedStroke by one YAML line)
//   produces  target     : topspin.StrokeTarget (one per prediction, same stamp; its note holds the
//                          model's predicted landing point)
//   params    target, speeds, speed_choice (which of several speeds wins); the rubber
//             (rubber_restitution, rubber_restitution_slope, rubber_min_restitution,
//             rubber_friction, rubber_tangential_restitution); the ball
//             physics group (domain_params/ball_physics_params.h: ball.k_d, ball.k_m, ball.gravity,
//             ball.radius, ...: the estimators' group, so the graph's settings.ball sets both); net_clearance;
//             yaw/pitch ranges; roll; min_hit_height, max_hit_delay (a low rising ball is met
//             later along its flight, where it is higher: the target's time and point move),
//             min_hit_height_band (that choice kept steady within a flight).
// The model is as good as its calibration: docs/rally.md measures it with the simulated rubber's
// values and with deliberately wrong ones.
#include <topspin/domain_params/ball_physics_params.h>
#include <topspin/domain_params/table_params.h>
#include <topspin/plugin.h>

#include "policy_nodes.h"
#include "stroke_messages.h"
#include "topspin/policy/model_stroke.h"

namespace topspin::policy {
namespace {

class ModelStrokeNode final : public Node {
 public:
  static constexpr const auto& kTrajectory = kRuleStrokeTrajectory;
  static constexpr const auto& kOutcome = kRuleStrokeOutcome;
  static constexpr const auto& kTarget = kRuleStrokeTarget;

  static NodeSpec spec() {
    const ModelStrokeOptions d;
    NodeSpec s = NodeSpec("policy/ModelStroke",
                    "Face angles that land the return on the target by inverting a racket rebound + flight model; "
                    "racket velocity toward the opponent as the heuristic's.")
        .input(kTrajectory)
        .input(kOutcome)
        .output(kTarget)
        .param(ParamSpec::reals("target", {2.4, 0.0}).size(2).unit("m").doc("Target point (x, y) on the opponent's half."))
        .param(ParamSpec::reals("speeds", d.speeds).unit("m/s").range(0.05, 5.0)
                   .doc("Racket speeds toward the opponent (+x) to try (speed_choice says which wins)."))
        .param(ParamSpec::choice("speed_choice", "nearest", {"nearest", "first_on_target"})
                   .doc("nearest: the speed whose return lands nearest the target; first_on_target: the first speed in "
                        "the list whose return lands on the target (within the model's tolerance), else the nearest - "
                        "the choice does not flip between speeds that both reach it as the prediction is updated."))
        .param(ParamSpec::real("rubber_restitution", d.rubber.restitution).range(0, 1)
                   .doc("Normal restitution ball-rubber at vanishing impact speed."))
        .param(ParamSpec::real("rubber_restitution_slope", d.rubber.restitution_slope).unit("s/m").range(0, 1)
                   .doc("Decrease of the restitution per m/s of normal impact speed."))
        .param(ParamSpec::real("rubber_min_restitution", d.rubber.min_restitution).range(0, 1)
                   .doc("Lower bound of the restitution."))
        .param(ParamSpec::real("rubber_friction", d.rubber.friction).range(0, 10).doc("Coulomb friction ball-rubber."))
        .param(ParamSpec::real("rubber_tangential_restitution", d.rubber.tangential_restitution).range(0, 1)
                   .doc("Tangential restitution at grip (elastic rebound of the rubber)."))
        .param(ParamSpec::real("net_clearance", d.net_clearance).unit("m").range(0, 0.5)
                   .doc("Required height of the ball's bottom above the net's top edge."))
        .param(ParamSpec::reals("yaw_range_deg", {-40.0, 40.0}).size(2).unit("deg").range(-80, 80).doc("Yaw range."))
        .param(ParamSpec::reals("pitch_range_deg", {-60.0, 45.0}).size(2).unit("deg").range(-80, 80).doc("Pitch range."))
        .param(ParamSpec::real("roll_deg", 0.0).unit("deg").range(-180, 180).doc("Roll (x angle) at y = 0."))
        .param(ParamSpec::real("roll_per_m_deg", 0.0).unit("deg/m").range(-360, 360).doc("Roll change per metre of hitting y."))
        .param(ParamSpec::real("min_hit_height", d.min_hit_height).unit("m").range(0, 1)
                   .doc("A rising ball lower than this above the table at the hitting plane is met later along its "
                        "flight, where it is this high (0: off)."))
        .param(ParamSpec::real("max_hit_delay", d.max_hit_delay).unit("s").range(0, 0.3)
                   .doc("At most this long after the plane crossing."))
        .param(ParamSpec::real("min_hit_height_band", d.min_hit_height_band).unit("m").range(0, 0.2)
                   .doc("Hysteresis of min_hit_height within a flight: a ball met later stays met later until it is this "
                        "much higher at the plane, and the other way round (0: every prediction decides anew)."));
    // The return's flight; its radius is also the rubber's contact radius and the racket centre's
    // offset behind the ball centre (racket centre = hitting point - radius * face normal).
    domain_params::add_ball_physics_params(s);
    domain_params::add_table_params(s, /*surface_z_supported=*/false);  // the return's flight: net, landing
    s.rule([](const Params& p) { options_from(p).validate(); });
    return s;
  }

  // The options for validated parameters; validation checks them (a rule of the spec) before
  // configure builds them again.
  static ModelStrokeOptions options_from(const Params& p) {
    ModelStrokeOptions o;
    o.target = GoalVector(p.reals("target")[0], p.reals("target")[1]);
    o.speeds = p.reals("speeds");
    o.speed_choice = p.text("speed_choice") == "first_on_target" ? ModelStrokeOptions::SpeedChoice::kFirstOnTarget
                                                                  : ModelStrokeOptions::SpeedChoice::kNearest;
    o.table = domain_params::table_from_params(p);
    o.rubber.restitution = p.real("rubber_restitution");
    o.rubber.restitution_slope = p.real("rubber_restitution_slope");
    o.rubber.min_restitution = p.real("rubber_min_restitution");
    o.rubber.friction = p.real("rubber_friction");
    o.rubber.tangential_restitution = p.real("rubber_tangential_restitution");
    o.flight = domain_params::ball_physics_from_params(p);
    o.rubber.radius = o.flight.radius;
    o.net_clearance = p.real("net_clearance");
    o.yaw_min = deg_to_rad(p.reals("yaw_range_deg")[0]);
    o.yaw_max = deg_to_rad(p.reals("yaw_range_deg")[1]);
    o.pitch_min = deg_to_rad(p.reals("pitch_range_deg")[0]);
    o.pitch_max = deg_to_rad(p.reals("pitch_range_deg")[1]);
    o.roll.offset = deg_to_rad(p.real("roll_deg"));
    o.roll.per_metre = deg_to_rad(p.real("roll_per_m_deg"));
    o.min_hit_height = p.real("min_hit_height");
    o.max_hit_delay = p.real("max_hit_delay");
    o.min_hit_height_band = p.real("min_hit_height_band");
    return o;
  }

  void configure(NodeContext& ctx) override {
    const Params& p = ctx.params();
    o_ = options_from(p);  // valid: a rule of the spec
    radius_ = o_.flight.radius;
    auto stroke = [this](const msg::PredictedTrajectory& pred, const StateVector& state) {
      const std::optional<double> previous =
          pred.flight >= 0 && pred.flight == later_flight_ ? std::optional<double>(later_delay_) : std::nullopt;
      const LaterHit later = later_hit(state, o_, previous);
      later_flight_ = pred.flight;
      later_delay_ = later.delay;
      const msg::PredictedTrajectory at = moved_to_later_hit(pred, later);
      if (later.delay > 0) ++later_hits_;
      const ModelStrokeResult m = model_stroke(later.state, o_);
      char note[160];
      if (m.ok) {
        std::snprintf(note, sizeof(note), "model: pitch %.1f deg, yaw %.1f deg, %.2f m/s -> lands (%.2f, %.2f), %.0f mm off",
                      rad_to_deg(m.action(kPitch)), rad_to_deg(m.action(kYaw)), m.action(kSpeed), m.predicted.landing.x(),
                      m.predicted.landing.y(), 1000 * m.error);
        error_sum_ += m.error;
        ++solved_;
      } else {
        // Still a stroke (the mirror-law yaw, a vertical face): a ball the model cannot return is
        // better met than let pass; counted.
        std::snprintf(note, sizeof(note), "model: %s; vertical face", m.reason.c_str());
        ++unsolved_;
      }
      return make_stroke_target(at, m.action, m.roll, radius_, note);
    };
    publish_stroke_per_prediction(ctx, kTrajectory, kOutcome, kTarget, counters_, stroke);
  }

  void stop(NodeContext& ctx) override {
    counters_.report(ctx);
    ctx.report("solved", solved_);
    ctx.report("unsolved", unsolved_);
    ctx.report("model_landing_error_mean_mm", solved_ ? 1000 * error_sum_ / static_cast<double>(solved_) : 0.0);
    ctx.report("later_hits", later_hits_);
  }

 private:
  ModelStrokeOptions o_;
  double radius_ = 0.02;
  double error_sum_ = 0;
  StrokeCounters counters_;
  std::int64_t solved_ = 0, unsolved_ = 0, later_hits_ = 0;
  std::int64_t later_flight_ = -1;  // the flight of the last later_hit choice, and its delay
  double later_delay_ = 0;
};

TOPSPIN_REGISTER_NODE(ModelStrokeNode);

}  // namespace

}  // namespace topspin::policy
