#include "topspin/domain/racket_rebound.h"

#include "topspin/domain/surface_contact.h"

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
  if (!before.is_finite()) return std::nullopt;
  ContactMaterial rubber;
  rubber.restitution = o.restitution;
  rubber.restitution_slope = o.restitution_slope;
  rubber.min_restitution = o.min_restitution;
  rubber.friction = o.friction;
  rubber.tangential_restitution = o.tangential_restitution;
  // Per unit mass: the impulses are the velocity changes.
  const BallProperties ball{1.0, o.radius, o.inertia_factor};
  const auto contact = resolve_contact(ball, rubber, before.velocity, before.spin, face_normal, racket_velocity);
  if (!contact) return std::nullopt;
  RacketRebound out;
  out.after = before;
  out.after.velocity = contact->velocity;
  out.after.spin = contact->spin;
  out.impact = contact->regime != ContactRegime::kSeparating;
  out.sliding = contact->regime == ContactRegime::kSliding;
  return out;
}

}  // namespace topspin::domain
