// estimation/MagnusSpin — spin from the trajectory by Magnus force fitting (dissertation
// Appendix B = Tebbe et al. ICRA 2020, section IV-A; ch. 4.2, Tables 4.4-4.5).
//   consumes  observations : topspin.BallObservation (best after estimation/OutlierFilter)
//   produces  spin : topspin.SpinEstimate (one per observation, same stamp; valid, spin [rad/s],
//             confidence in [0, 1], flight, note), timing : topspin.Scalar
//   params    min_observations, min_duration, max_observations, spin_prior_stddev,
//             confidence_scale, max_condition_number, max_spin, max_stddev (plausibility: a fit
//             above either is published valid=false and counted as `implausible`), accept_ill_conditioned,
//             carry_through_bounce, carry_until, expect_from_flights; the physics group (k_M!), the
//             bounce group and the segmentation group.
// Per flight segment a cubic is fitted per axis and M w = a solved by least squares
// (MagnusSpinFitter). The fit divides by k_M: set the SAME k_m here and in the nodes that use
// the spin (estimators, estimation/Predictor) so that the scaling cancels as the paper says; a
// calibrated k_M is the k_m parameter. Every note ends with "k_m=<value>", and consumers rescale
// a spin fitted with another k_M (and warn) so the Magnus acceleration stays the fitted one.
// At a table bounce the spin changes: with carry_through_bounce the last pre-bounce fit is put
// through the bounce model (bounce_model: eq. 3.8's matrix or the friction model, the same
// choice as estimation/Predictor's; velocity from a polynomial through the pre-bounce
// observations at the contact time) and published until the post-bounce observations allow a
// fit of their own: with carry_until confident_fit (the default), one at least as confident as
// the carried spin. Why: the first post-bounce fits rest on a short arc (12-20 observations) and
// are near-worthless (closed-loop serves, seed 1: hitting-spin error w_y +78 +- 78 rad/s with
// them, +2 +- 13 with the carried spin; their confidence 0.00-0.05 against the carried 0.7).
// Expected spin (expect_from_flights = N > 0): a flight's opening segment (up to its first
// bounce) that approaches the robot starts with the mean of the last N approaching flights'
// opening spins (each flight's last fit there), confidence exp(-|their stddev| / confidence_scale),
// standing in like the carried spin until a fit at least as confident (carry_until). Why: an
// opponent who plays alike (a ball machine, a drilled serve) is the best guess before this
// ball's own arc is long enough, and the first fits on 12-20 observations swing by 100 rad/s
// and more (docs/learning.md section 11); an opponent who varies gives a wide spread, a low
// confidence, and the flight's own fits take over early. Fewer than 3 recorded flights: none.
#include <deque>

#include <topspin/plugin.h>

#include "node_common.h"
#include "topspin/estimation/magnus_spin_fit.h"
#include "topspin/estimation/trajectory_polynomial.h"

namespace topspin::estimation::nodes {
namespace {

class MagnusSpinNode final : public Node {
 public:
  static constexpr Input<msg::BallObservation> kIn{"observations", "3D ball positions."};
  static constexpr Output<msg::SpinEstimate> kSpin{"spin", "Spin of the current flight segment (valid=false: none yet)."};
  static constexpr Output<Scalar> kTiming{"timing", "Compute time of each update [s] (label: node name)."};

  static NodeSpec spec() {
    const SpinFitOptions d;
    NodeSpec s("estimation/MagnusSpin", "Spin from the trajectory by Magnus force fitting (Appendix B IV-A).");
    s.input(kIn).output(kSpin).output(kTiming);
    s.param(ParamSpec::integer("min_observations", d.min_observations).range(5, 10000).doc("Fewest observations for a fit."))
        .param(ParamSpec::real("min_duration", d.min_duration).unit("s").range(0, 10)
                   .doc("Shortest time span of the fitted observations (spin shows only over a longer stretch)."))
        .param(ParamSpec::integer("max_observations", d.max_observations).range(5, 100000)
                   .doc("At most this many of the most recent observations of the segment are fitted."))
        .param(ParamSpec::real("spin_prior_stddev", d.spin_prior_stddev).unit("rad/s").range(0, 1e5)
                   .doc("Zero-mean prior on each spin component; 0 = plain least squares (the paper)."))
        .param(ParamSpec::real("confidence_scale", d.confidence_scale).unit("rad/s").range(1e-3, 1e5)
                   .doc("confidence = exp(-|stddev of w| / scale)."))
        .param(ParamSpec::real("max_condition_number", d.max_condition_number).range(1.0001, 1e15)
                   .doc("Above this condition number of M the fit counts as ill-conditioned."))
        .param(ParamSpec::real("max_spin", d.max_spin).unit("rad/s").range(1, 1e5)
                   .doc("Plausibility bound on |w|: a larger fit is not published as valid (~150 rev/s = 940 rad/s is "
                        "about the most a table-tennis ball gets)."))
        .param(ParamSpec::real("max_stddev", d.max_stddev).unit("rad/s").range(1e-3, 1e15)
                   .doc("Bound on the fit's |stddev of w|: a less certain fit is not published as valid."))
        .param(ParamSpec::boolean("accept_ill_conditioned", false)
                   .doc("Publish ill-conditioned fits as valid (their confidence is still reported)."))
        .param(ParamSpec::boolean("carry_through_bounce", true)
                   .doc("After a bounce, publish the last pre-bounce spin put through the bounce model until a new fit."))
        .param(ParamSpec::choice("carry_until", "confident_fit", {"first_fit", "confident_fit"})
                   .doc("The carried (or expected) spin gives way to the segment's first fit, or to the first one at "
                        "least as confident as it."))
        .param(ParamSpec::integer("expect_from_flights", 0).range(0, 1000)
                   .doc("An approaching flight's opening segment starts with the mean opening spin of the last this "
                        "many approaching flights (0 = none; see the header)."));
    add_physics_params(s);
    add_bounce_params(s);
    add_bounce_model_params(s);
    add_segmenter_params(s);
    return s;
  }

  void configure(NodeContext& ctx) override {
    const Params& p = ctx.params();
    SpinFitOptions o;
    o.min_observations = static_cast<int>(p.integer("min_observations"));
    o.min_duration = p.real("min_duration");
    o.max_observations = static_cast<int>(p.integer("max_observations"));
    o.spin_prior_stddev = p.real("spin_prior_stddev");
    o.confidence_scale = p.real("confidence_scale");
    confidence_scale_ = o.confidence_scale;
    o.max_condition_number = p.real("max_condition_number");
    o.max_spin = p.real("max_spin");
    o.max_stddev = p.real("max_stddev");
    accept_ill_ = p.boolean("accept_ill_conditioned");
    carry_ = p.boolean("carry_through_bounce");
    carry_until_confident_ = p.text("carry_until") == "confident_fit";
    expect_from_ = static_cast<std::size_t>(p.integer("expect_from_flights"));
    max_obs_ = o.max_observations;
    const auto model = model_from_params(p, ctx.name());
    k_m_ = model.k_m();
    bounce_ = bounce_model_from_params(p, model.radius(), ctx.name());
    try {
      fitter_.emplace(model, o);
      book_.emplace(segmenter_from_params(p));
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(ctx.name() + ": " + e.what());
    }
    ctx.on(kIn, [this, &ctx](const msg::BallObservation& m, Time stamp) { on_input(ctx, m, stamp); });
  }

  void stop(NodeContext& ctx) override {
    ctx.report("k_m", k_m_);
    ctx.report("estimates", estimates_);
    ctx.report("carried_through_bounce", carried_count_);
    if (expect_from_ > 0) ctx.report("expected_from_flights", expected_count_);
    ctx.report("no_estimates", no_estimates_);
    ctx.report("rejected", rejected_);
    ctx.report("implausible", implausible_);
    ctx.report("flights", flights_);
    ctx.report("warnings", warnings_.count());
    timer_.report(ctx);
  }

 private:
  void publish(NodeContext& ctx, Time stamp, msg::SpinEstimate s, double seconds) {
    ctx.publish(kSpin, stamp, std::move(s));
    if (ctx.connected(kTiming.name)) ctx.publish(kTiming, stamp, Scalar{seconds, ctx.name()});
  }
  std::string k_m_text() const {
    char buf[48];
    std::snprintf(buf, sizeof(buf), "k_m=%.17g", k_m_);  // round-trip exact
    return buf;
  }

  void on_input(NodeContext& ctx, const msg::BallObservation& m, Time stamp) {
    msg::SpinEstimate out;
    out.flight = book_->flight();
    if (!m.position.allFinite() || (last_stamp_ && !(stamp > *last_stamp_))) {
      ++rejected_;
      out.note = "rejected " + describe_observation(m, stamp) +
                 (m.position.allFinite() ? ": time not after the previous observation" : ": non-finite position") +
                 "; " + k_m_text();
      warnings_.warn(ctx, out.note);
      publish(ctx, stamp, std::move(out), 0.0);
      return;
    }
    last_stamp_ = stamp;
    timer_.begin();
    const FlightBook::Step step = book_->add(m, stamp);
    const Observation obs = to_observation(m, stamp);
    if (step.new_flight) {
      ++flights_;
      end_opening_segment();
      opening_ = true;
      expectation_offered_ = false;
      fitter_->reset();
      segment_.clear();
      carried_.reset();
      last_fit_.reset();
    } else if (step.bounce) {
      end_opening_segment();
      // The spin published last goes through the bounce: the fit, or the carried spin still
      // standing in for the post-bounce fits of an earlier bounce.
      std::optional<StandIn> before_bounce;
      if (carry_until_confident_ && carried_) before_bounce = carried_;
      else if (last_fit_) before_bounce = StandIn{last_fit_->spin, last_fit_->confidence, false};
      carried_.reset();
      if (carry_ && before_bounce && segment_.size() >= 3) {
        const std::vector<Observation> pts(segment_.begin(), segment_.end());
        const auto poly = TrajectoryPolynomial::fit(pts, std::min<int>(2, static_cast<int>(pts.size()) - 1));
        if (poly) {
          domain::BallState before;
          before.t = step.segment.bounce_time;
          before.velocity = poly->velocity(step.segment.bounce_time);
          before.spin = before_bounce->spin;
          const domain::BallState after = bounce_.apply(before);
          if (after.spin.allFinite()) carried_ = StandIn{after.spin, before_bounce->confidence, false};
        }
      }
      fitter_->reset();
      segment_.clear();
      last_fit_.reset();
    }
    segment_.push_back(obs);
    while (static_cast<int>(segment_.size()) > max_obs_) segment_.pop_front();
    if (opening_ && !expectation_offered_ && !carried_ && approaching()) {
      expectation_offered_ = true;
      carried_ = expectation();
    }
    const SpinEstimate fit = fitter_->add(obs);
    const double seconds = timer_.end();
    out.flight = step.flight;
    const bool usable = fit.status == SpinFitStatus::kEstimate ||
                        (accept_ill_ && fit.status == SpinFitStatus::kIllConditioned);
    char buf[200];
    if (fit.status == SpinFitStatus::kImplausible) {
      ++implausible_;
      warnings_.warn(ctx, ctx.name() + ": flight " + std::to_string(step.flight) + " at " + to_string(stamp) + ": " +
                              fit.warning + " (published as valid=false or the carried spin)");
    }
    const bool fit_ok = usable && fit.spin.allFinite();
    if (fit_ok && opening_) opening_fit_ = fit.spin;
    const bool fit_wins = fit_ok && (!carried_ || !carry_until_confident_ || fit.confidence >= carried_->confidence);
    if (fit_wins && carry_until_confident_) carried_.reset();  // from here on the post-bounce fits stand
    if (fit_wins) {
      ++estimates_;
      last_fit_ = fit;
      out.valid = true;
      out.spin = fit.spin;
      out.confidence = fit.confidence;
      std::snprintf(buf, sizeof(buf), "magnus fit: %d observations, residual %.3g m/s^2, condition %.3g; ",
                    fit.observations_used, fit.residual_rms, fit.condition_number);
      out.note = buf + k_m_text();
    } else if (carried_) {
      ++(carried_->expected ? expected_count_ : carried_count_);
      out.valid = true;
      out.spin = carried_->spin;
      out.confidence = carried_->confidence;
      if (fit_ok)
        std::snprintf(buf, sizeof(buf), "fit of %d observations less confident: %.3g", fit.observations_used,
                      fit.confidence);
      const std::string why = fit_ok ? std::string(buf) : fit.warning;
      out.note = (carried_->expected
                      ? "expected: the mean opening spin of the last " + std::to_string(recent_openings_.size()) +
                            " approaching flights (" + why + ")"
                      : "pre-bounce magnus fit carried through the bounce model (" + why + ")") +
                 "; " + k_m_text();
    } else {
      ++no_estimates_;
      out.valid = false;
      out.note = (fit.warning.empty() ? std::string("magnus fit: no estimate") : fit.warning) + "; " + k_m_text();
    }
    publish(ctx, stamp, std::move(out), seconds);
  }

  std::optional<MagnusSpinFitter> fitter_;
  std::optional<FlightBook> book_;
  TableBounceModel bounce_;
  std::deque<Observation> segment_;
  std::optional<SpinEstimate> last_fit_;
  // The spin published in place of the segment's own fits: the previous segment's carried
  // through the bounce, or the expected one (expect_from_flights).
  struct StandIn {
    Eigen::Vector3d spin;
    double confidence = 0;
    bool expected = false;
  };
  std::optional<StandIn> carried_;
  // The current segment moves toward the robot (-x), by more than noise.
  bool approaching() const {
    return segment_.size() >= 2 && segment_.back().position.x() < segment_.front().position.x() - 0.02;
  }
  // At the end of a flight's opening segment (its first bounce, or the next flight): record the
  // segment's last fit when the segment approached the robot.
  void end_opening_segment() {
    if (opening_ && opening_fit_ && approaching() && expect_from_ > 0) {
      recent_openings_.push_back(*opening_fit_);
      while (recent_openings_.size() > expect_from_) recent_openings_.pop_front();
    }
    opening_ = false;
    opening_fit_.reset();
  }
  // Mean and confidence (from the spread) of the recorded opening spins; none below 3.
  std::optional<StandIn> expectation() const {
    const std::size_t n = recent_openings_.size();
    if (expect_from_ == 0 || n < 3) return std::nullopt;
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (const auto& w : recent_openings_) mean += w;
    mean /= static_cast<double>(n);
    Eigen::Vector3d var = Eigen::Vector3d::Zero();
    for (const auto& w : recent_openings_) var += (w - mean).cwiseAbs2();
    var /= static_cast<double>(n - 1);
    const double confidence = std::exp(-var.cwiseSqrt().norm() / confidence_scale_);
    if (!mean.allFinite() || !std::isfinite(confidence)) return std::nullopt;
    return StandIn{mean, confidence, true};
  }

  std::optional<Time> last_stamp_;
  std::size_t expect_from_ = 0;
  double confidence_scale_ = 30.0;
  std::deque<Eigen::Vector3d> recent_openings_;
  std::optional<Eigen::Vector3d> opening_fit_;
  bool opening_ = false, expectation_offered_ = false;
  std::int64_t expected_count_ = 0;
  double k_m_ = 0;
  bool accept_ill_ = false, carry_ = true, carry_until_confident_ = true;
  int max_obs_ = 120;
  UpdateTimer timer_;
  WarningLog warnings_;
  std::int64_t estimates_ = 0, carried_count_ = 0, no_estimates_ = 0, rejected_ = 0, flights_ = 0, implausible_ = 0;
};

TOPSPIN_REGISTER_NODE(MagnusSpinNode);

}  // namespace
}  // namespace topspin::estimation::nodes
