#include "topspin/estimation/magnus_spin_fit.h"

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
  if (!(o.max_condition_number > 1)) throw std::invalid_argument("SpinFitOptions: max_condition_number must be > 1");
}

Eigen::Matrix3d cross_matrix(const Eigen::Vector3d& v) {
  Eigen::Matrix3d m;
  m << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return m;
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
  if (options.spin_prior_stddev > 0) {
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
