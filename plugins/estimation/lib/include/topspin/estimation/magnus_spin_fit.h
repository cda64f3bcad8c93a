// Magnus force fitting: spin from the trajectory (dissertation Appendix B = Tebbe et al. ICRA
// 2020, section IV-A; ch. 4.2, Tables 4.4-4.5).
//
// Consumes: Observations of one flight segment (pre-bounce: spin changes at the bounce) and the
//           BallFlightModel that the predictor uses (k_M, k_D, g).
// Produces: SpinEstimate: spin w [rad/s], per-axis standard deviation, residual, condition
//           number of M, a confidence in [0, 1], and a status (kNoEstimate until enough data).
//
// Algorithm: fit a cubic P(t) per axis (least squares, normalised; TrajectoryPolynomial);
// at each observation time t_j, with v = P'(t_j), a = P''(t_j), eq. 1 of Appendix B gives
//     k_M (w x v) = a + k_D |v| v + (0, 0, g)     <=>   -k_M [v]_x w = rhs_j,
// stacked into M w = rhs (3m x 3) and solved by least squares (optionally with a zero-mean
// prior of standard deviation spin_prior_stddev on w). The drag term is parallel to v and the
// Magnus rows are perpendicular to v, so w does not depend on k_D (the paper's remark); it does
// depend on 1/k_M. The predictor multiplies by the same k_M, so taking both from one
// BallFlightModel makes a mis-set C_M cancel (Appendix B IV: "As we divide by it for spin
// estimation we multiply again for prediction"). A calibrated k_M is set once, in
// BallPhysicsOptions::k_m_override, for both.
//
// Prior weight from the flight itself (prior_weight = kEvidence): a zero-mean prior with its own
// stddev tau_i along each eigen-direction u_i of M^T M, each tau_i the one of the largest marginal
// likelihood (evidence): there the plain fit's component z_i has the noise variance
// s_i^2 = sigma^2 / (c l_i) (sigma^2 the plain fit's residual variance per row, l_i the
// eigenvalue), its marginal likelihood N(z_i; 0, tau_i^2 + s_i^2) is largest at
// tau_i^2 = max(0, z_i^2 - s_i^2), clamped to [evidence_tau_min, evidence_tau_max]. The spin is
// the posterior mean, z_i tau_i^2 / (tau_i^2 + s_i^2) per direction: a component the flight
// shows clearly is kept nearly whole, one within its own noise (typically the one along the
// flight direction, or all three on a flight without spin) goes to zero. The rows of one
// observation come from one cubic and are not independent: evidence_row_weight c in (0, 1]
// counts each row as that fraction of an independent one (c < 1 shrinks more).
// spin_prior_stddev > 0 stays in force as a floor: the evidence prior adds to it (a direction the
// flight shows clearly then keeps the fixed prior's shrinkage, no more).
// SpinEstimate::prior_stddev reports the tau_i (by ascending eigenvalue; all three equal to
// spin_prior_stddev with kFixed).
//
// Prior weight by cross-validation over the flight's own points (prior_weight =
// kCrossValidation): the evidence prior above, its row weight c chosen per fit from
// cv_row_weights by predicting the latest points of the window: the earliest (1 -
// cv_holdout_fraction) of the observations are fitted with each c, the ball's state at the last
// of them (the cubic of those observations) is flown on with that fit's spin through the held-out
// observations' times (BallFlightModel, RK4; the state at that time refitted to the fitted
// observations with that spin), and the smallest c whose mean squared position error there is
// within one standard error of the best c's (the one-standard-error rule: more shrinkage where
// the held-out points cannot tell the candidates apart) is the one the whole window is then
// fitted with. c applies to the two directions that bend the flight; the weakest direction (spin
// about the flight direction: no force, so no held-out point shows it) keeps
// evidence_row_weight. Why predicting and not the rows: the Magnus rows of one cubic are
// correlated, so leaving rows out tests little, while the held-out positions are independent
// measurements of what the spin is for (the flight ahead). A large c keeps nearly the plain fit,
// a small one (1e-4) shrinks the two directions to almost zero spin, so the grid spans "the
// plain fit" to "no spin" and the flight decides. A window too short to hold
// cv_min_holdout observations out and still fit the rest (min_observations, min_duration) uses
// evidence_row_weight and says so in the warning. Deterministic: no random folds.
//
// Confidence: the covariance of w is s^2 (M^T M)^-1 with s^2 the residual variance of the rows;
// the per-axis standard deviation is reported, and
//     confidence = exp(-|stddev| / confidence_scale).
// The component of w along the flight direction is barely observable (it produces no force);
// that shows up as a large condition number and a large stddev on that axis.
//
// Plausibility: a fit whose |w| exceeds max_spin (default 1000 rad/s; a table-tennis ball
// rarely exceeds ~150 rev/s = 940 rad/s) or whose uncertainty |stddev of w| exceeds max_stddev
// is kImplausible: w is reported for diagnosis but is not an estimate. Such fits come from
// short, noisy arcs with an outlier or an unsegmented contact in the window (the rally's
// opponent strokes gave |w| = 1000-2300 rad/s at residuals of 50-120 m/s^2).
//
// Options that matter: min_duration / min_observations (spin only shows over a longer
// stretch of flight), max_observations (window), spin_prior_stddev.
#pragma once

#include <deque>
#include <functional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "topspin/domain/ball_flight_model.h"
#include "topspin/estimation/observation.h"

namespace topspin::estimation {

enum class SpinPriorWeight {
  kFixed,     // spin_prior_stddev, with the rows counted at 1 m/s^2 noise
  kEvidence,  // tau per direction by the evidence, sigma from the residuals (see above)
  kCrossValidation,  // kEvidence with its row weight chosen by predicting the latest points
};

struct SpinFitOptions {
  // Fewest observations for a fit (>= 5). Default 12.
  int min_observations = 12;
  // Shortest time span of the fitted observations [s]. Default 0.08.
  double min_duration = 0.08;
  // At most this many of the most recent observations are used. Default 120.
  int max_observations = 120;
  // Standard deviation [rad/s] of a zero-mean prior on each spin component, relative to rows
  // with 1 m/s^2 noise (adds I / sigma^2 to M^T M); 0 = none (the paper's plain least squares).
  // Default 0.
  double spin_prior_stddev = 0.0;
  // How the prior's weight is chosen. Default kFixed (spin_prior_stddev).
  SpinPriorWeight prior_weight = SpinPriorWeight::kFixed;
  // kEvidence: bounds on each direction's tau [rad/s]. Defaults 1, 2000.
  double evidence_tau_min = 1.0;
  double evidence_tau_max = 2000.0;
  // kEvidence: each row counts as this fraction of an independent observation, (0, 1]. Default
  // 0.01 (docs/estimation.md, "Spin prior from the flight": synthetic and recorded flights).
  double evidence_row_weight = 0.01;
  // kCrossValidation: the evidence row weights tried, each in (0, 1], at least one. Default
  // 1 .. 1e-4 (the plain fit .. almost no spin).
  std::vector<double> cv_row_weights = {1.0, 0.1, 0.03, 0.01, 0.003, 0.001, 1e-4};
  // kCrossValidation: the fraction of the window's latest observations held out, (0, 0.5].
  // Default 0.3.
  double cv_holdout_fraction = 0.3;
  // kCrossValidation: fewest held-out observations (>= 2); a shorter window falls back to
  // evidence_row_weight. Default 5.
  int cv_min_holdout = 5;
  // Scale [rad/s] of the confidence: confidence = exp(-|stddev| / scale). Default 30.
  double confidence_scale = 30.0;
  // Above this condition number of M the status is kIllConditioned (w is still returned).
  // Default 1e3.
  double max_condition_number = 1e3;
  // Plausibility bound on |w| [rad/s]: above it the status is kImplausible. Default 1000
  // (~160 rev/s; a table-tennis ball rarely exceeds ~150 rev/s = 940 rad/s). > 0.
  double max_spin = 1000.0;
  // Bound on |stddev of w| [rad/s] (the fit's confidence): above it the status is kImplausible.
  // Default 1000 (confidence exp(-1000 / 30) ~ 3e-15); infinity = off. > 0.
  double max_stddev = 1000.0;
};

enum class SpinFitStatus {
  kNoEstimate,       // too few observations or too short a span
  kEstimate,         // w is valid
  kIllConditioned,   // w computed but M is near singular (e.g. straight flight)
  kImplausible,      // w computed but |w| > max_spin or |stddev| > max_stddev: not an estimate
};

std::string_view to_string(SpinFitStatus status);

struct SpinEstimate {
  SpinFitStatus status = SpinFitStatus::kNoEstimate;
  Eigen::Vector3d spin = Eigen::Vector3d::Zero();     // rad/s (zero without an estimate)
  Eigen::Vector3d stddev = Eigen::Vector3d::Zero();   // rad/s, per axis
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();  // rad^2/s^2: s^2 (M^T M)^-1
  double residual_rms = 0;       // m/s^2, rows of M w - rhs
  Eigen::Vector3d prior_stddev = Eigen::Vector3d::Zero();  // rad/s: the prior's tau_i (0 = none)
  double noise_stddev = 0;       // m/s^2: kEvidence: the row noise sigma of the plain fit
  // kEvidence / kCrossValidation: the row weight c used (evidence_row_weight, or the one chosen).
  double row_weight = 0;
  // kCrossValidation: true when c was chosen by predicting held-out points (false: the window
  // was too short, evidence_row_weight used); cv_error [m]: the chosen c's RMS position error
  // on them, cv_error_shrunk [m]: that of the smallest c (nearly no spin), cv_holdout: how many
  // were held out.
  bool cross_validated = false;
  double cv_error = 0;
  double cv_error_shrunk = 0;
  int cv_holdout = 0;
  double condition_number = 0;   // of M
  double confidence = 0;         // [0, 1]
  int observations_used = 0;
  std::string warning;

  bool has_estimate() const { return status == SpinFitStatus::kEstimate; }
};

// One-shot fit on a flight segment. Non-finite observations are skipped (with a warning);
// times must increase.
SpinEstimate fit_spin(std::span<const Observation> observations, const domain::BallFlightModel& model,
                      const SpinFitOptions& options = {});

// The fit through the bounce: a flight observed past its first bounce, the spin before it that
// explains both the pre-bounce arc and the post-bounce velocity. The bounce model's spin terms
// turn the spin into a velocity change at the contact (backspin slows the ball, sidespin and
// the spin about the flight direction turn it sideways), so the velocity just after the bounce
// measures the spin, and best the components the Magnus rows see worst (the one along the
// flight). The pre-bounce fit (w0, its covariance C0 widened by 1 / evidence_row_weight: the
// rows of one cubic are correlated) is the prior; the velocity after the
// bounce, v_a (a quadratic through the first post-bounce observations at the contact time), is
// the measurement of bounce(v_b, w).velocity with noise velocity_stddev per axis (the bounce
// model's own error and v_a's), and where the post-bounce segment allows a Magnus fit of its own
// (fit_spin with the same options), that fit is a second measurement, of bounce(v_b, w).spin.
// Gauss-Newton (the Jacobians by central differences, so the linear and the friction bounce
// model alike), a few iterations.
struct BounceConstraint {
  double time = 0;                                       // s: the contact
  Eigen::Vector3d velocity_before = Eigen::Vector3d::Zero();  // m/s: just before the contact
  // The table contact: the ball just after it (same t and position) for the ball just before.
  std::function<domain::BallState(const domain::BallState&)> bounce;
  double velocity_stddev = 0.1;   // m/s, per axis, > 0
  int min_observations_after = 6; // fewest post-bounce observations (>= 4)
};

struct ThroughBounceFit {
  // The pre-bounce spin fitted through the bounce (status kNoEstimate with the reason in
  // warning when it cannot be: no pre-bounce estimate, too few post-bounce observations, ...).
  SpinEstimate before;
  Eigen::Vector3d spin_after = Eigen::Vector3d::Zero();        // rad/s: bounce(v_b, w).spin
  Eigen::Matrix3d covariance_after = Eigen::Matrix3d::Zero();  // rad^2/s^2
  Eigen::Vector3d velocity_after = Eigen::Vector3d::Zero();    // m/s: v_a, observed
  double velocity_residual_before = 0;  // m/s: |v_a - bounce(v_b, w0).velocity|, the pre-bounce fit's
  double velocity_residual = 0;         // m/s: the same with the fitted w
  bool used_post_bounce_fit = false;    // the post-bounce Magnus fit was a measurement too
};

ThroughBounceFit fit_spin_through_bounce(const SpinEstimate& pre_bounce_fit, std::span<const Observation> after,
                                         const domain::BallFlightModel& model, const BounceConstraint& bounce,
                                         const SpinFitOptions& options = {});

// Streaming wrapper: keeps the segment's observations and refits on every add().
class MagnusSpinFitter {
 public:
  // Throws std::invalid_argument on invalid options.
  explicit MagnusSpinFitter(const domain::BallFlightModel& model, const SpinFitOptions& options = {});
  SpinEstimate add(const Observation& obs);
  const SpinEstimate& current() const { return current_; }
  void reset();

 private:
  domain::BallFlightModel model_;
  SpinFitOptions options_;
  std::deque<Observation> window_;
  std::vector<Observation> scratch_;
  SpinEstimate current_;
};

}  // namespace topspin::estimation
