#include "node_common.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>

namespace topspin::estimation::nodes {

void add_physics_params(NodeSpec& spec) { domain_params::add_ball_physics_params(spec); }

domain::BallPhysicsOptions physics_from_params(const Params& p) { return domain_params::ball_physics_from_params(p); }

domain::BallFlightModel model_from_params(const Params& p) { return domain::BallFlightModel(physics_from_params(p)); }

void add_bounce_params(NodeSpec& spec) {
  const domain::BounceOptions d;
  spec.param(ParamSpec::real("bounce_tangential", d.tangential_x).range(0, 1.5)
                 .doc("Bounce model (eq. 3.8): horizontal velocity retention alpha_x = alpha_y."))
      .param(ParamSpec::real("bounce_restitution", d.normal_restitution).range(0, 1.2)
                 .doc("Bounce model: normal restitution e, vz+ = -e vz- (the texts' sign slip corrected)."))
      .param(ParamSpec::real("bounce_spin_to_v", d.spin_to_vx).unit("m/rad").range(-0.05, 0.05)
                 .doc("Bounce model: vx+ += beta wy, vy+ -= beta wx (beta_x = -beta_y, isotropic table)."))
      .param(ParamSpec::real("bounce_vy_to_wx", d.vy_to_wx).unit("rad/m").range(-200, 200)
                 .doc("Bounce model: wx+ += gamma_x vy."))
      .param(ParamSpec::real("bounce_vx_to_wy", d.vx_to_wy).unit("rad/m").range(-200, 200)
                 .doc("Bounce model: wy+ += gamma_y vx."))
      .param(ParamSpec::reals("bounce_spin_keep", {d.spin_keep_x, d.spin_keep_y, d.spin_keep_z}).size(3).range(-1.5, 1.5)
                 .doc("Bounce model: spin retention (delta_x, delta_y, delta_z)."));
}

domain::BounceOptions bounce_from_params(const Params& p) {
  domain::BounceOptions o;
  o.tangential_x = o.tangential_y = p.real("bounce_tangential");
  o.normal_restitution = p.real("bounce_restitution");
  o.spin_to_vx = p.real("bounce_spin_to_v");
  o.spin_to_vy = -p.real("bounce_spin_to_v");
  o.vy_to_wx = p.real("bounce_vy_to_wx");
  o.vx_to_wy = p.real("bounce_vx_to_wy");
  const auto& k = p.reals("bounce_spin_keep");
  o.spin_keep_x = k[0];
  o.spin_keep_y = k[1];
  o.spin_keep_z = k[2];
  return o;
}

domain::BallState TableBounceModel::apply(const domain::BallState& before) const {
  return friction ? domain::friction_bounce(before, friction_options).after : domain::apply_bounce(before, linear);
}

void add_bounce_model_params(NodeSpec& spec) {
  const domain::FrictionBounceOptions d;
  spec.param(ParamSpec::choice("bounce_model", "linear", {"linear", "friction"})
                 .doc("Table contact model: the linear matrix of eq. 3.8, or restitution + Coulomb friction "
                      "(sliding/rolling, Nakashima et al. 2010; restitution = bounce_restitution)."))
      .param(ParamSpec::real("bounce_friction", d.friction).range(0, 10)
                 .doc("bounce_model friction: Coulomb friction coefficient ball-table (Nakashima 2010: 0.25)."))
      .param(ParamSpec::real("bounce_restitution_slope", d.restitution_slope).unit("s/m").range(0, 10)
                 .doc("bounce_model friction: restitution = bounce_restitution - slope * |vz|."))
      .param(ParamSpec::real("bounce_inertia_factor", d.inertia_factor).range(0.01, 1)
                 .doc("bounce_model friction: I / (m r^2) of the ball (2/3: thin shell)."));
}

TableBounceModel bounce_model_from_params(const Params& p, double radius) {
  TableBounceModel m;
  m.linear = bounce_from_params(p);
  m.friction = p.text("bounce_model") == "friction";
  m.friction_options.friction = p.real("bounce_friction");
  m.friction_options.restitution = p.real("bounce_restitution");
  m.friction_options.restitution_slope = p.real("bounce_restitution_slope");
  m.friction_options.inertia_factor = p.real("bounce_inertia_factor");
  m.friction_options.radius = radius;
  m.friction_options.validate();  // the ranges of the parameters leave nothing for it to refuse
  return m;
}

void add_segmenter_params(NodeSpec& spec) {
  const FlightSegmenterOptions d;
  spec.param(ParamSpec::real("segment_max_gap", d.max_gap).unit("s").range(0.005, 10)
                 .doc("Flight segmentation: a time gap longer than this starts a new flight."))
      .param(ParamSpec::real("segment_max_speed", d.max_speed).unit("m/s").range(1, 1000)
                 .doc("Flight segmentation: an implied speed between observations above this starts a new flight (another ball)."))
      .param(ParamSpec::real("segment_bounce_max_height", d.bounce_max_height).unit("m").range(0.001, 1)
                 .doc("Flight segmentation: highest ball-centre height of the lowest sample at a bounce."))
      .param(ParamSpec::real("segment_min_vertical_speed", d.min_vertical_speed).unit("m/s").range(0, 20)
                 .doc("Flight segmentation: smallest |v_z| before (down) and after (up) a bounce."))
      .param(ParamSpec::real("segment_reversal_min_speed", d.reversal_min_speed).unit("m/s").range(0, 50)
                 .doc("Flight segmentation: smallest |v_x| on both sides of a direction reversal (racket hit)."))
      .param(ParamSpec::real("segment_table_margin", d.table_margin).unit("m").range(0, 1)
                 .doc("Flight segmentation: margin around the table within which a bounce is accepted."));
  domain_params::add_table_params(spec);
}

FlightSegmenterOptions segmenter_from_params(const Params& p) {
  FlightSegmenterOptions o;
  o.max_gap = p.real("segment_max_gap");
  o.max_speed = p.real("segment_max_speed");
  o.bounce_max_height = p.real("segment_bounce_max_height");
  o.min_vertical_speed = p.real("segment_min_vertical_speed");
  o.reversal_min_speed = p.real("segment_reversal_min_speed");
  o.table_margin = p.real("segment_table_margin");
  o.table = domain_params::table_from_params(p);
  return o;
}

domain::Integrator integrator_from_text(const std::string& name) {
  if (name == "euler") return domain::Integrator::kEuler;
  if (name == "rk4") return domain::Integrator::kRk4;
  throw std::logic_error("integrator_from_text: unknown integrator '" + name + "'");
}

std::string describe_observation(const msg::BallObservation& o, Time stamp) {
  char buf[160];
  std::snprintf(buf, sizeof(buf), "observation at %s (%g, %g, %g) m", to_string(stamp).c_str(), o.position.x(),
                o.position.y(), o.position.z());
  return buf;
}

Eigen::Vector3d spin_for_model(const msg::SpinEstimate& s, double model_k_m, bool* rescaled) {
  if (rescaled) *rescaled = false;
  const auto& fit_k_m = s.fitted_k_m;
  if (!fit_k_m || !(*fit_k_m > 0) || !std::isfinite(*fit_k_m) || !(model_k_m > 0)) return s.spin;
  const double ratio = *fit_k_m / model_k_m;
  if (std::abs(ratio - 1.0) <= 1e-6) return s.spin;  // the same k_M (up to its printed digits)
  if (rescaled) *rescaled = true;
  return s.spin * ratio;
}

FlightSplitter::Step FlightSplitter::add(const msg::BallObservation& o, Time stamp) {
  Step step;
  const Observation obs = to_observation(o, stamp);
  const bool id_changed = o.flight >= 0 && o.flight != last_input_id_;
  if (id_changed && flight_ >= 0) segmenter_.reset();  // the source says: another flight
  step.segment = segmenter_.add(obs);
  if (o.flight >= 0) last_input_id_ = o.flight;
  if (step.segment.event == SegmentEvent::kRejected) {
    step.flight = flight_;
    step.flight_start = flight_start_;
    return step;
  }
  if (step.segment.event == SegmentEvent::kNewFlight || flight_ < 0) {
    step.new_flight = true;
    ++own_count_;
    // Own numbering in a range of its own (ball_flight_id.h): never clashes with a source's ids.
    flight_ = o.flight >= 0 ? o.flight : domain::kEstimatorFlightIdBase + own_count_;
    flight_start_ = stamp;
    post_bounce_ = false;
    bounced_on_robot_half_ = false;
  } else if (step.segment.event == SegmentEvent::kBounce) {
    step.bounce = true;
    post_bounce_ = true;
    if (step.segment.bounce_point.x() < table_.net_x) bounced_on_robot_half_ = true;
  }
  step.flight = flight_;
  step.flight_start = flight_start_;
  return step;
}

void UpdateTimer::record(double seconds) {
  hist_.record(static_cast<std::int64_t>(std::llround(seconds * 1e9)));
}

double UpdateTimer::end() {
  const auto dt = std::chrono::steady_clock::now() - t0_;
  const auto ns = std::chrono::duration_cast<std::chrono::nanoseconds>(dt).count();
  hist_.record(ns);
  return static_cast<double>(ns) * 1e-9;
}

void UpdateTimer::report(NodeContext& ctx) const {
  ctx.report("updates", static_cast<std::int64_t>(hist_.count()));
  ctx.report("update_us_mean", hist_.mean() * 1e-3);
  ctx.report("update_us_p50", static_cast<double>(hist_.quantile(0.5)) * 1e-3);
  ctx.report("update_us_p99", static_cast<double>(hist_.quantile(0.99)) * 1e-3);
  ctx.report("update_us_max", static_cast<double>(hist_.max()) * 1e-3);
}

void WarningLog::warn(NodeContext& ctx, const std::string& text) {
  ++count_;
  if (count_ <= kLimit) {
    ctx.log().warn("{}", text);
  } else if (count_ % 1000 == 0) {
    ctx.log().warn("{} ({} warnings so far; only every 1000th is logged)", text, count_);
  }
}

}  // namespace topspin::estimation::nodes
