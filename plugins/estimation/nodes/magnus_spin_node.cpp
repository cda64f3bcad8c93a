// estimation/MagnusSpin — spin from the trajectory by Magnus force fitting (dissertation
// Appendix B = Tebbe et al. ICRA 2020, section IV-A; ch. 4.2, Tables 4.4-4.5).
//   consumes  observations : topspin.BallObservation (best after estimation/OutlierFilter)
//   consumes  logo : topspin.LogoObservation  optional, not used: the port lets a graph switch
//             between MagnusSpin, LogoSpin and FusedSpin by `type:` alone
//   produces  spin : topspin.SpinEstimate (one per observation, same stamp; valid, spin [rad/s],
//             confidence in [0, 1], covariance, fitted_k_m, flight, note), timing : topspin.Scalar
//   params    min_observations, min_duration, max_observations, spin_prior_stddev, prior_weight
//             (fixed | evidence | cross_validation: the prior's weight from the flight itself, with
//             evidence_* and cv_row_weights / cv_holdout_fraction / cv_min_holdout; magnus_spin_fit.h),
//             confidence_scale, max_condition_number, max_spin, max_stddev (plausibility: a fit
//             above either is published valid=false and counted as `implausible`), accept_ill_conditioned,
//             carry_through_bounce, carry_until, fit_through_bounce (+ through_bounce_velocity_stddev,
//             through_bounce_min_observations), expect_from_flights; the physics group ball.* (k_M!), the
//             bounce group and the segmentation group.
// Per flight segment a cubic is fitted per axis and M w = a solved by least squares
// (MagnusSpinFitter). The fit divides by k_M: use the SAME ball.k_m here and in the nodes that use
// the spin (estimators, estimation/Predictor) so that the scaling cancels as the paper says (a
// graph sets it once, settings.ball.k_m); a calibrated k_M is the ball.k_m parameter. Every
// estimate carries it (fitted_k_m), and consumers rescale a spin fitted with another k_M (and
// warn) so the Magnus acceleration stays the fitted one.
// At a table bounce the spin changes: with carry_through_bounce the last pre-bounce fit is put
// through the bounce model (bounce_model: eq. 3.8's matrix or the friction model, the same
// choice as estimation/Predictor's; velocity from a polynomial through the pre-bounce
// observations at the contact time) and published until the post-bounce observations allow a
// fit of their own: with carry_until confident_fit (the default), one at least as confident as
// the carried spin. Why: the first post-bounce fits rest on a short arc (12-20 observations) and
// are near-worthless (closed-loop serves, seed 1: hitting-spin error w_y +78 +- 78 rad/s with
// them, +2 +- 13 with the carried spin; their confidence 0.00-0.05 against the carried 0.7).
// fit_through_bounce: once the post-bounce segment has through_bounce_min_observations, the
// carried spin is the pre-bounce fit refitted with them (fit_spin_through_bounce: the velocity
// just after the contact against the bounce model's spin terms, and the post-bounce fit where
// there is one) and put through the bounce model; it stands like the carried spin. Why: the
// post-bounce flight measures the spin the pre-bounce arc shows worst (the component along the
// flight), and the predictions made after the bounce use this spin. The estimates before the
// bounce do not change.
// Expected spin (expect_from_flights = N > 0): a flight's opening segment (up to its first
// bounce) that approaches the robot starts with the mean of the last N approaching flights'
// opening spins (each flight's last fit there), confidence exp(-|their stddev| / confidence_scale),
// standing in like the carried spin until a fit at least as confident (carry_until). Why: an
// opponent who plays alike (a ball machine, a drilled serve) is the best guess before this
// ball's own arc is long enough, and the first fits on 12-20 observations swing by 100 rad/s
// and more (docs/learning.md section 11); an opponent who varies gives a wide spread, a low
// confidence, and the flight's own fits take over early. Fewer than 3 recorded flights: none.
#include <topspin/plugin.h>

#include "magnus_spin_tracker.h"
#include "node_common.h"

namespace topspin::estimation::nodes {
namespace {

class MagnusSpinNode final : public Node {
 public:
  static constexpr Input<msg::BallObservation> kIn{"observations", "3D ball positions."};
  static constexpr Input<msg::LogoObservation> kLogo{
      "logo", "Not used here: lets a graph switch between the spin sources by type alone.", true};
  static constexpr Output<msg::SpinEstimate> kSpin{"spin", "Spin of the current flight segment (valid=false: none yet)."};
  static constexpr Output<Scalar> kTiming{"timing", "Compute time of each update [s] (label: node name)."};

  static NodeSpec spec() {
    NodeSpec s("estimation/MagnusSpin", "Spin from the trajectory by Magnus force fitting (Appendix B IV-A).");
    s.input(kIn).input(kLogo).output(kSpin).output(kTiming);
    MagnusSpinTracker::add_params(s);
    return s;
  }

  void configure(NodeContext& ctx) override {
    tracker_.emplace(ctx.params());
    ctx.on(kIn, [this, &ctx](const msg::BallObservation& m, Time stamp) { on_input(ctx, m, stamp); });
    if (ctx.connected(kLogo.name)) ctx.on(kLogo, [](const msg::LogoObservation&, Time) {});
  }

  void stop(NodeContext& ctx) override {
    tracker_->report(ctx);
    ctx.report("warnings", warnings_.count());
    timer_.report(ctx);
  }

 private:
  void on_input(NodeContext& ctx, const msg::BallObservation& m, Time stamp) {
    MagnusSpinTracker::Update u = tracker_->add(m, stamp);
    for (const std::string& w : u.warnings) warnings_.warn(ctx, ctx.name() + ": " + w);
    if (!u.rejected) timer_.record(u.seconds);
    ctx.publish(kSpin, stamp, std::move(u.spin));
    if (ctx.connected(kTiming.name)) ctx.publish(kTiming, stamp, Scalar{u.rejected ? 0.0 : u.seconds, ctx.name()});
  }

  std::optional<MagnusSpinTracker> tracker_;
  UpdateTimer timer_;
  WarningLog warnings_;
};

TOPSPIN_REGISTER_NODE(MagnusSpinNode);

}  // namespace
}  // namespace topspin::estimation::nodes
