// estimation/CurveFit — curve fitting with a Tikhonov curvature prior and post-bounce
// polynomials (Tebbe et al. 2018 = dissertation Appendix A section 2.2, eqs. 3-8).
//   consumes  observations : topspin.BallObservation, spin : topspin.SpinEstimate (optional)
//   produces  state : topspin.BallState (p = P(t_n), v = P'(t_n)), timing : topspin.Scalar,
//             polynomial_prediction : topspin.PredictedTrajectory (optional output: the 2018
//             method's own prediction of bounce and hitting point from the polynomials, eqs. 3-5,
//             without the flight model; publish only when connected)
//   params    curvature_weight (lambda), curvature_prior, prior, min_observations,
//             max_observations, bounce_velocity_factor, bounce_curvature_factor, plane_x,
//             max_duration, sample_interval; the physics group (model prior), the bounce group
//             (spin after the contact) and the segmentation group.
// Library: plugins/estimation/lib/include/topspin/estimation/curve_fit_estimator.h.
#include "estimator_node.h"
#include "prediction_message.h"
#include "topspin/estimation/curve_fit_estimator.h"

namespace topspin::estimation::nodes {
namespace {

class CurveFitNode final : public EstimatorNode {
 public:
  static constexpr Output<msg::PredictedTrajectory> kPolyPrediction{
      "polynomial_prediction", "Bounce and hitting point from the fitted polynomials (Appendix A eqs. 3-5)."};

  static NodeSpec spec() {
    const CurveFitOptions d;
    NodeSpec s = base_spec("estimation/CurveFit",
                           "Curve fitting with a Tikhonov curvature prior and post-bounce polynomials (Appendix A).");
    s.output(kPolyPrediction);
    s.param(ParamSpec::real("curvature_weight", d.curvature_weight).unit("s^2").range(0, 10)
                .doc("Tikhonov weight lambda on (P'' - a_prior) (eq. 8): observation noise / prior uncertainty; 0 = plain "
                     "least squares (eq. 6)."))
        .param(ParamSpec::reals("curvature_prior", {d.curvature_prior.x(), d.curvature_prior.y(), d.curvature_prior.z()})
                   .size(3).unit("m/s^2").range(-100, 100)
                   .doc("Prior curvature P'' per axis (prior=constant, and the first pass of the model priors)."))
        .param(ParamSpec::choice("prior", "model_flight_average", {"constant", "model_local", "model_flight_average"})
                   .doc("Source of the prior: the constant above, the flight model's acceleration at the mid-window "
                        "velocity, or its mean acceleration from the first observation to the bounce."))
        .param(ParamSpec::integer("min_observations", d.min_observations).range(2, 1000)
                   .doc("No estimate until this many observations (>= 2 with a prior, >= 3 without)."))
        .param(ParamSpec::integer("max_observations", d.max_observations).range(2, 100000)
                   .doc("At most this many of the most recent observations are fitted."))
        .param(ParamSpec::reals("bounce_velocity_factor",
                                {d.bounce_velocity_factor.x(), d.bounce_velocity_factor.y(), d.bounce_velocity_factor.z()})
                   .size(3).range(-2, 2).doc("Post-bounce velocity factors s (eq. 4), for polynomial_prediction."))
        .param(ParamSpec::reals("bounce_curvature_factor",
                                {d.bounce_curvature_factor.x(), d.bounce_curvature_factor.y(), d.bounce_curvature_factor.z()})
                   .size(3).range(-2, 2).doc("Post-bounce curvature factors a (eq. 5), for polynomial_prediction."))
        .param(ParamSpec::real("plane_x", d.plane_x).unit("m").range(-1, 2.74).doc("Hitting plane x of polynomial_prediction."))
        .param(ParamSpec::real("max_duration", d.max_duration).unit("s").range(0.01, 10)
                   .doc("Longest polynomial prediction after the latest observation."))
        .param(ParamSpec::real("sample_interval", d.sample_interval).unit("s").range(0, 1)
                   .doc("Spacing of the samples of polynomial_prediction; 0 = none."));
    add_physics_params(s);
    add_bounce_params(s);
    s.rule([](const Params& p) { (void)CurveFitNode().make_estimator(p); });  // what the library refuses
    return s;
  }

 protected:
  std::unique_ptr<StateEstimator> make_estimator(const Params& p) override {
    const auto model = model_from_params(p);
    model_k_m_ = model.k_m();
    CurveFitOptions o;
    auto v3 = [&](const char* name) {
      const auto& r = p.reals(name);
      return Eigen::Vector3d(r[0], r[1], r[2]);
    };
    o.curvature_weight = p.real("curvature_weight");
    o.curvature_prior = v3("curvature_prior");
    const std::string& prior = p.text("prior");
    o.prior = prior == "constant"      ? CurvaturePrior::kConstant
              : prior == "model_local" ? CurvaturePrior::kModelLocal
                                       : CurvaturePrior::kModelFlightAverage;
    o.min_observations = static_cast<int>(p.integer("min_observations"));
    o.max_observations = static_cast<int>(p.integer("max_observations"));
    o.bounce_velocity_factor = v3("bounce_velocity_factor");
    o.bounce_curvature_factor = v3("bounce_curvature_factor");
    o.plane_x = p.real("plane_x");
    o.table = domain_params::table_from_params(p);
    o.max_duration = p.real("max_duration");
    o.sample_interval = p.real("sample_interval");
    o.bounce = bounce_from_params(p);
    plane_x_ = o.plane_x;
    sample_interval_ = o.sample_interval;
    auto e = std::make_unique<CurveFitEstimator>(model, o);
    curve_ = e.get();
    return e;
  }
  double model_k_m() const override { return model_k_m_; }

  void after_update(NodeContext& ctx, const StateEstimate& est, Time stamp, std::int64_t flight,
                    bool bounced_on_robot_half) override {
    if (!ctx.connected(kPolyPrediction.name)) return;
    msg::PredictedTrajectory out;
    if (est.has_estimate()) {
      out = to_message(curve_->predict(bounced_on_robot_half), flight, plane_x_, sample_interval_);
    } else {
      out.status = msg::PredictedTrajectory::Status::kNoEstimate;
      out.note = "curve fit: no estimate yet";
      out.flight = flight;
      out.hitting_plane_x = plane_x_;
    }
    ctx.publish(kPolyPrediction, stamp, std::move(out));
  }

 private:
  const CurveFitEstimator* curve_ = nullptr;
  double model_k_m_ = 0, plane_x_ = 0.1, sample_interval_ = 0.005;
};

TOPSPIN_REGISTER_NODE(CurveFitNode);

}  // namespace
}  // namespace topspin::estimation::nodes
