#include "topspin/domain/racket_rebound.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace topspin::domain {

void RacketReboundOptions::validate() const {
  auto need = [](bool ok, const char* field, const char* rule) {
    if (!ok) throw std::invalid_argument(std::string("RacketReboundOptions: ") + field + " " + rule);
  };
  need(std::isfinite(restitution) && restitution >= 0 && restitution <= 1, "restitution", "must be in [0, 1]");
  need(std::isfinite(min_restitution) && min_restitution >= 0 && min_restitution <= restitution, "min_restitution",
       "must be in [0, restitution]");
  need(std::isfinite(restitution_slope) && restitution_slope >= 0, "restitution_slope", "must be >= 0");
  need(std::isfinite(friction) && friction >= 0, "friction", "must be >= 0");
  need(std::isfinite(tangential_restitution) && tangential_restitution >= 0 && tangential_restitution <= 1,
       "tangential_restitution", "must be in [0, 1]");
  need(std::isfinite(inertia_factor) && inertia_factor > 0, "inertia_factor", "must be > 0");
  need(std::isfinite(radius) && radius > 0, "radius", "must be > 0");
}

std::optional<RacketRebound> racket_rebound(const BallState& before, const Eigen::Vector3d& face_normal,
                                            const Eigen::Vector3d& racket_velocity,
                                            const RacketReboundOptions& o) {
  if (!before.is_finite() || !face_normal.allFinite() || !racket_velocity.allFinite()) return std::nullopt;
  const double length = face_normal.norm();
  if (!(length > 1e-12)) return std::nullopt;
  const Eigen::Vector3d n = face_normal / length;

  RacketRebound out;
  out.after = before;
  const Eigen::Vector3d u = before.velocity - racket_velocity;
  const double u_n = u.dot(n);
  if (u_n >= 0) return out;
  out.impact = true;

  const double e = std::clamp(o.restitution - o.restitution_slope * (-u_n), o.min_restitution, 1.0);
  const double p = (1 + e) * (-u_n);
  const Eigen::Vector3d lever = -o.radius * n;  // ball centre -> contact point
  const Eigen::Vector3d slip = u + before.spin.cross(lever);
  const Eigen::Vector3d slip_t = slip - slip.dot(n) * n;
  const double k = o.inertia_factor;
  Eigen::Vector3d j = -(1 + o.tangential_restitution) * k / (1 + k) * slip_t;
  const double slip_speed = slip_t.norm();
  if (j.norm() > o.friction * p && slip_speed > 1e-12) {
    j = -o.friction * p * slip_t / slip_speed;
    out.sliding = true;
  }
  out.after.velocity = before.velocity + p * n + j;
  out.after.spin = before.spin + lever.cross(j) / (k * o.radius * o.radius);
  return out;
}

}  // namespace topspin::domain
