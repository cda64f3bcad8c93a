#include "topspin/estimation/curve_fit_estimator.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <optional>
#include <stdexcept>

#include <Eigen/Cholesky>

namespace topspin::estimation {
namespace {

// Earliest root u in [lo, hi] of a u^2 + b u + c = 0 where the derivative 2 a u + b has the sign
// `slope_sign` (-1: falling through zero, +1: rising). nullopt if none.
std::optional<double> earliest_root(double a, double b, double c, double lo, double hi,
                                    int slope_sign) {
  double roots[2];
  int n = 0;
  if (std::abs(a) < 1e-12) {
    if (std::abs(b) > 1e-12) roots[n++] = -c / b;
  } else {
    const double disc = b * b - 4 * a * c;
    if (disc >= 0) {
      const double sq = std::sqrt(disc);
      const double q = -0.5 * (b + (b >= 0 ? sq : -sq));
      roots[n++] = q / a;
      if (std::abs(q) > 0) roots[n++] = c / q;
    }
  }
  std::optional<double> best;
  for (int i = 0; i < n; ++i) {
    const double u = roots[i];
    if (!std::isfinite(u) || u < lo || u > hi) continue;
    const double slope = 2 * a * u + b;
    if (slope_sign < 0 ? slope >= 0 : slope <= 0) continue;
    if (!best || u < *best) best = u;
  }
  return best;
}

// One polynomial piece p(t) = p0 + v0 u + 0.5 acc u^2, u = t - t0.
struct Piece {
  double t0 = 0;
  Eigen::Vector3d p0, v0, acc;
  Eigen::Vector3d position(double u) const { return p0 + v0 * u + 0.5 * acc * u * u; }
  Eigen::Vector3d velocity(double u) const { return v0 + acc * u; }
};

std::string fmt(const char* f, double a, double b = 0, double c = 0, double d = 0) {
  char buf[200];
  std::snprintf(buf, sizeof(buf), f, a, b, c, d);
  return buf;
}

}  // namespace

CurveFitEstimator::CurveFitEstimator(const domain::BallFlightModel& model,
                                     const CurveFitOptions& options)
    : model_(model), options_(options) {
  const auto& o = options_;
  if (!(std::isfinite(o.curvature_weight) && o.curvature_weight >= 0))
    throw std::invalid_argument("CurveFitOptions: curvature_weight must be >= 0");
  if (!o.curvature_prior.allFinite())
    throw std::invalid_argument("CurveFitOptions: curvature_prior must be finite");
  const int min_needed = o.curvature_weight > 0 ? 2 : 3;
  if (o.min_observations < min_needed)
    throw std::invalid_argument("CurveFitOptions: min_observations must be >= 2 (with a prior) or 3");
  if (o.max_observations < o.min_observations)
    throw std::invalid_argument("CurveFitOptions: max_observations must be >= min_observations");
  if (!o.bounce_velocity_factor.allFinite() || !o.bounce_curvature_factor.allFinite() ||
      !std::isfinite(o.plane_x) || !(std::isfinite(o.max_duration) && o.max_duration > 0) ||
      !(std::isfinite(o.sample_interval) && o.sample_interval >= 0))
    throw std::invalid_argument("CurveFitOptions: prediction options must be finite (max_duration > 0)");
  obs_.reserve(static_cast<std::size_t>(std::min(o.max_observations, 512)));
}

void CurveFitEstimator::on_reset() {
  obs_.clear();
  coeffs_.setZero();
  valid_ = false;
}

bool CurveFitEstimator::solve(const Eigen::Vector3d& prior, Eigen::Matrix3d& coeffs) const {
  Eigen::Matrix3d ata = Eigen::Matrix3d::Zero();
  Eigen::Matrix3d atb = Eigen::Matrix3d::Zero();
  for (const auto& o : obs_) {
    const double tau = o.t - t_ref_;
    const Eigen::Vector3d row(1.0, tau, tau * tau);
    ata += row * row.transpose();
    atb += row * o.position.transpose();
  }
  // lambda^2 (2 c2 - a_prior)^2 added to the least-squares cost.
  const double l2 = options_.curvature_weight * options_.curvature_weight;
  ata(2, 2) += 4.0 * l2;
  atb.row(2) += 2.0 * l2 * prior.transpose();
  const Eigen::LDLT<Eigen::Matrix3d> ldlt(ata);
  if (ldlt.info() != Eigen::Success || !(ldlt.rcond() > 1e-14)) return false;
  coeffs = ldlt.solve(atb);
  return coeffs.allFinite();
}

Eigen::Vector3d CurveFitEstimator::model_prior(const Eigen::Matrix3d& c) const {
  auto velocity_at = [&](double tau) {
    return Eigen::Vector3d(c.row(1).transpose() + 2.0 * tau * c.row(2).transpose());
  };
  if (options_.prior == CurvaturePrior::kModelLocal) {
    const double tau_mid = 0.5 * (obs_.front().t - t_ref_);
    return model_.acceleration(velocity_at(tau_mid), spin());
  }
  // Mean acceleration along the model flight from the first observation to the table contact
  // (or the hitting plane, or 1.5 s).
  const double tau0 = obs_.front().t - t_ref_;
  domain::BallState s;
  s.t = 0;
  s.position = c.row(0).transpose() + tau0 * c.row(1).transpose() + tau0 * tau0 * c.row(2).transpose();
  s.velocity = velocity_at(tau0);
  s.spin = spin();
  const Eigen::Vector3d v0 = s.velocity;
  constexpr double kStep = 0.005;
  const double r = model_.radius() + options_.table.surface_z;
  for (int i = 0; i < 300; ++i) {
    const domain::BallState n = model_.step(s, kStep, domain::Integrator::kRk4);
    if ((n.position.z() < r && n.velocity.z() < 0) || n.position.x() < options_.plane_x) break;
    s = n;
  }
  if (s.t < 2 * kStep) return model_.acceleration(v0, spin());
  return (s.velocity - v0) / s.t;
}

StateEstimate CurveFitEstimator::accept(const Observation& obs) {
  obs_.push_back(obs);
  if (static_cast<int>(obs_.size()) > options_.max_observations) obs_.erase(obs_.begin());
  StateEstimate out;
  out.observations_used = static_cast<int>(obs_.size());
  valid_ = false;
  if (out.observations_used < options_.min_observations) return out;
  t_ref_ = obs.t;
  Eigen::Matrix3d c;
  if (!solve(options_.curvature_prior, c)) {
    out.warning = "curve_fit: degenerate least-squares problem";
    return out;
  }
  if (options_.prior != CurvaturePrior::kConstant && options_.curvature_weight > 0) {
    const Eigen::Vector3d prior = model_prior(c);
    Eigen::Matrix3d c2;
    if (prior.allFinite() && solve(prior, c2)) c = c2;
  }
  coeffs_ = c;
  valid_ = true;
  out.status = EstimateStatus::kEstimate;
  out.state.t = obs.t;
  out.state.position = c.row(0).transpose();
  out.state.velocity = c.row(1).transpose();
  return out;
}

domain::BallPrediction CurveFitEstimator::predict(bool bounced_on_robot_half) const {
  using domain::PredictionStatus;
  domain::BallPrediction out;
  if (!valid_) {
    out.status = PredictionStatus::kInvalidState;
    out.message = "curve_fit: no estimate yet";
    return out;
  }
  const auto& o = options_;
  const double r = model_.radius();
  const domain::TableGeometry& table = o.table;
  Piece piece;
  piece.t0 = t_ref_;
  piece.p0 = coeffs_.row(0).transpose();
  piece.v0 = coeffs_.row(1).transpose();
  piece.acc = 2.0 * coeffs_.row(2).transpose();
  Eigen::Vector3d spin_now = spin();

  auto state_at = [&](const Piece& pc, double u) {
    domain::BallState s;
    s.t = pc.t0 + u;
    s.position = pc.position(u);
    s.velocity = pc.velocity(u);
    s.spin = spin_now;
    return s;
  };
  auto add_samples = [&](const Piece& pc, double u_end) {
    if (o.sample_interval <= 0) return;
    for (double u = 0; u < u_end; u += o.sample_interval) out.samples.push_back(state_at(pc, u));
  };
  out.final_state = state_at(piece, 0);

  if (piece.p0.x() <= o.plane_x) {
    out.status = PredictionStatus::kPastPlane;
    out.message = fmt("curve_fit: ball at x = %.3f m is already at or behind the plane", piece.p0.x());
    return out;
  }
  if (piece.v0.x() >= -0.05) {
    out.status = PredictionStatus::kMovingAway;
    out.message = fmt("curve_fit: ball is not flying toward the hitting plane (v_x = %.3f m/s)",
                      piece.v0.x());
    return out;
  }
  bool bounced = bounced_on_robot_half;
  const double t_end = t_ref_ + o.max_duration;
  for (int k = 0; k < 6; ++k) {
    const double horizon = t_end - piece.t0;
    const double lo = k == 0 ? 0.0 : 1e-6;  // a post-bounce piece starts on the surface
    const auto u_plane = earliest_root(0.5 * piece.acc.x(), piece.v0.x(), piece.p0.x() - o.plane_x,
                                       0.0, horizon, -1);
    const auto u_bounce = earliest_root(0.5 * piece.acc.z(), piece.v0.z(), piece.p0.z() - (table.surface_z + r), lo,
                                        horizon, -1);
    std::optional<double> u_net;
    if (table.has_net() && piece.p0.x() > table.net_x + r) {
      const auto un = earliest_root(0.5 * piece.acc.x(), piece.v0.x(),
                                    piece.p0.x() - (table.net_x + r), 0.0, horizon, -1);
      if (un) {
        const Eigen::Vector3d q = piece.position(*un);
        if (q.z() - table.surface_z <= table.net_height + r &&
            std::abs(q.y()) <= table.half_width() + table.net_overhang + r)
          u_net = un;
      }
    }
    const double inf = std::numeric_limits<double>::infinity();
    const double a_plane = u_plane.value_or(inf), a_bounce = u_bounce.value_or(inf),
                 a_net = u_net.value_or(inf);
    const double first = std::min({a_plane, a_bounce, a_net});
    if (first == inf) {
      add_samples(piece, horizon);
      out.final_state = state_at(piece, horizon);
      const bool approaching = piece.velocity(horizon).x() < 0;
      out.status = approaching ? PredictionStatus::kTimeout : PredictionStatus::kMovingAway;
      out.message = approaching ? "curve_fit: no plane crossing within max_duration"
                                : "curve_fit: the polynomial turns away before the hitting plane";
      return out;
    }
    add_samples(piece, first);
    if (first == a_net) {
      out.final_state = state_at(piece, a_net);
      out.samples.push_back(out.final_state);
      out.status = PredictionStatus::kHitsNet;
      out.message = fmt("curve_fit: ball hits the net at t = %.3f s", out.final_state.t);
      return out;
    }
    if (first == a_plane) {
      out.hit = state_at(piece, a_plane);
      out.final_state = *out.hit;
      out.samples.push_back(*out.hit);
      out.status = bounced ? PredictionStatus::kReachesPlane : PredictionStatus::kNoBounceBeforePlane;
      out.message = bounced ? fmt("curve_fit: ball reaches the plane at t = %.3f s", out.hit->t)
                            : "curve_fit: ball crosses the plane without bouncing on the robot's half";
      return out;
    }
    // Contact.
    domain::BallState before = state_at(piece, a_bounce);
    before.position.z() = r;
    if (!table.on_table(before.position.x(), before.position.y())) {
      out.final_state = before;
      out.samples.push_back(before);
      out.status = PredictionStatus::kMissesTable;
      out.message = fmt("curve_fit: ball comes down beside the table at (%.3f, %.3f) m",
                        before.position.x(), before.position.y());
      return out;
    }
    const Eigen::Vector3d acc_before = piece.acc;
    domain::TableContact contact;
    contact.before = before;
    contact.after = domain::apply_bounce(before, o.bounce);  // spin after the contact
    contact.after.velocity = o.bounce_velocity_factor.cwiseProduct(before.velocity);
    contact.on_robot_half = before.position.x() < table.net_x;
    out.contacts.push_back(contact);
    if (contact.on_robot_half && !out.bounce) out.bounce = contact;
    bounced = bounced || contact.on_robot_half;
    spin_now = contact.after.spin;
    piece.t0 = before.t;
    piece.p0 = before.position;
    piece.v0 = contact.after.velocity;
    piece.acc = o.bounce_curvature_factor.cwiseProduct(acc_before);
    if (piece.v0.x() >= -0.05) {
      out.final_state = contact.after;
      out.status = PredictionStatus::kMovingAway;
      out.message = "curve_fit: after the bounce the ball no longer flies toward the plane";
      return out;
    }
  }
  out.status = PredictionStatus::kTimeout;
  out.message = "curve_fit: too many table contacts";
  return out;
}

}  // namespace topspin::estimation
