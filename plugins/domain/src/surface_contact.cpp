#include "topspin/domain/surface_contact.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <numbers>
#include <string>

namespace topspin::domain {

double BallProperties::area() const { return std::numbers::pi * radius * radius; }
double BallProperties::volume() const { return 4.0 / 3.0 * std::numbers::pi * radius * radius * radius; }

double ContactMaterial::restitution_at(double normal_speed) const {
  const double e = restitution - restitution_slope * std::abs(normal_speed);
  return std::clamp(e, std::clamp(min_restitution, 0.0, 1.0), 1.0);
}

void ContactMaterial::validate(const char* what) const {
  auto bad = [&](const char* field) {
    throw std::invalid_argument(std::string(what) + ": ContactMaterial." + field + " out of range");
  };
  auto unit = [](double x) { return std::isfinite(x) && x >= 0.0 && x <= 1.0; };
  if (!unit(restitution)) bad("restitution (must be in [0, 1])");
  if (!unit(min_restitution)) bad("min_restitution (must be in [0, 1])");
  if (!unit(tangential_restitution)) bad("tangential_restitution (must be in [0, 1])");
  if (!(std::isfinite(restitution_slope) && restitution_slope >= 0)) bad("restitution_slope (must be >= 0)");
  if (!(std::isfinite(friction) && friction >= 0)) bad("friction (must be >= 0)");
}


const char* to_string(ContactRegime regime) {
  switch (regime) {
    case ContactRegime::kSeparating: return "separating";
    case ContactRegime::kSliding: return "sliding";
    case ContactRegime::kRolling: return "rolling";
  }
  return "unknown";
}

std::optional<ContactResponse> resolve_contact(const BallProperties& ball, const ContactMaterial& material,
                                               const Eigen::Vector3d& velocity, const Eigen::Vector3d& spin,
                                               const Eigen::Vector3d& normal,
                                               const Eigen::Vector3d& surface_velocity) {
  if (!velocity.allFinite() || !spin.allFinite() || !normal.allFinite() || !surface_velocity.allFinite()) {
    return std::nullopt;
  }
  const double nn = normal.norm();
  if (!(nn > 1e-12)) return std::nullopt;
  const Eigen::Vector3d n = normal / nn;

  ContactResponse out;
  out.velocity = velocity;
  out.spin = spin;
  const Eigen::Vector3d u = velocity - surface_velocity;
  const double un = u.dot(n);
  if (un >= 0.0) return out;  // separating or grazing: no impact

  const double m = ball.mass;
  const double r = ball.radius;
  const double k = ball.inertia_factor;
  const double inertia = k * m * r * r;
  const double e = material.restitution_at(-un);
  out.normal_speed_in = -un;
  out.restitution = e;
  out.normal_impulse = m * (1.0 + e) * (-un);

  // Normal part.
  Eigen::Vector3d v_after = velocity + (1.0 + e) * (-un) * n;

  // Tangential part: slip of the contact point at -r n.
  const Eigen::Vector3d lever = -r * n;
  const Eigen::Vector3d slip = u + spin.cross(lever);
  const Eigen::Vector3d slip_t = slip - slip.dot(n) * n;
  const double slip_t_norm = slip_t.norm();
  Eigen::Vector3d impulse = Eigen::Vector3d::Zero();
  if (slip_t_norm > 1e-12) {
    const Eigen::Vector3d grip = -(1.0 + material.tangential_restitution) * k / (1.0 + k) * m * slip_t;
    const double limit = material.friction * out.normal_impulse;
    if (grip.norm() <= limit) {
      impulse = grip;
      out.regime = ContactRegime::kRolling;
    } else {
      impulse = -limit * slip_t / slip_t_norm;
      out.regime = ContactRegime::kSliding;
    }
  } else {
    out.regime = ContactRegime::kRolling;  // already rolling: no tangential impulse needed
  }
  out.tangential_impulse = impulse;
  out.velocity = v_after + impulse / m;
  out.spin = spin + lever.cross(impulse) / inertia;
  return out;
}

}  // namespace topspin::domain
