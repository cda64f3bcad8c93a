// estimation/LmOptimizer — state optimisation by Levenberg-Marquardt with Ceres (dissertation
// Algorithm 4, eq. 3.9): the p, v at the latest observation whose backward-integrated flight
// (eq. 3.1, spin held fixed) best fits the last `window` observations.
//   consumes  observations : topspin.BallObservation, spin : topspin.SpinEstimate (optional)
//   produces  state : topspin.BallState, timing : topspin.Scalar
//   params    window, min_observations, max_step, integrator, differentiation, max_iterations,
//             function_tolerance, parameter_tolerance, warm_start, robust_loss_scale; the
//             physics group and the segmentation group.
// Library: plugins/estimation/lib/include/topspin/estimation/lm_state_estimator.h.
#include "estimator_node.h"
#include "topspin/estimation/lm_state_estimator.h"

namespace topspin::estimation::nodes {
namespace {

class LmOptimizerNode final : public EstimatorNode {
 public:
  static NodeSpec spec() {
    const LmStateOptions d;
    NodeSpec s = base_spec("estimation/LmOptimizer", "State optimisation by Levenberg-Marquardt (Algorithm 4, Ceres).");
    s.param(ParamSpec::integer("window", d.window).range(3, 1000)
                .doc("Number of most recent observations in E(p, v) (eq. 3.9)."))
        .param(ParamSpec::integer("min_observations", d.min_observations).range(3, 1000)
                   .doc("No estimate until this many observations (9 residuals for 6 unknowns at 3)."))
        .param(ParamSpec::real("max_step", d.max_step).unit("s").range(1e-5, 0.1)
                   .doc("Longest integration step of the backward sweep."))
        .param(ParamSpec::choice("integrator", "rk4", {"rk4", "euler"}).doc("Integrator of the backward sweep."))
        .param(ParamSpec::choice("differentiation", "automatic", {"automatic", "numeric_central"})
                   .doc("Jacobian: automatic differentiation (exact) or central differences (the dissertation's)."))
        .param(ParamSpec::integer("max_iterations", d.max_iterations).range(1, 1000).doc("Levenberg-Marquardt iteration limit."))
        .param(ParamSpec::real("function_tolerance", d.function_tolerance).range(0, 1).doc("Ceres relative cost-change tolerance."))
        .param(ParamSpec::real("parameter_tolerance", d.parameter_tolerance).range(0, 1).doc("Ceres relative step tolerance."))
        .param(ParamSpec::boolean("warm_start", d.warm_start)
                   .doc("Start from the previous estimate propagated to the new time (else Algorithm 4 lines 1-2)."))
        .param(ParamSpec::real("robust_loss_scale", d.robust_loss_scale).unit("m").range(0, 1)
                   .doc("Huber loss scale; 0 = plain squares (eq. 3.9)."));
    add_physics_params(s);
    s.rule([](const Params& p) { (void)LmOptimizerNode().make_estimator(p); });  // what the library refuses
    return s;
  }

 protected:
  std::unique_ptr<StateEstimator> make_estimator(const Params& p) override {
    model_k_m_ = model_from_params(p).k_m();
    LmStateOptions o;
    o.window = static_cast<int>(p.integer("window"));
    o.min_observations = static_cast<int>(p.integer("min_observations"));
    o.max_step = p.real("max_step");
    o.integrator = integrator_from_text(p.text("integrator"));
    o.differentiation =
        p.text("differentiation") == "automatic" ? Differentiation::kAutomatic : Differentiation::kNumericCentral;
    o.max_iterations = static_cast<int>(p.integer("max_iterations"));
    o.function_tolerance = p.real("function_tolerance");
    o.parameter_tolerance = p.real("parameter_tolerance");
    o.warm_start = p.boolean("warm_start");
    o.robust_loss_scale = p.real("robust_loss_scale");
    return std::make_unique<LmStateEstimator>(model_from_params(p), o);
  }
  double model_k_m() const override { return model_k_m_; }

 private:
  double model_k_m_ = 0;
};

TOPSPIN_REGISTER_NODE(LmOptimizerNode);

}  // namespace
}  // namespace topspin::estimation::nodes
