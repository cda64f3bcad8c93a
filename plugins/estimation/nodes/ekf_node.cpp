// estimation/Ekf — extended Kalman filter on [p, v] with the flight model of eq. 3.1 as state
// transition (dissertation Algorithm 2, ch. 3.2; Appendix A eq. 12).
//   consumes  observations : topspin.BallObservation, spin : topspin.SpinEstimate (optional)
//   produces  state : topspin.BallState (with the filter's 6x6 covariance), timing : topspin.Scalar
//   params    measurement_stddev (R), process_noise (Q), initial_position_stddev,
//             initial_velocity_stddev (P0), init_observations, init_outlier_threshold, min_observations, max_step,
//             integrator; the physics group (k_D, k_M, ...) and the segmentation group.
// Algorithm and option meanings: plugins/estimation/lib/include/topspin/estimation/ekf_estimator.h.
#include "estimator_node.h"
#include "topspin/estimation/ekf_estimator.h"

namespace topspin::estimation::nodes {
namespace {

class EkfNode final : public EstimatorNode {
 public:
  static NodeSpec spec() {
    const EkfOptions d;
    NodeSpec s = base_spec("estimation/Ekf", "Extended Kalman filter with the physical flight model (Algorithm 2).");
    s.param(ParamSpec::real("measurement_stddev", d.measurement_stddev).unit("m").range(1e-5, 0.5)
                .doc("Position measurement noise per axis (R = sigma^2 I3)."))
        .param(ParamSpec::real("process_noise", d.process_noise).unit("m^2/s^3").range(0, 1e4)
                   .doc("White-noise acceleration density q of Q (model error: drag, Magnus, spin); 0 trusts the model."))
        .param(ParamSpec::real("initial_position_stddev", d.initial_position_stddev).unit("m").range(1e-5, 10)
                   .doc("Initial position standard deviation (P0)."))
        .param(ParamSpec::real("initial_velocity_stddev", d.initial_velocity_stddev).unit("m/s").range(1e-4, 100)
                   .doc("Initial velocity standard deviation (P0)."))
        .param(ParamSpec::integer("init_observations", d.init_observations).range(2, 16)
                   .doc("Observations of the least-squares line that initialises p and v."))
        .param(ParamSpec::real("init_outlier_threshold", d.init_outlier_threshold).unit("m").range(0, 10)
                   .doc("Leave-one-out distance an initial observation must meet (else one more is awaited and the odd "
                        "one dropped); 0 disables."))
        .param(ParamSpec::integer("min_observations", d.min_observations).range(2, 1000)
                   .doc("No estimate until this many observations (>= init_observations)."))
        .param(ParamSpec::real("max_step", d.max_step).unit("s").range(1e-5, 0.1).doc("Longest propagation sub-step."))
        .param(ParamSpec::choice("integrator", "rk4", {"rk4", "euler"})
                   .doc("Transition integrator; euler reproduces eq. 12 of Appendix A."));
    add_physics_params(s);
    s.rule([](const Params& p) { (void)EkfNode().make_estimator(p); });  // what the library refuses
    return s;
  }

 protected:
  std::unique_ptr<StateEstimator> make_estimator(const Params& p) override {
    model_k_m_ = model_from_params(p).k_m();
    EkfOptions o;
    o.measurement_stddev = p.real("measurement_stddev");
    o.process_noise = p.real("process_noise");
    o.initial_position_stddev = p.real("initial_position_stddev");
    o.initial_velocity_stddev = p.real("initial_velocity_stddev");
    o.init_observations = static_cast<int>(p.integer("init_observations"));
    o.min_observations = static_cast<int>(p.integer("min_observations"));
    o.init_outlier_threshold = p.real("init_outlier_threshold");
    o.max_step = p.real("max_step");
    o.integrator = integrator_from_text(p.text("integrator"));
    auto e = std::make_unique<EkfEstimator>(model_from_params(p), o);
    ekf_ = e.get();
    return e;
  }
  double model_k_m() const override { return model_k_m_; }
  void fill_state(msg::BallState& s) const override { s.covariance = ekf_->covariance(); }

 private:
  const EkfEstimator* ekf_ = nullptr;
  double model_k_m_ = 0;
};

TOPSPIN_REGISTER_NODE(EkfNode);

}  // namespace
}  // namespace topspin::estimation::nodes
