// estimation/PolyFit — polynomial state fitting (dissertation Algorithm 3, ch. 3.2): a
// polynomial of degree 2 per axis through the last n = 10 observations, times and values
// normalised; p = P(t_n), v = P'(t_n). The spin input is passed through into the state.
//   consumes  observations : topspin.BallObservation, spin : topspin.SpinEstimate (optional)
//   produces  state : topspin.BallState, timing : topspin.Scalar
//   params    window (n), degree, min_observations; the segmentation group.
// Library: plugins/estimation/lib/include/topspin/estimation/polynomial_state_estimator.h.
#include "estimator_node.h"
#include "topspin/estimation/polynomial_state_estimator.h"

namespace topspin::estimation::nodes {
namespace {

class PolyFitNode final : public EstimatorNode {
 public:
  static NodeSpec spec() {
    const PolynomialStateOptions d;
    NodeSpec s = base_spec("estimation/PolyFit", "Polynomial state fit over the last n observations (Algorithm 3).");
    s.param(ParamSpec::integer("window", d.window).range(2, 1000).doc("Number n of most recent observations fitted (Algorithm 3: 10)."))
        .param(ParamSpec::integer("degree", d.degree).range(1, 3).doc("Polynomial degree per axis (Algorithm 3: 2)."))
        .param(ParamSpec::integer("min_observations", d.min_observations).range(2, 1000)
                   .doc("No estimate until this many observations (> degree, <= window)."));
    s.rule([](const Params& p) { (void)PolyFitNode().make_estimator(p); });  // what the library refuses
    return s;
  }

 protected:
  std::unique_ptr<StateEstimator> make_estimator(const Params& p) override {
    PolynomialStateOptions o;
    o.window = static_cast<int>(p.integer("window"));
    o.degree = static_cast<int>(p.integer("degree"));
    o.min_observations = static_cast<int>(p.integer("min_observations"));
    return std::make_unique<PolynomialStateEstimator>(o);
  }
};

TOPSPIN_REGISTER_NODE(PolyFitNode);

}  // namespace
}  // namespace topspin::estimation::nodes
