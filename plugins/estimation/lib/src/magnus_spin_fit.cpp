#include "topspin/estimation/magnus_spin_fit.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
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
                           const SpinFitOptions& o) {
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
  const double c = o.evidence_row_weight;
  Eigen::Vector3d precision = Eigen::Vector3d::Zero();
  for (int i = 0; i < 3; ++i) {
    const double noise = l(i) > 0 ? s2 / (c * l(i)) : std::numeric_limits<double>::infinity();
    const double tau2 = std::isfinite(noise) ? std::max(0.0, z(i) * z(i) - noise) : 0.0;
    const double tau = std::clamp(std::sqrt(tau2), o.evidence_tau_min, o.evidence_tau_max);
    out.tau(i) = tau;
    // In units of the rows: sigma^2 / (c tau^2), as spin_prior_stddev's 1 / sigma_w^2 at unit noise.
    precision(i) = s2 / (c * tau * tau);
  }
  out.precision = u * precision.asDiagonal() * u.transpose();
  return out;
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
  // Normal equations of M w = rhs, accumulated row block by row block.
  Eigen::Matrix3d mtm = Eigen::Matrix3d::Zero();
  Eigen::Vector3d mtb = Eigen::Vector3d::Zero();
  double btb = 0;
  const Eigen::Vector3d gvec(0, 0, model.gravity());
  for (const auto& o : obs) {
    const Eigen::Vector3d v = poly->velocity(o.t);
    const Eigen::Vector3d a = poly->acceleration(o.t);
    const Eigen::Vector3d rhs = a + model.k_d() * v.norm() * v + gvec;
    const Eigen::Matrix3d m = -k_m * cross_matrix(v);  // k_M (w x v) = -k_M [v]_x w
    mtm += m.transpose() * m;
    mtb += m.transpose() * rhs;
    btb += rhs.squaredNorm();
  }
  Eigen::Matrix3d normal = mtm;
  if (options.prior_weight == SpinPriorWeight::kEvidence) {
    // The posterior mean of the chosen (tau, sigma): least squares with the prior weight
    // sigma^2 / (c tau^2) relative to the rows.
    const PriorChoice pc = evidence_prior(mtm, mtb, btb, 3 * n, options);
    out.prior_stddev = pc.tau;
    out.noise_stddev = pc.sigma;
    normal += pc.precision;
    // spin_prior_stddev > 0 stays as a floor: the evidence adds to it, never removes it.
    if (options.spin_prior_stddev > 0)
      normal += Eigen::Matrix3d::Identity() / (options.spin_prior_stddev * options.spin_prior_stddev);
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
