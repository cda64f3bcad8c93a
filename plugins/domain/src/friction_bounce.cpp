#include "topspin/domain/friction_bounce.h"

#include "topspin/domain/surface_contact.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace topspin::domain {

void FrictionBounceOptions::validate() const {
  auto ok = [](double v, double lo, double hi) { return std::isfinite(v) && v >= lo && v <= hi; };
  if (!ok(friction, 0, 10)) throw std::invalid_argument("FrictionBounceOptions: friction must be in [0, 10]");
  if (!ok(restitution, 0, 1.2)) throw std::invalid_argument("FrictionBounceOptions: restitution must be in [0, 1.2]");
  if (!ok(restitution_slope, 0, 10)) throw std::invalid_argument("FrictionBounceOptions: restitution_slope must be in [0, 10]");
  if (!(std::isfinite(inertia_factor) && inertia_factor > 0 && inertia_factor <= 1))
    throw std::invalid_argument("FrictionBounceOptions: inertia_factor must be in (0, 1]");
  if (!(std::isfinite(radius) && radius > 0 && radius < 1)) throw std::invalid_argument("FrictionBounceOptions: radius must be in (0, 1) m");
}

FrictionBounceResult friction_bounce(const BallState& before, const FrictionBounceOptions& o) {
  FrictionBounceResult res;
  res.after = before;
  ContactMaterial table;
  table.restitution = o.restitution;
  table.restitution_slope = o.restitution_slope;
  table.min_restitution = 0.0;
  table.friction = o.friction;
  table.tangential_restitution = 0.0;
  // Per unit mass: the impulses are the velocity changes.
  const BallProperties ball{1.0, o.radius, o.inertia_factor};
  const auto contact = resolve_contact(ball, table, before.velocity, before.spin, Eigen::Vector3d::UnitZ());
  if (!contact || contact->regime == ContactRegime::kSeparating) return res;  // not approaching the table
  // The impact (restitution, regime, tangential impulse) is the contact model's; it is applied
  // in the table's own axes, where the normal speed after the impact is e |vz| and the impulse
  // turns the spin about x and y only.
  const Eigen::Vector3d& v = before.velocity;
  const Eigen::Vector3d& w = before.spin;
  const Eigen::Vector3d& j = contact->tangential_impulse;
  const double k = o.inertia_factor, r = o.radius;
  res.after.velocity = Eigen::Vector3d(v.x() + j.x(), v.y() + j.y(), contact->restitution * contact->normal_speed_in);
  res.after.spin = Eigen::Vector3d(w.x() + j.y() / (k * r), w.y() - j.x() / (k * r), w.z());
  res.sliding = contact->regime == ContactRegime::kSliding;
  return res;
}

}  // namespace topspin::domain
