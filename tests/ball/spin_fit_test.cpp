// Tests of the Magnus spin fit (Appendix B IV-A): recovery on synthetic flights, independence
// from k_D, the C_M cancellation with the predictor, confidence and conditioning.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include <gtest/gtest.h>

#include "test_support.h"
#include "topspin/domain/ball_bounce.h"
#include "topspin/estimation/magnus_spin_fit.h"
#include "topspin/estimation/trajectory_polynomial.h"

namespace topspin::ball_test {
namespace {

using estimation::fit_spin;
using estimation::SpinFitOptions;
using estimation::SpinFitStatus;

// Observations of the pre-bounce flight from the launch to the table (~0.4 s, 60 samples).
std::vector<Observation> pre_bounce(const domain::BallFlightModel& m, const Eigen::Vector3d& v,
                                    const Eigen::Vector3d& w, double noise, std::uint64_t seed) {
  const TruthFlight truth = simulate_truth(m, launch(v, w), 1.0);
  return observe(truth, noise, seed, [](const TruthSample& s) { return !s.post_bounce; });
}

// Synthetic flights shared by the tests below: launch velocity and true spin.
struct SpinCase {
  const char* name;
  Eigen::Vector3d v, w;
};
const SpinCase kSpinCases[] = {{"topspin", {-5.5, 0.2, 2.25}, {0, -150, 0}},
                                 {"backspin", {-4.5, -0.2, 2.0}, {0, 120, 0}},
                                 {"sidespin", {-5.0, -0.1, 2.25}, {0, -30, -150}},
                                 {"no_spin", {-5.0, 0.2, 2.0}, {0, 0, 0}}};

TEST(MagnusSpinFit, RecoversSpinOfSyntheticFlights) {
  const domain::BallFlightModel m;
  const auto& cases = kSpinCases;
  for (const auto& c : cases) {
    Eigen::Vector3d mean_err = Eigen::Vector3d::Zero();
    double mean_conf = 0;
    const int seeds = 10;
    for (int s = 0; s < seeds; ++s) {
      const auto obs = pre_bounce(m, c.v, c.w, 0.002, 300 + static_cast<std::uint64_t>(s));
      const auto est = fit_spin(obs, m);
      ASSERT_TRUE(est.has_estimate()) << c.name << ": " << est.warning;
      mean_err += (est.spin - c.w).cwiseAbs() / seeds;
      mean_conf += est.confidence / seeds;
      EXPECT_TRUE(est.spin.allFinite());
      EXPECT_TRUE(est.stddev.allFinite());
    }
    std::printf("%-9s mean |error| (x, y, z) = (%.1f, %.1f, %.1f) rad/s, confidence %.2f\n", c.name,
                mean_err.x(), mean_err.y(), mean_err.z(), mean_conf);
    // Top/backspin and sidespin axes (y, z) are well observed: < 15 rad/s (~2.4 rev/s) against
    // 120-150 rad/s spin. The corkscrew axis x lies along the flight and is weakly observed.
    EXPECT_LT(mean_err.y(), 15.0) << c.name;
    EXPECT_LT(mean_err.z(), 15.0) << c.name;
    EXPECT_LT(mean_err.x(), 60.0) << c.name;
  }
}

TEST(MagnusSpinFit, NoiseFreeFitIsNearlyExact) {
  const domain::BallFlightModel m;
  const Eigen::Vector3d w(0, -30, -150);
  const auto obs = pre_bounce(m, {-5.0, -0.1, 2.25}, w, 0.0, 1);
  const auto est = fit_spin(obs, m);
  ASSERT_TRUE(est.has_estimate());
  EXPECT_LT((est.spin - w).norm(), 3.0);  // limited only by the cubic approximation
  EXPECT_LT(est.residual_rms, 0.1);
  EXPECT_GT(est.confidence, 0.9);
}

TEST(MagnusSpinFit, DoesNotDependOnDrag) {
  const domain::BallFlightModel m;
  domain::BallPhysicsOptions no_drag;
  no_drag.drag_coefficient = 0;
  const domain::BallFlightModel m0(no_drag);
  const auto obs = pre_bounce(m, {-5.5, 0.2, 2.25}, {0, -150, 0}, 0.002, 5);
  const auto a = fit_spin(obs, m), b = fit_spin(obs, m0);
  ASSERT_TRUE(a.has_estimate() && b.has_estimate());
  EXPECT_LT((a.spin - b.spin).norm(), 1e-8);
}

// Appendix B IV: the spin is divided by k_M in the fit and multiplied by it in the prediction,
// so a wrong C_M cancels as long as both use the same model.
TEST(MagnusSpinFit, LiftCoefficientCancelsWithThePredictor) {
  const domain::BallFlightModel m;  // C_M = 0.6 (truth)
  domain::BallPhysicsOptions half;
  half.lift_coefficient = 0.3;
  const domain::BallFlightModel wrong(half);
  const auto obs = pre_bounce(m, {-5.5, 0.2, 2.25}, {0, -150, 0}, 0.002, 8);
  const auto a = fit_spin(obs, m), b = fit_spin(obs, wrong);
  ASSERT_TRUE(a.has_estimate() && b.has_estimate());
  EXPECT_LT((b.spin - 2.0 * a.spin).norm(), 1e-8);  // spin scales with 1 / k_M
  // Predicted bounce point from the same state: identical (k_M w is the same product).
  BallState s = launch({-5.5, 0.2, 2.25}, a.spin);
  const auto pa = domain::predict_to_plane(m, s);
  s.spin = b.spin;
  const auto pb = domain::predict_to_plane(wrong, s);
  ASSERT_TRUE(pa.bounce && pb.bounce);
  EXPECT_LT((pa.bounce->before.position - pb.bounce->before.position).norm(), 1e-9);
  // A calibrated k_M is one option of the shared model.
  domain::BallPhysicsOptions cal;
  cal.k_m_override = 2.0 * m.k_m();
  const auto c = fit_spin(obs, domain::BallFlightModel(cal));
  EXPECT_LT((c.spin - 0.5 * a.spin).norm(), 1e-8);
}

TEST(MagnusSpinFit, ConfidenceFallsWithNoiseAndShortWindows) {
  const domain::BallFlightModel m;
  const auto clean = pre_bounce(m, {-5.5, 0.2, 2.25}, {0, -150, 0}, 0.001, 21);
  const auto noisy = pre_bounce(m, {-5.5, 0.2, 2.25}, {0, -150, 0}, 0.006, 21);
  const auto a = fit_spin(clean, m), b = fit_spin(noisy, m);
  ASSERT_TRUE(a.has_estimate() && b.has_estimate());
  EXPECT_GT(a.confidence, b.confidence);
  EXPECT_LT(a.stddev.norm(), b.stddev.norm());
  EXPECT_GT(b.residual_rms, a.residual_rms);
  // A short stretch is refused.
  const std::vector<Observation> few(clean.begin(), clean.begin() + 8);
  const auto f = fit_spin(few, m);
  EXPECT_EQ(f.status, SpinFitStatus::kNoEstimate);
  EXPECT_FALSE(f.warning.empty());
  EXPECT_EQ(f.spin, Eigen::Vector3d::Zero());
  const std::vector<Observation> longer(clean.begin(), clean.begin() + 30);
  const auto g = fit_spin(longer, m);
  ASSERT_TRUE(g.has_estimate());
  EXPECT_GT(a.confidence, g.confidence);
}

TEST(MagnusSpinFit, StraightFlightIsSingular) {
  // Without gravity and spin the velocity keeps its direction: M has rank 2.
  domain::BallPhysicsOptions o;
  o.gravity = 0;
  const domain::BallFlightModel m(o);
  const TruthFlight truth = simulate_truth(m, launch({-5, 0.1, 0.3}, {0, 0, 0}), 0.3);
  const auto obs = observe(truth, 0.0, 1);
  const auto est = fit_spin(obs, m);
  EXPECT_NE(est.status, SpinFitStatus::kEstimate);
  EXPECT_FALSE(est.warning.empty());
  EXPECT_TRUE(est.spin.allFinite());
  // A weak prior makes it solvable and keeps the unobservable component at zero.
  SpinFitOptions prior;
  prior.spin_prior_stddev = 300;
  prior.max_condition_number = 1e12;
  const auto p = fit_spin(obs, m, prior);
  EXPECT_TRUE(p.spin.allFinite());
  EXPECT_LT(p.spin.norm(), 5.0);
}

TEST(MagnusSpinFitter, StreamsAndWaitsForEnoughData) {
  const domain::BallFlightModel m;
  estimation::MagnusSpinFitter fitter(m);
  const auto obs = pre_bounce(m, {-4.5, -0.2, 2.0}, {0, 120, 0}, 0.002, 77);
  int first = -1;
  for (std::size_t i = 0; i < obs.size(); ++i) {
    const auto e = fitter.add(obs[i]);
    if (e.has_estimate() && first < 0) first = static_cast<int>(i);
    if (first < 0) EXPECT_TRUE(e.status == SpinFitStatus::kNoEstimate || e.status == SpinFitStatus::kImplausible);
  }
  EXPECT_GE(first, 11);  // 12 observations over >= 0.08 s
  // Without a spin prior the first fits of 2 mm noise are uncertain by more than max_stddev
  // (1000 rad/s) and count as implausible (not estimates) for a few more observations.
  EXPECT_LE(first, 18);
  EXPECT_NEAR(fitter.current().spin.y(), 120, 15);
  EXPECT_THROW(estimation::MagnusSpinFitter(m, SpinFitOptions{.min_observations = 2}), std::invalid_argument);
  fitter.reset();
  EXPECT_EQ(fitter.current().status, SpinFitStatus::kNoEstimate);
}


// The calibrated model of graphs/sim_rally.yaml (k_D, k_M, g from eval/ModelCalibrator).
domain::BallFlightModel rally_model() {
  domain::BallPhysicsOptions o;
  o.k_d_override = 0.131837;
  o.k_m_override = 0.00259503;
  o.gravity = 9.56353;
  return domain::BallFlightModel(o);
}

// A short noisy arc recorded from the closed-loop rally (graphs/sim_rally.yaml, seed 2,
// flight 16, t = 18.653-18.734 s; the outlier filter's output): the first 12 observations of an
// opponent's stroke, 2.5 mm noise, the first one 6 cm off (the player's hand). The Magnus fit
// on exactly these (spin_prior_stddev 30, as in the rally) gave |w| = 1401 rad/s at a residual
// of 73 m/s^2, and it went downstream as a valid spin.
std::vector<Observation> rally_short_arc() {
  const double rows[][4] = {
      {18.653235763, 2.763184806083784, -0.04217719134743754, 0.27550534814893296},
      {18.660101764, 2.6625148706703268, -0.10147742723710362, 0.2779784653261084},
      {18.666612081, 2.6249011566819327, -0.10293989029517653, 0.28280410302155273},
      {18.680085000000002, 2.537825795718363, -0.09369901337966383, 0.3018366237513066},
      {18.686685945, 2.4920365266517757, -0.09748936827681347, 0.3004497998179767},
      {18.693331531000002, 2.4487246663436575, -0.09574723466336921, 0.31056910809726157},
      {18.70025799, 2.4037410994422244, -0.09451902323088876, 0.31407244688722114},
      {18.706590181000003, 2.3656160729620566, -0.09419098038115518, 0.3219595325467031},
      {18.713103012, 2.32537585924338, -0.0902420884777115, 0.3261255170633016},
      {18.720091626000002, 2.2885404214618896, -0.08938256502830803, 0.32875599662757304},
      {18.726619927, 2.244827720926053, -0.08545810904229034, 0.32782127736010064},
      {18.733545395, 2.202358626797961, -0.08424733114402376, 0.3320906319603234},
  };
  std::vector<Observation> obs;
  for (const auto& r : rows) obs.push_back({r[0], Eigen::Vector3d(r[1], r[2], r[3])});
  return obs;
}

TEST(MagnusSpinFit, ImplausibleFitOfAShortNoisyRallyArcIsNotAnEstimate) {
  const auto m = rally_model();
  const auto obs = rally_short_arc();
  SpinFitOptions o;
  o.spin_prior_stddev = 30;
  // The gates off: what the fit said before they existed.
  SpinFitOptions off = o;
  off.max_spin = 1e9;
  off.max_stddev = std::numeric_limits<double>::infinity();
  const auto raw = fit_spin(obs, m, off);
  ASSERT_EQ(raw.status, SpinFitStatus::kEstimate) << raw.warning;
  EXPECT_GT(raw.spin.norm(), 1300.0);
  EXPECT_LT(raw.spin.norm(), 1500.0);
  EXPECT_GT(raw.residual_rms, 50.0);
  EXPECT_LT(raw.confidence, 1e-20);
  // With the default bounds (1000 rad/s, |stddev| 1000 rad/s): implausible, not an estimate.
  const auto est = fit_spin(obs, m, o);
  EXPECT_EQ(est.status, SpinFitStatus::kImplausible);
  EXPECT_FALSE(est.has_estimate());
  EXPECT_NE(est.warning.find("implausible"), std::string::npos) << est.warning;
  // Each gate alone rejects it: the |w| bound ...
  SpinFitOptions spin_only = o;
  spin_only.max_stddev = std::numeric_limits<double>::infinity();
  EXPECT_EQ(fit_spin(obs, m, spin_only).status, SpinFitStatus::kImplausible);
  // ... and the confidence bound.
  SpinFitOptions stddev_only = o;
  stddev_only.max_spin = 1e9;
  EXPECT_EQ(fit_spin(obs, m, stddev_only).status, SpinFitStatus::kImplausible);
  // Without the outlier (the first observation) the same arc is below the minimum span: no
  // estimate at all rather than a wrong one.
  const std::vector<Observation> rest(obs.begin() + 1, obs.end());
  EXPECT_EQ(fit_spin(rest, m, o).status, SpinFitStatus::kNoEstimate);
}

TEST(MagnusSpinFit, PlausibilityGatesLeaveGoodFitsAlone) {
  // Real table-tennis spins up to 150 rev/s-class values on clean flights stay estimates.
  const domain::BallFlightModel m;
  for (const double wy : {-150.0, 120.0, -600.0}) {
    const auto obs = pre_bounce(m, {-5.5, 0.2, 2.25}, {0, wy, 0}, 0.002, 77);
    const auto est = fit_spin(obs, m);
    EXPECT_EQ(est.status, SpinFitStatus::kEstimate) << wy << ": " << est.warning;
    EXPECT_NEAR(est.spin.y(), wy, 20.0);
  }
  SpinFitOptions bad;
  bad.max_spin = 0;
  EXPECT_THROW(estimation::MagnusSpinFitter(m, bad), std::invalid_argument);
  bad.max_spin = 1000;
  bad.max_stddev = -1;
  EXPECT_THROW(estimation::MagnusSpinFitter(m, bad), std::invalid_argument);
}

}  // namespace
}  // namespace topspin::ball_test

namespace topspin::ball_test {
namespace {

// The prior's weight from the flight itself (prior_weight = kEvidence): on flights with spin the
// well-observed axes (y, z) stay near the plain fit's accuracy, while the weakly observed one
// along the flight (x) and a flight without spin are pulled toward zero.
TEST(MagnusSpinFit, EvidencePriorKeepsClearSpinAndShrinksWhatTheFlightDoesNotShow) {
  const domain::BallFlightModel m;
  const auto& cases = kSpinCases;
  SpinFitOptions ev;
  ev.prior_weight = estimation::SpinPriorWeight::kEvidence;
  for (const auto& cs : cases) {
    Eigen::Vector3d err_plain = Eigen::Vector3d::Zero(), err_ev = Eigen::Vector3d::Zero();
    const int seeds = 10;
    for (int s = 0; s < seeds; ++s) {
      const auto obs = pre_bounce(m, cs.v, cs.w, 0.002, 300 + static_cast<std::uint64_t>(s));
      const auto plain = fit_spin(obs, m);
      const auto est = fit_spin(obs, m, ev);
      ASSERT_TRUE(est.has_estimate()) << cs.name << ": " << est.warning;
      ASSERT_TRUE(est.spin.allFinite() && est.stddev.allFinite());
      EXPECT_GT(est.noise_stddev, 0) << cs.name;
      EXPECT_GE(est.prior_stddev.minCoeff(), ev.evidence_tau_min) << cs.name;
      EXPECT_LE(est.prior_stddev.maxCoeff(), ev.evidence_tau_max) << cs.name;
      err_plain += (plain.spin - cs.w).cwiseAbs() / seeds;
      err_ev += (est.spin - cs.w).cwiseAbs() / seeds;
    }
    std::printf("%-9s plain |error| (%.1f, %.1f, %.1f), evidence (%.1f, %.1f, %.1f) rad/s\n", cs.name,
                err_plain.x(), err_plain.y(), err_plain.z(), err_ev.x(), err_ev.y(), err_ev.z());
    if (cs.w.norm() > 0) {
      // The clear components stay within a few rad/s of the truth (120-150 rad/s spin) ...
      EXPECT_LT(err_ev.y(), 6.0) << cs.name;
      EXPECT_LT(err_ev.z(), 6.0) << cs.name;
      // ... and the weak one along the flight is closer than the plain fit's.
      EXPECT_LT(err_ev.x(), 0.8 * err_plain.x()) << cs.name;
    } else {
      // Nothing to show: the plain fit reads noise as spin, the evidence fit gives ~zero.
      EXPECT_GT(err_plain.x(), 5.0);
      EXPECT_LT(err_ev.norm(), 1.0);
    }
  }
  // A fixed prior given too stays as a floor: the evidence only adds shrinkage to it.
  SpinFitOptions fixed;
  fixed.spin_prior_stddev = 30;
  SpinFitOptions floor = ev;
  floor.spin_prior_stddev = 30;
  for (const auto& cs : cases) {
    const auto obs = pre_bounce(m, cs.v, cs.w, 0.002, 77);
    const auto f = fit_spin(obs, m, fixed), e = fit_spin(obs, m, floor);
    ASSERT_TRUE(f.has_estimate() && e.has_estimate()) << cs.name;
    EXPECT_LE(e.spin.norm(), f.spin.norm() + 1e-9) << cs.name;
    EXPECT_LT(std::abs(e.spin.y() - cs.w.y()), 10.0) << cs.name;
  }
  SpinFitOptions bad = ev;
  bad.evidence_row_weight = 0;
  EXPECT_THROW(fit_spin(pre_bounce(m, cases[0].v, cases[0].w, 0.002, 1), m, bad), std::invalid_argument);
  bad = ev;
  bad.evidence_tau_max = 0.5 * bad.evidence_tau_min;
  EXPECT_THROW(fit_spin(pre_bounce(m, cases[0].v, cases[0].w, 0.002, 1), m, bad), std::invalid_argument);
}

// The prior's weight by cross-validation over the flight's own points (prior_weight =
// kCrossValidation): the row weight whose spin, fitted on the earlier 70 % of the window, best
// predicts the latest 30 %. On flights with clear spin the held-out points show it (their error
// without spin is several times that with it) and the fit keeps it; on a flight without spin
// every row weight predicts alike and the most shrinking one within a standard error is taken.
TEST(MagnusSpinFit, CrossValidationKeepsClearSpinAndShrinksNoise) {
  const domain::BallFlightModel m;
  const auto& cases = kSpinCases;
  SpinFitOptions cv;
  cv.prior_weight = estimation::SpinPriorWeight::kCrossValidation;
  for (const auto& cs : cases) {
    Eigen::Vector3d err_plain = Eigen::Vector3d::Zero(), err_cv = Eigen::Vector3d::Zero();
    double held_ratio = 0;
    const int seeds = 10;
    for (int s = 0; s < seeds; ++s) {
      const auto obs = pre_bounce(m, cs.v, cs.w, 0.002, 300 + static_cast<std::uint64_t>(s));
      const auto plain = fit_spin(obs, m);
      const auto est = fit_spin(obs, m, cv);
      ASSERT_TRUE(est.has_estimate()) << cs.name << ": " << est.warning;
      ASSERT_TRUE(est.spin.allFinite() && est.stddev.allFinite());
      ASSERT_TRUE(est.cross_validated) << cs.name << ": " << est.warning;
      EXPECT_NE(std::find(cv.cv_row_weights.begin(), cv.cv_row_weights.end(), est.row_weight),
                cv.cv_row_weights.end()) << cs.name;
      EXPECT_EQ(est.cv_holdout, static_cast<int>(std::lround(0.3 * static_cast<double>(obs.size())))) << cs.name;
      EXPECT_GT(est.cv_error, 0) << cs.name;
      EXPECT_LE(est.cv_error, est.cv_error_shrunk * 1.5 + 1e-9) << cs.name;
      held_ratio += est.cv_error_shrunk / est.cv_error / seeds;
      err_plain += (plain.spin - cs.w).cwiseAbs() / seeds;
      err_cv += (est.spin - cs.w).cwiseAbs() / seeds;
    }
    std::printf("%-9s plain |error| (%.1f, %.1f, %.1f), cross-validation (%.1f, %.1f, %.1f) rad/s, "
                "held-out error without / with spin %.2f\n",
                cs.name, err_plain.x(), err_plain.y(), err_plain.z(), err_cv.x(), err_cv.y(), err_cv.z(), held_ratio);
    if (cs.w.norm() > 0) {
      // The held-out points show the spin: without it they are predicted several times worse.
      EXPECT_GT(held_ratio, 5.0) << cs.name;
      // The clear components stay within a few rad/s of the truth (120-150 rad/s spin) ...
      EXPECT_LT(err_cv.y(), 6.0) << cs.name;
      EXPECT_LT(err_cv.z(), 6.0) << cs.name;
      // ... and the weak one along the flight is closer than the plain fit's.
      EXPECT_LT(err_cv.x(), 0.8 * err_plain.x()) << cs.name;
    } else {
      // Nothing to show: no row weight predicts the held-out points better, the plain fit reads
      // noise as 15 rad/s of spin, the cross-validated one keeps under 2.
      EXPECT_LT(held_ratio, 1.2);
      EXPECT_GT(err_plain.norm(), 10.0);
      EXPECT_LT(err_cv.norm(), 2.0);
    }
  }
}

TEST(MagnusSpinFit, CrossValidationIsDeterministicAndNeedsAWindowToHoldOut) {
  const domain::BallFlightModel m;
  SpinFitOptions cv;
  cv.prior_weight = estimation::SpinPriorWeight::kCrossValidation;
  const auto obs = pre_bounce(m, {-5.5, 0.2, 2.25}, {0, -150, 0}, 0.002, 5);
  const auto a = fit_spin(obs, m, cv), b = fit_spin(obs, m, cv);
  ASSERT_TRUE(a.has_estimate());
  EXPECT_EQ(a.spin, b.spin);
  EXPECT_EQ(a.row_weight, b.row_weight);
  EXPECT_EQ(a.cv_error, b.cv_error);
  // 16 observations: holding 5 out leaves 11 < min_observations 12, so the evidence's own row
  // weight is used, and the warning says so.
  const std::vector<Observation> few(obs.begin(), obs.begin() + 16);
  const auto s = fit_spin(few, m, cv);
  EXPECT_TRUE(s.has_estimate()) << s.warning;
  EXPECT_FALSE(s.cross_validated);
  EXPECT_EQ(s.row_weight, cv.evidence_row_weight);
  EXPECT_NE(s.warning.find("cross-validation"), std::string::npos) << s.warning;
  // 20 (at 150 Hz): 14 fitted over 0.087 s >= min_duration 0.08, 6 held out.
  const std::vector<Observation> enough(obs.begin(), obs.begin() + 20);
  const auto e = fit_spin(enough, m, cv);
  EXPECT_TRUE(e.cross_validated) << e.warning;
  EXPECT_EQ(e.cv_holdout, 6);
}

TEST(MagnusSpinFit, CrossValidationOnBadInputGivesNoEstimateWithAReason) {
  const domain::BallFlightModel m;
  SpinFitOptions cv;
  cv.prior_weight = estimation::SpinPriorWeight::kCrossValidation;
  auto obs = pre_bounce(m, {-5.0, 0.2, 2.0}, {0, -100, 0}, 0.002, 9);
  // Too few points: no estimate, zero confidence, the counts in the reason.
  const std::vector<Observation> three(obs.begin(), obs.begin() + 3);
  const auto t = fit_spin(three, m, cv);
  EXPECT_EQ(t.status, SpinFitStatus::kNoEstimate);
  EXPECT_EQ(t.confidence, 0.0);
  EXPECT_EQ(t.spin, Eigen::Vector3d::Zero());
  EXPECT_NE(t.warning.find("3 observation(s)"), std::string::npos) << t.warning;
  // NaN positions and times are skipped and named; the rest still gives a finite fit.
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (std::size_t i = 10; i < obs.size(); i += 10) obs[i].position.y() = nan;
  obs[5].t = nan;
  const auto n = fit_spin(obs, m, cv);
  EXPECT_TRUE(n.has_estimate()) << n.warning;
  EXPECT_TRUE(n.spin.allFinite());
  EXPECT_NE(n.warning.find("skipped"), std::string::npos) << n.warning;
  // Only NaN: no estimate, zero confidence, the reason.
  std::vector<Observation> bad(20, Observation{nan, Eigen::Vector3d::Constant(nan)});
  const auto z = fit_spin(bad, m, cv);
  EXPECT_EQ(z.status, SpinFitStatus::kNoEstimate);
  EXPECT_EQ(z.confidence, 0.0);
  EXPECT_NE(z.warning.find("skipped 20"), std::string::npos) << z.warning;
  // Options the cross-validation refuses.
  const auto good = pre_bounce(m, {-5.0, 0.2, 2.0}, {0, -100, 0}, 0.002, 1);
  SpinFitOptions o = cv;
  o.cv_row_weights.clear();
  EXPECT_THROW(fit_spin(good, m, o), std::invalid_argument);
  o = cv;
  o.cv_row_weights = {0.1, 0.0};
  EXPECT_THROW(fit_spin(good, m, o), std::invalid_argument);
  o = cv;
  o.cv_row_weights = {1.5};
  EXPECT_THROW(fit_spin(good, m, o), std::invalid_argument);
  o = cv;
  o.cv_holdout_fraction = 0.6;
  EXPECT_THROW(fit_spin(good, m, o), std::invalid_argument);
  o = cv;
  o.cv_min_holdout = 1;
  EXPECT_THROW(fit_spin(good, m, o), std::invalid_argument);
}

// The fit through the bounce: the velocity just after the contact measures the spin through the
// bounce model's spin terms, best the component along the flight that the Magnus rows barely see.
struct ThroughBounceCase {
  std::vector<Observation> before, after;
  estimation::BounceConstraint bounce;
};

ThroughBounceCase through_bounce_case(const domain::BallFlightModel& m, const Eigen::Vector3d& v,
                                      const Eigen::Vector3d& w, double noise, std::uint64_t seed, int after_count,
                                      const domain::BounceOptions& rows = {}) {
  const TruthFlight truth = simulate_truth(m, launch(v, w), 1.0, 150.0, 1e-4, domain::kDefaultHittingPlaneX, rows);
  ThroughBounceCase c;
  c.before = observe(truth, noise, seed, [](const TruthSample& s) { return !s.post_bounce; });
  for (const auto& o : observe(truth, noise, seed + 1000, [](const TruthSample& s) { return s.post_bounce; }))
    if (static_cast<int>(c.after.size()) < after_count) c.after.push_back(o);
  c.bounce.time = truth.contacts.at(0).before.t;
  // As estimation/MagnusSpin does: a quadratic through the last 12 pre-bounce observations at the
  // contact.
  const auto poly = estimation::TrajectoryPolynomial::fit(std::span<const Observation>(c.before).last(12), 2);
  c.bounce.velocity_before = poly->velocity(c.bounce.time);
  c.bounce.bounce = [rows](const BallState& b) { return domain::apply_bounce(b, rows); };
  return c;
}

// With the coupling of the recorded MPI balls (spin_to_v 0.008 m/rad, bounce.h) the velocity
// after the bounce carries the spin, and the fit through it finds the spin along the flight and
// the top/backspin better; with the dissertation's rows (0.0015 m/rad) the velocity change of
// 100 rad/s (0.15 m/s) is about the noise of the velocities on either side, and the fit stays
// where the pre-bounce fit was.
TEST(MagnusSpinFit, FitThroughTheBounceFindsTheSpinAlongTheFlight) {
  const domain::BallFlightModel m;
  struct Case {
    const char* name;
    Eigen::Vector3d v, w;
  } cases[] = {{"topspin", {-5.5, 0.2, 2.25}, {40, -150, 0}},
               {"backspin", {-4.5, -0.2, 2.0}, {-40, 120, 0}},
               {"sidespin", {-5.0, -0.1, 2.25}, {60, -30, -150}},
               {"no_spin", {-5.0, 0.2, 2.0}, {0, 0, 0}}};
  SpinFitOptions o;
  o.spin_prior_stddev = 30;
  domain::BounceOptions strong;
  strong.spin_to_vx = 0.008;
  strong.spin_to_vy = -0.008;
  for (const bool strong_rows : {true, false}) {
    const domain::BounceOptions rows = strong_rows ? strong : domain::BounceOptions{};
    for (const auto& cs : cases) {
      Eigen::Vector3d err_pre = Eigen::Vector3d::Zero(), err_tb = Eigen::Vector3d::Zero();
      double residual_pre = 0, residual_tb = 0;
      const int seeds = 10;
      for (int s = 0; s < seeds; ++s) {
        const auto c = through_bounce_case(m, cs.v, cs.w, 0.002, 500 + static_cast<std::uint64_t>(s), 15, rows);
        const auto pre = fit_spin(c.before, m, o);
        ASSERT_TRUE(pre.has_estimate()) << cs.name << ": " << pre.warning;
        const auto tb = estimation::fit_spin_through_bounce(pre, c.after, m, c.bounce, o);
        ASSERT_TRUE(tb.before.has_estimate()) << cs.name << ": " << tb.before.warning;
        ASSERT_TRUE(tb.before.spin.allFinite() && tb.spin_after.allFinite() && tb.covariance_after.allFinite());
        // The spin after is the fitted one through the bounce model, and the fit is more certain.
        BallState b;
        b.velocity = c.bounce.velocity_before;
        b.spin = tb.before.spin;
        EXPECT_LT((domain::apply_bounce(b, rows).spin - tb.spin_after).norm(), 1e-9);
        EXPECT_GT(tb.before.confidence, pre.confidence) << cs.name;
        err_pre += (pre.spin - cs.w).cwiseAbs() / seeds;
        err_tb += (tb.before.spin - cs.w).cwiseAbs() / seeds;
        residual_pre += tb.velocity_residual_before / seeds;
        residual_tb += tb.velocity_residual / seeds;
      }
      std::printf("%s rows, %-9s pre-bounce |error| (%.1f, %.1f, %.1f), through the bounce (%.1f, %.1f, %.1f) "
                  "rad/s; post-bounce velocity residual %.3f -> %.3f m/s\n",
                  strong_rows ? "MPI" : "dissertation", cs.name, err_pre.x(), err_pre.y(), err_pre.z(), err_tb.x(),
                  err_tb.y(), err_tb.z(), residual_pre, residual_tb);
      if (!strong_rows) {
        EXPECT_LT((err_tb - err_pre).cwiseAbs().maxCoeff(), 2.5) << cs.name;
      } else if (cs.w.norm() > 0) {
        EXPECT_LT(err_tb.x(), 0.75 * err_pre.x()) << cs.name;
        EXPECT_LT(err_tb.y(), 0.8 * err_pre.y() + 0.5) << cs.name;
        EXPECT_LT(err_tb.z(), err_pre.z() + 1.5) << cs.name;
        EXPECT_LT(residual_tb, 0.8 * residual_pre) << cs.name;
      } else {
        // Without spin the velocity noise is read as a little spin about the flight direction.
        EXPECT_LT(err_tb.norm(), 12.0);
        EXPECT_LT(residual_tb, 0.8 * residual_pre);
      }
    }
  }
}

TEST(MagnusSpinFit, FitThroughTheBounceRefusesWhatItCannotUse) {
  const domain::BallFlightModel m;
  SpinFitOptions o;
  o.spin_prior_stddev = 30;
  const auto c = through_bounce_case(m, {-5.5, 0.2, 2.25}, {0, -150, 0}, 0.002, 3, 15);
  const auto pre = fit_spin(c.before, m, o);
  ASSERT_TRUE(pre.has_estimate());
  // Too few post-bounce observations.
  const std::vector<Observation> three(c.after.begin(), c.after.begin() + 3);
  const auto few = estimation::fit_spin_through_bounce(pre, three, m, c.bounce, o);
  EXPECT_EQ(few.before.status, SpinFitStatus::kNoEstimate);
  EXPECT_EQ(few.before.confidence, 0.0);
  EXPECT_NE(few.before.warning.find("3 usable post-bounce observation(s), need 6"), std::string::npos)
      << few.before.warning;
  // NaN post-bounce observations are not usable; enough others still are.
  std::vector<Observation> some_nan = c.after;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  some_nan[1].position.x() = nan;
  some_nan[4].t = nan;
  EXPECT_TRUE(estimation::fit_spin_through_bounce(pre, some_nan, m, c.bounce, o).before.has_estimate());
  std::vector<Observation> all_nan(10, Observation{nan, Eigen::Vector3d::Constant(nan)});
  const auto z = estimation::fit_spin_through_bounce(pre, all_nan, m, c.bounce, o);
  EXPECT_EQ(z.before.status, SpinFitStatus::kNoEstimate);
  EXPECT_NE(z.before.warning.find("0 usable"), std::string::npos) << z.before.warning;
  // No pre-bounce estimate, a NaN contact velocity.
  const auto none = estimation::fit_spin_through_bounce(estimation::SpinEstimate{}, c.after, m, c.bounce, o);
  EXPECT_NE(none.before.warning.find("no pre-bounce estimate"), std::string::npos);
  auto bad = c.bounce;
  bad.velocity_before.x() = nan;
  EXPECT_EQ(estimation::fit_spin_through_bounce(pre, c.after, m, bad, o).before.status, SpinFitStatus::kNoEstimate);
  bad = c.bounce;
  bad.velocity_stddev = 0;
  EXPECT_THROW(estimation::fit_spin_through_bounce(pre, c.after, m, bad, o), std::invalid_argument);
}

}  // namespace
}  // namespace topspin::ball_test
