#include "magnus_spin_tracker.h"

#include <cmath>
#include <cstdio>

#include "topspin/estimation/trajectory_polynomial.h"

namespace topspin::estimation::nodes {

void MagnusSpinTracker::add_params(NodeSpec& s) {
  const SpinFitOptions d;
  s.param(ParamSpec::integer("min_observations", d.min_observations).range(5, 10000).doc("Fewest observations for a fit."))
      .param(ParamSpec::real("min_duration", d.min_duration).unit("s").range(0, 10)
                 .doc("Shortest time span of the fitted observations (spin shows only over a longer stretch)."))
      .param(ParamSpec::integer("max_observations", d.max_observations).range(5, 100000)
                 .doc("At most this many of the most recent observations of the segment are fitted."))
      .param(ParamSpec::real("spin_prior_stddev", d.spin_prior_stddev).unit("rad/s").range(0, 1e5)
                 .doc("Zero-mean prior on each spin component; 0 = plain least squares (the paper). With "
                      "prior_weight = evidence a floor the evidence prior adds to."))
      .param(ParamSpec::choice("prior_weight", "fixed", {"fixed", "evidence", "cross_validation"})
                 .doc("'fixed': spin_prior_stddev; 'evidence': the prior's stddev chosen per fit and per eigen-direction "
                      "of the fit from the flight itself, the largest marginal likelihood with the row noise estimated "
                      "from the residuals (magnus_spin_fit.h); 'cross_validation': the evidence prior with its row "
                      "weight chosen from cv_row_weights by predicting the window's latest observations from a fit of "
                      "the earlier ones."))
      .param(ParamSpec::real("evidence_tau_min", d.evidence_tau_min).unit("rad/s").range(1e-3, 1e5)
                 .doc("prior_weight = evidence: lower bound on each direction's prior stddev."))
      .param(ParamSpec::real("evidence_tau_max", d.evidence_tau_max).unit("rad/s").range(1e-3, 1e6)
                 .doc("prior_weight = evidence: upper bound on each direction's prior stddev (>= evidence_tau_min)."))
      .param(ParamSpec::real("evidence_row_weight", d.evidence_row_weight).range(1e-6, 1)
                 .doc("prior_weight = evidence: each row of the fit counts as this fraction of an independent "
                      "observation (the rows of one cubic are correlated)."))
      .param(ParamSpec::reals("cv_row_weights", d.cv_row_weights).range(1e-9, 1)
                 .doc("prior_weight = cross_validation: the evidence row weights tried (large: nearly the plain fit; "
                      "small: nearly no spin)."))
      .param(ParamSpec::real("cv_holdout_fraction", d.cv_holdout_fraction).range(0.01, 0.5)
                 .doc("prior_weight = cross_validation: the fraction of the window's latest observations held out."))
      .param(ParamSpec::integer("cv_min_holdout", d.cv_min_holdout).range(2, 10000)
                 .doc("prior_weight = cross_validation: fewest observations held out; a shorter window uses "
                      "evidence_row_weight."))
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
      .param(ParamSpec::boolean("fit_through_bounce", false)
                 .doc("After a bounce, refit the pre-bounce spin with the post-bounce observations (the velocity just "
                      "after the contact through the bounce model's spin terms, and the post-bounce segment's own fit "
                      "where it has one) and carry that one through the bounce model instead (magnus_spin_fit.h)."))
      .param(ParamSpec::real("through_bounce_velocity_stddev", 0.1).unit("m/s").range(1e-4, 100)
                 .doc("fit_through_bounce: noise per axis of the post-bounce velocity against the bounce model's "
                      "(the velocity estimates' and the model's own error)."))
      .param(ParamSpec::integer("through_bounce_min_observations", 6).range(4, 10000)
                 .doc("fit_through_bounce: fewest post-bounce observations before the refit."))
      .param(ParamSpec::integer("expect_from_flights", 0).range(0, 1000)
                 .doc("An approaching flight's opening segment starts with the mean opening spin of the last this "
                      "many approaching flights (0 = none; see estimation/MagnusSpin)."));
  s.rule([](const Params& p) {
    if (p.real("evidence_tau_max") < p.real("evidence_tau_min"))
      throw std::invalid_argument("evidence_tau_max must be >= evidence_tau_min");
    if (p.reals("cv_row_weights").empty())
      throw std::invalid_argument("cv_row_weights must name at least one row weight");
  });
  // Every other option the spin fit refuses (max_observations against min_observations, ...).
  s.rule([](const Params& p) { (void)MagnusSpinTracker(p); });
  add_physics_params(s);
  add_bounce_params(s);
  add_bounce_model_params(s);
  add_segmenter_params(s);
}

MagnusSpinTracker::MagnusSpinTracker(const Params& p) {
  SpinFitOptions o;
  o.min_observations = static_cast<int>(p.integer("min_observations"));
  o.min_duration = p.real("min_duration");
  o.max_observations = static_cast<int>(p.integer("max_observations"));
  o.spin_prior_stddev = p.real("spin_prior_stddev");
  const std::string& weight = p.text("prior_weight");
  o.prior_weight = weight == "evidence"           ? SpinPriorWeight::kEvidence
                   : weight == "cross_validation" ? SpinPriorWeight::kCrossValidation
                                                  : SpinPriorWeight::kFixed;
  o.cv_row_weights = p.reals("cv_row_weights");
  o.cv_holdout_fraction = p.real("cv_holdout_fraction");
  o.cv_min_holdout = static_cast<int>(p.integer("cv_min_holdout"));
  o.evidence_tau_min = p.real("evidence_tau_min");
  o.evidence_tau_max = p.real("evidence_tau_max");
  o.evidence_row_weight = p.real("evidence_row_weight");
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
  through_bounce_ = p.boolean("fit_through_bounce");
  through_bounce_velocity_stddev_ = p.real("through_bounce_velocity_stddev");
  through_bounce_min_ = static_cast<int>(p.integer("through_bounce_min_observations"));
  fit_options_ = o;
  const auto model = model_from_params(p);
  model_.emplace(model);
  k_m_ = model.k_m();
  bounce_ = bounce_model_from_params(p, model.radius());
  fitter_.emplace(model, o);
  book_.emplace(segmenter_from_params(p));
}

void MagnusSpinTracker::report(NodeContext& ctx) const {
  ctx.report("k_m", k_m_);
  ctx.report("estimates", estimates_);
  ctx.report("carried_through_bounce", carried_count_);
  if (expect_from_ > 0) ctx.report("expected_from_flights", expected_count_);
  ctx.report("no_estimates", no_estimates_);
  ctx.report("rejected", rejected_);
  ctx.report("implausible", implausible_);
  ctx.report("flights", flights_);
  if (through_bounce_) ctx.report("fitted_through_bounce", fitted_through_bounce_);
}

std::string MagnusSpinTracker::k_m_text() const {
  char buf[48];
  std::snprintf(buf, sizeof(buf), "k_m=%.17g", k_m_);
  return buf;
}

MagnusSpinTracker::Update MagnusSpinTracker::add(const msg::BallObservation& m, Time stamp) {
  Update u;
  msg::SpinEstimate& out = u.spin;
  out.flight = book_->flight();
  out.fitted_k_m = k_m_;
  if (!m.position.allFinite() || (last_stamp_ && !(stamp > *last_stamp_))) {
    ++rejected_;
    u.rejected = true;
    out.note = "rejected " + describe_observation(m, stamp) +
               (m.position.allFinite() ? ": time not after the previous observation" : ": non-finite position") +
               "; " + k_m_text();
    u.warnings.push_back(out.note);
    return u;
  }
  last_stamp_ = stamp;
  const auto t0 = std::chrono::steady_clock::now();
  const FlightSplitter::Step step = book_->add(m, stamp);
  u.step = step;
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
    pre_bounce_fit_.reset();
  } else if (step.bounce) {
    end_opening_segment();
    // The spin published last goes through the bounce: the fit, or the carried spin still
    // standing in for the post-bounce fits of an earlier bounce.
    std::optional<SubstituteSpin> before_bounce;
    pre_bounce_fit_.reset();
    if (carry_until_confident_ && carried_) {
      before_bounce = carried_;
    } else if (last_fit_) {
      before_bounce = SubstituteSpin{last_fit_->spin, last_fit_->confidence, last_fit_->covariance, false};
      if (through_bounce_ && segment_.size() >= 4) {
        const std::vector<Observation> last(segment_.end() - std::min<std::ptrdiff_t>(12, segment_.size()),
                                            segment_.end());
        if (const auto quad = TrajectoryPolynomial::fit(last, 2)) {
          pre_bounce_fit_ = last_fit_;
          bounce_time_ = step.segment.bounce_time;
          velocity_before_ = quad->velocity(bounce_time_);
        }
      }
    }
    carried_.reset();
    if (segment_.size() >= 3) {
      const std::vector<Observation> pts(segment_.begin(), segment_.end());
      const auto poly = TrajectoryPolynomial::fit(pts, std::min<int>(2, static_cast<int>(pts.size()) - 1));
      if (poly) u.velocity_before_bounce = poly->velocity(step.segment.bounce_time);
    }
    if (carry_ && before_bounce && u.velocity_before_bounce) {
      domain::BallState before;
      before.t = step.segment.bounce_time;
      before.velocity = *u.velocity_before_bounce;
      before.spin = before_bounce->spin;
      const domain::BallState after = bounce_.apply(before);
      if (after.spin.allFinite())
        carried_ = SubstituteSpin{after.spin, before_bounce->confidence, before_bounce->covariance, false};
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
  if (pre_bounce_fit_ && carried_ && !carried_->expected) refit_through_bounce();
  const SpinEstimate fit = fitter_->add(obs);
  u.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  out.flight = step.flight;
  const bool usable = fit.status == SpinFitStatus::kEstimate ||
                      (accept_ill_ && fit.status == SpinFitStatus::kIllConditioned);
  char buf[200];
  if (fit.status == SpinFitStatus::kImplausible) {
    ++implausible_;
    u.warnings.push_back("flight " + std::to_string(step.flight) + " at " + to_string(stamp) + ": " + fit.warning +
                         " (published as valid=false or the carried spin)");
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
    if (fit.covariance.allFinite()) out.covariance = fit.covariance;
    out.source = msg::SpinEstimate::Source::kMagnusFit;
    std::snprintf(buf, sizeof(buf), "magnus fit: %d observations, residual %.3g m/s^2, condition %.3g; ",
                  fit.observations_used, fit.residual_rms, fit.condition_number);
    out.note = buf + k_m_text();
  } else if (carried_) {
    ++(carried_->expected ? expected_count_ : carried_count_);
    out.valid = true;
    out.spin = carried_->spin;
    out.confidence = carried_->confidence;
    if (carried_->covariance.allFinite() && carried_->covariance.trace() > 0) out.covariance = carried_->covariance;
    out.source = carried_->expected ? msg::SpinEstimate::Source::kExpected : msg::SpinEstimate::Source::kCarriedThroughBounce;
    out.fit_less_confident = fit_ok;
    if (fit_ok)
      std::snprintf(buf, sizeof(buf), "fit of %d observations less confident: %.3g", fit.observations_used,
                    fit.confidence);
    const std::string why = fit_ok ? std::string(buf) : fit.warning;
    out.note = (carried_->expected
                    ? "expected: the mean opening spin of the last " + std::to_string(recent_openings_.size()) +
                          " approaching flights (" + why + ")"
                    : std::string(carried_->through_bounce ? "pre-bounce magnus fit refitted through the bounce, "
                                                           : "pre-bounce magnus fit ") +
                          "carried through the bounce model (" + why + ")") +
               "; " + k_m_text();
  } else {
    ++no_estimates_;
    out.valid = false;
    out.implausible = fit.status == SpinFitStatus::kImplausible;
    out.note = (fit.warning.empty() ? std::string("magnus fit: no estimate") : fit.warning) + "; " + k_m_text();
  }
  return u;
}

void MagnusSpinTracker::refit_through_bounce() {
  BounceConstraint bc;
  bc.time = bounce_time_;
  bc.velocity_before = velocity_before_;
  bc.bounce = [this](const domain::BallState& b) { return bounce_.apply(b); };
  bc.velocity_stddev = through_bounce_velocity_stddev_;
  bc.min_observations_after = through_bounce_min_;
  if (static_cast<int>(segment_.size()) < through_bounce_min_) return;
  const std::vector<Observation> after(segment_.begin(), segment_.end());
  const ThroughBounceFit tb = fit_spin_through_bounce(*pre_bounce_fit_, after, *model_, bc, fit_options_);
  if (!tb.before.has_estimate() || !tb.spin_after.allFinite() || !tb.covariance_after.allFinite()) return;
  ++fitted_through_bounce_;
  carried_ = SubstituteSpin{tb.spin_after, tb.before.confidence, tb.covariance_after, false, true};
}

bool MagnusSpinTracker::approaching() const {
  return segment_.size() >= 2 && segment_.back().position.x() < segment_.front().position.x() - 0.02;
}

void MagnusSpinTracker::end_opening_segment() {
  if (opening_ && opening_fit_ && approaching() && expect_from_ > 0) {
    recent_openings_.push_back(*opening_fit_);
    while (recent_openings_.size() > expect_from_) recent_openings_.pop_front();
  }
  opening_ = false;
  opening_fit_.reset();
}

std::optional<MagnusSpinTracker::SubstituteSpin> MagnusSpinTracker::expectation() const {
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
  return SubstituteSpin{mean, confidence, Eigen::Matrix3d(var.asDiagonal()), true};
}

}  // namespace topspin::estimation::nodes
