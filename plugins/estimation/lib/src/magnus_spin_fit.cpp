#include "topspin/estimation/magnus_spin_fit.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <optional>
#include <string>
#include <vector>
#include <stdexcept>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include "topspin/estimation/trajectory_polynomial.h"

namespace topspin::estimation {
namespace {

void validate(const SpinFitOptions& o) {
  if (o.min_observations < 5) throw std::invalid_argument("SpinFitOptions: min_observations must be >= 5");
  if (o.max_observations < o.min_observations)
    throw std::invalid_argument("SpinFitOptions: max_observations must be >= min_observations");
  if (!(std::isfinite(o.min_duration) && o.min_duration >= 0))
    throw std::invalid_argument("SpinFitOptions: min_duration must be >= 0");
  if (!(std::isfinite(o.spin_prior_stddev) && o.spin_prior_stddev >= 0))
    throw std::invalid_argument("SpinFitOptions: spin_prior_stddev must be >= 0");
  if (!(std::isfinite(o.confidence_scale) && o.confidence_scale > 0))
    throw std::invalid_argument("SpinFitOptions: confidence_scale must be > 0");
  if (!(o.max_spin > 0) || std::isnan(o.max_spin))
    throw std::invalid_argument("SpinFitOptions: max_spin must be > 0");
  if (!(o.max_stddev > 0) || std::isnan(o.max_stddev))
    throw std::invalid_argument("SpinFitOptions: max_stddev must be > 0");
  if (!(std::isfinite(o.evidence_tau_min) && o.evidence_tau_min > 0 && std::isfinite(o.evidence_tau_max) &&
        o.evidence_tau_max >= o.evidence_tau_min))
    throw std::invalid_argument("SpinFitOptions: need 0 < evidence_tau_min <= evidence_tau_max, both finite");
  if (!(o.evidence_row_weight > 0 && o.evidence_row_weight <= 1))
    throw std::invalid_argument("SpinFitOptions: evidence_row_weight must be in (0, 1]");
  if (o.cv_row_weights.empty())
    throw std::invalid_argument("SpinFitOptions: cv_row_weights must name at least one row weight");
  for (const double c : o.cv_row_weights)
    if (!(c > 0 && c <= 1)) throw std::invalid_argument("SpinFitOptions: every cv_row_weights entry must be in (0, 1]");
  if (!(o.cv_holdout_fraction > 0 && o.cv_holdout_fraction <= 0.5))
    throw std::invalid_argument("SpinFitOptions: cv_holdout_fraction must be in (0, 0.5]");
  if (o.cv_min_holdout < 2) throw std::invalid_argument("SpinFitOptions: cv_min_holdout must be >= 2");
  if (!(o.max_condition_number > 1)) throw std::invalid_argument("SpinFitOptions: max_condition_number must be > 1");
}

Eigen::Matrix3d cross_matrix(const Eigen::Vector3d& v) {
  Eigen::Matrix3d m;
  m << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return m;
}

// The prior's precision matrix chosen by the evidence, one prior stddev tau_i per eigen-direction
// u_i of M^T M (eigenvalue l_i): there the plain least-squares component z_i = u_i.M^T b / l_i
// has the noise variance s_i^2 = sigma^2 / (c l_i), and with w_i ~ N(0, tau_i^2) its marginal
// likelihood is N(z_i; 0, tau_i^2 + s_i^2), largest at tau_i^2 = max(0, z_i^2 - s_i^2) (clamped
// to the bounds). sigma^2 is the plain fit's residual variance. A direction the rows determine
// poorly (the flight direction) keeps its spin only where it stands out of its own noise.
struct PriorChoice {
  Eigen::Matrix3d precision = Eigen::Matrix3d::Zero();  // added to M^T M
  Eigen::Vector3d tau = Eigen::Vector3d::Zero();         // rad/s, by ascending eigenvalue
  double sigma = 0;                                      // m/s^2
};

PriorChoice evidence_prior(const Eigen::Matrix3d& mtm, const Eigen::Vector3d& mtb, double btb, int rows,
                           const Eigen::Vector3d& c, const SpinFitOptions& o) {
  PriorChoice out;
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(mtm);
  const Eigen::Vector3d l = eig.eigenvalues().cwiseMax(0.0);
  const Eigen::Matrix3d& u = eig.eigenvectors();
  // The plain fit's residual variance (a pseudo-inverse for a singular direction).
  const double l_max = l.maxCoeff();
  Eigen::Vector3d z = Eigen::Vector3d::Zero();
  const Eigen::Vector3d p = u.transpose() * mtb;
  for (int i = 0; i < 3; ++i)
    if (l(i) > 1e-12 * l_max && l(i) > 0) z(i) = p(i) / l(i);
  const double rss = std::max(0.0, btb - z.dot(p));
  const double s2 = std::max(rss / std::max(1, rows - 3), 1e-12);
  out.sigma = std::sqrt(s2);
  Eigen::Vector3d precision = Eigen::Vector3d::Zero();
  for (int i = 0; i < 3; ++i) {
    const double noise = l(i) > 0 ? s2 / (c(i) * l(i)) : std::numeric_limits<double>::infinity();
    const double tau2 = std::isfinite(noise) ? std::max(0.0, z(i) * z(i) - noise) : 0.0;
    const double tau = std::clamp(std::sqrt(tau2), o.evidence_tau_min, o.evidence_tau_max);
    out.tau(i) = tau;
    // In units of the rows: sigma^2 / (c tau^2), as spin_prior_stddev's 1 / sigma_w^2 at unit noise.
    precision(i) = s2 / (c(i) * tau * tau);
  }
  out.precision = u * precision.asDiagonal() * u.transpose();
  return out;
}

// M w = rhs of a run of observations (the cubic through them), as normal equations.
struct NormalEquations {
  Eigen::Matrix3d mtm = Eigen::Matrix3d::Zero();
  Eigen::Vector3d mtb = Eigen::Vector3d::Zero();
  double btb = 0;
  int rows = 0;
};

NormalEquations normal_equations(std::span<const Observation> obs, const TrajectoryPolynomial& poly,
                                 const domain::BallFlightModel& model) {
  NormalEquations ne;
  const Eigen::Vector3d gvec(0, 0, model.gravity());
  for (const auto& o : obs) {
    const Eigen::Vector3d v = poly.velocity(o.t);
    const Eigen::Vector3d a = poly.acceleration(o.t);
    const Eigen::Vector3d rhs = a + model.k_d() * v.norm() * v + gvec;
    const Eigen::Matrix3d m = -model.k_m() * cross_matrix(v);  // k_M (w x v) = -k_M [v]_x w
    ne.mtm += m.transpose() * m;
    ne.mtb += m.transpose() * rhs;
    ne.btb += rhs.squaredNorm();
  }
  ne.rows = 3 * static_cast<int>(obs.size());
  return ne;
}

// The evidence prior's normal matrix for row weight c, with the fixed prior as a floor.
// kCrossValidation: c applies to the two directions that bend the flight; the weakest one (the
// spin about the flight direction, which moves no held-out point) keeps evidence_row_weight.
Eigen::Matrix3d evidence_normal(const NormalEquations& ne, double c, const SpinFitOptions& o, PriorChoice* choice) {
  Eigen::Vector3d cs = Eigen::Vector3d::Constant(c);
  if (o.prior_weight == SpinPriorWeight::kCrossValidation) cs(0) = o.evidence_row_weight;
  const PriorChoice pc = evidence_prior(ne.mtm, ne.mtb, ne.btb, ne.rows, cs, o);
  Eigen::Matrix3d normal = ne.mtm + pc.precision;
  // spin_prior_stddev > 0 stays as a floor: the evidence adds to it, never removes it.
  if (o.spin_prior_stddev > 0)
    normal += Eigen::Matrix3d::Identity() / (o.spin_prior_stddev * o.spin_prior_stddev);
  if (choice) *choice = pc;
  return normal;
}

// The state at start.t that, flown with start.spin, best fits the fitted observations (back in
// time): Gauss-Newton on position and velocity with the Jacobian of free flight, [I, dt I], which
// two iterations make exact enough (drag and Magnus change it little over a window). Why not
// the cubic's state: its end-point velocity is off by more than the spin moves the held-out
// points, and it is the same for every candidate, so it would not tell them apart.
domain::BallState fit_state(domain::BallState state, std::span<const Observation> fitted,
                            const domain::BallFlightModel& model, double max_step) {
  for (int iter = 0; iter < 2; ++iter) {
    double n = 0, sd = 0, sdd = 0;
    Eigen::Vector3d sr = Eigen::Vector3d::Zero(), srd = Eigen::Vector3d::Zero();
    domain::BallState s = state;
    for (auto it = fitted.rbegin(); it != fitted.rend(); ++it) {
      // integrate() refuses a non-finite state: a diverged candidate gives up here.
      if (!s.is_finite()) return s;
      s = model.integrate(s, it->t - s.t, max_step);
      const double dt = it->t - state.t;
      const Eigen::Vector3d r = it->position - s.position;
      n += 1;
      sd += dt;
      sdd += dt * dt;
      sr += r;
      srd += r * dt;
    }
    const double det = n * sdd - sd * sd;
    if (!(det > 0) || !std::isfinite(det)) break;
    state.position += (sdd * sr - sd * srd) / det;
    state.velocity += (n * srd - sd * sr) / det;
  }
  return state;
}

// prior_weight = kCrossValidation: the row weight whose spin, fitted on the earlier observations,
// best predicts the held-out latest ones (magnus_spin_fit.h). nullopt: too short to hold out.
struct CvChoice {
  double row_weight = 0;
  double error = 0, error_shrunk = 0;  // m, RMS over the held-out positions
  int holdout = 0;
};

std::optional<CvChoice> cross_validate(std::span<const Observation> obs, const domain::BallFlightModel& model,
                                       const SpinFitOptions& o) {
  const int n = static_cast<int>(obs.size());
  const int h = std::max(o.cv_min_holdout, static_cast<int>(std::lround(o.cv_holdout_fraction * n)));
  const int train = n - h;
  if (train < o.min_observations || obs[train - 1].t - obs.front().t < o.min_duration) return std::nullopt;
  const auto fitted = obs.first(static_cast<std::size_t>(train));
  const auto held = obs.subspan(static_cast<std::size_t>(train));
  const auto poly = TrajectoryPolynomial::fit(fitted, 3);
  if (!poly) return std::nullopt;
  const NormalEquations ne = normal_equations(fitted, *poly, model);
  domain::BallState start;
  start.t = fitted.back().t;
  start.position = poly->position(start.t);
  start.velocity = poly->velocity(start.t);
  if (!start.position.allFinite() || !start.velocity.allFinite()) return std::nullopt;
  // The integration step: fine against the flight's time scales (the held-out span is ~0.1 s).
  constexpr double kMaxStep = 0.002;
  struct Scored {
    double c, mse, se;  // m^2: the mean squared error over the held-out points and its standard error
  };
  std::vector<Scored> scored;
  for (const double c : o.cv_row_weights) {
    const Eigen::LDLT<Eigen::Matrix3d> ldlt(evidence_normal(ne, c, o, nullptr));
    if (ldlt.info() != Eigen::Success) continue;
    domain::BallState s = start;
    s.spin = ldlt.solve(ne.mtb);
    if (!s.spin.allFinite() || s.spin.norm() > o.max_spin) continue;
    s = fit_state(s, fitted, model, kMaxStep);
    if (!s.position.allFinite() || !s.velocity.allFinite()) continue;
    double sum = 0, sum2 = 0;
    for (const auto& p : held) {
      if (!s.is_finite()) break;
      s = model.integrate(s, p.t - s.t, kMaxStep);
      const double e2 = (s.position - p.position).squaredNorm();
      sum += e2;
      sum2 += e2 * e2;
    }
    const double m = static_cast<double>(held.size());
    if (!s.is_finite()) continue;
    const double mse = sum / m;
    const double se = std::sqrt(std::max(0.0, sum2 / m - mse * mse) / m);
    if (std::isfinite(mse) && std::isfinite(se)) scored.push_back({c, mse, se});
  }
  if (scored.empty()) return std::nullopt;
  const auto best = std::min_element(scored.begin(), scored.end(), [](const Scored& a, const Scored& b) { return a.mse < b.mse; });
  const auto shrunk = std::min_element(scored.begin(), scored.end(), [](const Scored& a, const Scored& b) { return a.c < b.c; });
  // The one-standard-error rule: the smallest row weight (the most shrinkage) whose error is
  // within one standard error of the best one's. Why: the held-out errors of neighbouring row
  // weights differ by less than their noise on a flight without clear spin, and there the
  // smaller spin is the safer one (it is what the flight has shown beyond doubt).
  const Scored* pick = &*best;
  for (const Scored& sc : scored)
    if (sc.mse <= best->mse + best->se && sc.c < pick->c) pick = &sc;
  return CvChoice{pick->c, std::sqrt(pick->mse), std::sqrt(shrunk->mse), h};
}

}  // namespace

std::string_view to_string(SpinFitStatus status) {
  switch (status) {
    case SpinFitStatus::kNoEstimate: return "no_estimate";
    case SpinFitStatus::kEstimate: return "estimate";
    case SpinFitStatus::kIllConditioned: return "ill_conditioned";
    case SpinFitStatus::kImplausible: return "implausible";
  }
  return "unknown";
}

SpinEstimate fit_spin(std::span<const Observation> input, const domain::BallFlightModel& model,
                      const SpinFitOptions& options) {
  validate(options);
  SpinEstimate out;
  std::vector<Observation> obs;
  obs.reserve(input.size());
  int skipped = 0;
  for (const auto& o : input) {
    if (!std::isfinite(o.t) || !o.position.allFinite() || (!obs.empty() && !(o.t > obs.back().t))) {
      ++skipped;
      continue;
    }
    obs.push_back(o);
  }
  if (skipped > 0)
    out.warning = "spin fit: skipped " + std::to_string(skipped) +
                  " observation(s) with non-finite values or non-increasing time";
  if (static_cast<int>(obs.size()) > options.max_observations)
    obs.erase(obs.begin(), obs.end() - options.max_observations);
  const int n = static_cast<int>(obs.size());
  out.observations_used = n;
  if (n < options.min_observations || obs.back().t - obs.front().t < options.min_duration) {
    if (!out.warning.empty()) out.warning += "; ";
    char buf[160];
    std::snprintf(buf, sizeof(buf), "spin fit: %d observation(s) over %.3f s, need %d over %.3f s",
                  n, n > 0 ? obs.back().t - obs.front().t : 0.0, options.min_observations,
                  options.min_duration);
    out.warning += buf;
    return out;
  }
  const auto poly = TrajectoryPolynomial::fit(obs, 3);
  if (!poly) {
    out.warning = "spin fit: cubic fit failed";
    return out;
  }
  const double k_m = model.k_m();
  if (!(k_m > 0)) {
    out.warning = "spin fit: k_M of the flight model is 0, spin is not observable";
    return out;
  }
  const NormalEquations ne = normal_equations(obs, *poly, model);
  const Eigen::Matrix3d& mtm = ne.mtm;
  const Eigen::Vector3d& mtb = ne.mtb;
  const double btb = ne.btb;
  Eigen::Matrix3d normal = mtm;
  if (options.prior_weight != SpinPriorWeight::kFixed) {
    double c = options.evidence_row_weight;
    if (options.prior_weight == SpinPriorWeight::kCrossValidation) {
      if (const auto cv = cross_validate(obs, model, options)) {
        c = cv->row_weight;
        out.cross_validated = true;
        out.cv_error = cv->error;
        out.cv_error_shrunk = cv->error_shrunk;
        out.cv_holdout = cv->holdout;
      } else {
        if (!out.warning.empty()) out.warning += "; ";
        out.warning += "spin fit: too few observations to hold " + std::to_string(options.cv_min_holdout) +
                       " out for cross-validation, evidence_row_weight used";
      }
    }
    // The posterior mean of the chosen (tau, sigma): least squares with the prior weight
    // sigma^2 / (c tau^2) relative to the rows.
    PriorChoice pc;
    normal = evidence_normal(ne, c, options, &pc);
    out.prior_stddev = pc.tau;
    out.noise_stddev = pc.sigma;
    out.row_weight = c;
  } else if (options.spin_prior_stddev > 0) {
    out.prior_stddev.setConstant(options.spin_prior_stddev);
    // Weight of the prior relative to the rows: rows are in m/s^2 with ~unit scale; the prior
    // adds (w / sigma_w)^2 scaled by the residual level of a typical row (1 m/s^2).
    normal += Eigen::Matrix3d::Identity() / (options.spin_prior_stddev * options.spin_prior_stddev);
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(mtm);
  const double ev_min = std::max(eig.eigenvalues()(0), 0.0);
  const double ev_max = eig.eigenvalues()(2);
  out.condition_number = ev_min > 0 ? std::sqrt(ev_max / ev_min) : std::numeric_limits<double>::infinity();
  const Eigen::LDLT<Eigen::Matrix3d> ldlt(normal);
  if (ldlt.info() != Eigen::Success || !(ldlt.rcond() > 1e-15)) {
    out.status = SpinFitStatus::kNoEstimate;
    out.warning = "spin fit: M is singular (the velocity direction does not change)";
    return out;
  }
  const Eigen::Vector3d w = ldlt.solve(mtb);
  if (!w.allFinite()) {
    out.warning = "spin fit: non-finite solution";
    return out;
  }
  const int rows = 3 * n;
  const double ss = std::max(0.0, btb - 2.0 * w.dot(mtb) + w.dot(mtm * w));
  out.residual_rms = std::sqrt(ss / rows);
  const double s2 = ss / std::max(1, rows - 3);
  const Eigen::Matrix3d cov = s2 * ldlt.solve(Eigen::Matrix3d::Identity());
  out.covariance = cov;
  out.stddev = cov.diagonal().cwiseMax(0.0).cwiseSqrt();
  out.spin = w;
  out.confidence = std::exp(-out.stddev.norm() / options.confidence_scale);
  if (!std::isfinite(out.confidence)) out.confidence = 0;
  out.status = out.condition_number > options.max_condition_number ? SpinFitStatus::kIllConditioned
                                                                    : SpinFitStatus::kEstimate;
  if (out.status == SpinFitStatus::kIllConditioned) {
    char buf[128];
    std::snprintf(buf, sizeof(buf), "spin fit: M is ill-conditioned (condition number %.3g)",
                  out.condition_number);
    if (!out.warning.empty()) out.warning += "; ";
    out.warning += buf;
  }
  if (!out.stddev.allFinite()) {
    out.stddev.setConstant(std::numeric_limits<double>::max());
    out.confidence = 0;
  }
  const double stddev_norm = out.stddev.allFinite() && out.stddev.maxCoeff() < 1e150
                                 ? out.stddev.norm() : std::numeric_limits<double>::infinity();
  if (out.spin.norm() > options.max_spin || !(stddev_norm <= options.max_stddev)) {
    out.status = SpinFitStatus::kImplausible;
    char buf[200];
    std::snprintf(buf, sizeof(buf),
                  "spin fit: implausible |w| = %.4g rad/s (bound %.4g), |stddev| = %.3g rad/s (bound %.3g), "
                  "residual %.3g m/s^2 over %d observations",
                  out.spin.norm(), options.max_spin, stddev_norm, options.max_stddev, out.residual_rms, n);
    if (!out.warning.empty()) out.warning += "; ";
    out.warning += buf;
  }
  return out;
}

ThroughBounceFit fit_spin_through_bounce(const SpinEstimate& pre, std::span<const Observation> input,
                                         const domain::BallFlightModel& model, const BounceConstraint& bc,
                                         const SpinFitOptions& options) {
  validate(options);
  ThroughBounceFit out;
  out.before.status = SpinFitStatus::kNoEstimate;
  auto refuse = [&](const std::string& why) {
    ThroughBounceFit none;
    none.before.warning = "spin fit through the bounce: " + why;
    return none;
  };
  if (!(bc.velocity_stddev > 0) || !std::isfinite(bc.velocity_stddev) || bc.min_observations_after < 4 || !bc.bounce)
    throw std::invalid_argument("BounceConstraint: need velocity_stddev > 0, min_observations_after >= 4 and a bounce model");
  if (!pre.has_estimate()) return refuse("no pre-bounce estimate");
  if (!pre.spin.allFinite() || !pre.covariance.allFinite() || !(pre.covariance.trace() > 0))
    return refuse("the pre-bounce estimate has no usable covariance");
  if (!std::isfinite(bc.time) || !bc.velocity_before.allFinite()) return refuse("non-finite contact time or velocity");
  std::vector<Observation> after;
  after.reserve(input.size());
  for (const auto& o : input)
    if (std::isfinite(o.t) && o.position.allFinite() && o.t >= bc.time && (after.empty() || o.t > after.back().t))
      after.push_back(o);
  if (static_cast<int>(after.size()) < bc.min_observations_after)
    return refuse(std::to_string(after.size()) + " usable post-bounce observation(s), need " +
                  std::to_string(bc.min_observations_after));
  // The velocity just after the contact: a quadratic through the first post-bounce observations
  // (a short stretch, where drag and Magnus bend it little).
  const std::size_t first = std::min<std::size_t>(after.size(), 12);
  const auto poly = TrajectoryPolynomial::fit(std::span<const Observation>(after).first(first), 2);
  if (!poly) return refuse("the post-bounce polynomial fit failed");
  out.velocity_after = poly->velocity(bc.time);
  if (!out.velocity_after.allFinite()) return refuse("non-finite post-bounce velocity");
  // The post-bounce segment's own Magnus fit, where it has one: a measurement of the spin after.
  std::optional<SpinEstimate> post;
  {
    SpinEstimate f = fit_spin(after, model, options);
    if (f.has_estimate() && f.covariance.allFinite() && f.covariance.trace() > 0) post = f;
  }
  auto contact = [&](const Eigen::Vector3d& w) {
    domain::BallState b;
    b.t = bc.time;
    b.velocity = bc.velocity_before;
    b.spin = w;
    return bc.bounce(b);
  };
  // The fits' covariances count every row as independent; the rows of one cubic are not, so
  // both are widened by 1 / evidence_row_weight, the fraction of an independent row each counts as.
  const double widen = 1.0 / options.evidence_row_weight;
  const Eigen::Matrix3d c0_inv = (widen * pre.covariance).inverse();
  if (!c0_inv.allFinite()) return refuse("the pre-bounce covariance is singular");
  const double rv = 1.0 / (bc.velocity_stddev * bc.velocity_stddev);
  Eigen::Matrix3d post_inv = Eigen::Matrix3d::Zero();
  if (post) {
    post_inv = (widen * post->covariance).inverse();
    if (!post_inv.allFinite()) post.reset();
  }
  out.used_post_bounce_fit = post.has_value();
  Eigen::Vector3d w = pre.spin;
  out.velocity_residual_before = (out.velocity_after - contact(w).velocity).norm();
  Eigen::Matrix3d info = c0_inv;
  constexpr double kStep = 1.0;  // rad/s: central differences
  for (int iter = 0; iter < 4; ++iter) {
    const domain::BallState at = contact(w);
    if (!at.velocity.allFinite() || !at.spin.allFinite()) return refuse("the bounce model gave a non-finite state");
    Eigen::Matrix3d jv, jw;
    for (int k = 0; k < 3; ++k) {
      Eigen::Vector3d d = Eigen::Vector3d::Zero();
      d(k) = kStep;
      const domain::BallState p = contact(w + d), m = contact(w - d);
      jv.col(k) = (p.velocity - m.velocity) / (2 * kStep);
      jw.col(k) = (p.spin - m.spin) / (2 * kStep);
    }
    // Normal equations of the prior (w0, C0), the velocity rows and the post-bounce spin rows.
    info = c0_inv + rv * jv.transpose() * jv;
    Eigen::Vector3d g = c0_inv * (pre.spin - w) + rv * jv.transpose() * (out.velocity_after - at.velocity);
    if (post) {
      info += jw.transpose() * post_inv * jw;
      g += jw.transpose() * post_inv * (post->spin - at.spin);
    }
    const Eigen::LDLT<Eigen::Matrix3d> ldlt(info);
    if (ldlt.info() != Eigen::Success) return refuse("singular normal equations");
    const Eigen::Vector3d step = ldlt.solve(g);
    if (!step.allFinite()) return refuse("non-finite step");
    w += step;
    if (step.norm() < 1e-6) break;
  }
  const Eigen::Matrix3d cov = info.inverse();
  const domain::BallState at = contact(w);
  if (!w.allFinite() || !cov.allFinite() || !at.spin.allFinite()) return refuse("non-finite solution");
  Eigen::Matrix3d jw;
  for (int k = 0; k < 3; ++k) {
    Eigen::Vector3d d = Eigen::Vector3d::Zero();
    d(k) = kStep;
    jw.col(k) = (contact(w + d).spin - contact(w - d).spin) / (2 * kStep);
  }
  out.before = pre;
  out.before.spin = w;
  // Reported in the fits' own (row-independent) units, as fit_spin's, so confidences compare.
  out.before.covariance = cov / widen;
  out.before.stddev = out.before.covariance.diagonal().cwiseMax(0.0).cwiseSqrt();
  out.before.confidence = std::exp(-out.before.stddev.norm() / options.confidence_scale);
  if (!std::isfinite(out.before.confidence) || !out.before.stddev.allFinite()) return refuse("non-finite covariance");
  out.before.observations_used = pre.observations_used + static_cast<int>(after.size());
  out.before.warning.clear();
  out.velocity_residual = (out.velocity_after - at.velocity).norm();
  out.spin_after = at.spin;
  out.covariance_after = jw * out.before.covariance * jw.transpose();
  if (w.norm() > options.max_spin) {
    out.before.status = SpinFitStatus::kImplausible;
    out.before.warning = "spin fit through the bounce: implausible |w| = " + std::to_string(w.norm()) + " rad/s";
  }
  return out;
}

MagnusSpinFitter::MagnusSpinFitter(const domain::BallFlightModel& model, const SpinFitOptions& options)
    : model_(model), options_(options) {
  validate(options_);
}

SpinEstimate MagnusSpinFitter::add(const Observation& obs) {
  const std::optional<double> last = window_.empty() ? std::nullopt : std::optional(window_.back().t);
  const InputCheck check = check_observation(obs, last);
  if (!check.ok()) {
    SpinEstimate out = current_;
    out.warning = "spin fit: " + check.message;
    return out;
  }
  window_.push_back(obs);
  while (static_cast<int>(window_.size()) > options_.max_observations) window_.pop_front();
  scratch_.assign(window_.begin(), window_.end());
  current_ = fit_spin(scratch_, model_, options_);
  return current_;
}

void MagnusSpinFitter::reset() {
  window_.clear();
  current_ = SpinEstimate{};
}

}  // namespace topspin::estimation
