#include "topspin/sim/scene.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace topspin::sim {

ContactMaterial net_cord_material() {
  ContactMaterial m;
  m.restitution = 0.3;
  m.restitution_slope = 0.0;
  m.min_restitution = 0.0;
  m.friction = 0.2;
  m.tangential_restitution = 0.0;
  return m;
}

ContactMaterial net_body_material() {
  ContactMaterial m;
  m.restitution = 0.05;
  m.restitution_slope = 0.0;
  m.min_restitution = 0.0;
  m.friction = 0.5;
  m.tangential_restitution = 0.0;
  return m;
}

const char* to_string(ContactKind kind) {
  switch (kind) {
    case ContactKind::kTable: return "table";
    case ContactKind::kNetCord: return "net_cord";
    case ContactKind::kNetBody: return "net_body";
    case ContactKind::kRacket: return "racket";
    case ContactKind::kFloor: return "floor";
    case ContactKind::kLeftScene: return "left_scene";
  }
  return "unknown";
}

Scene::Scene(const TruthPhysicsOptions& physics, const SceneOptions& options) : physics_(physics), options_(options) {
  options_.table_material.validate("SceneOptions.table_material");
  options_.net_cord.validate("SceneOptions.net_cord");
  options_.net_body.validate("SceneOptions.net_body");
  const auto& t = options_.table;
  const bool geometry_ok = std::isfinite(t.length) && t.length > 0 && std::isfinite(t.width) && t.width > 0 &&
                           std::isfinite(t.net_x) && std::isfinite(t.net_height) && t.net_height >= 0 &&
                           std::isfinite(t.net_overhang) && t.net_overhang >= 0 && std::isfinite(t.surface_height) &&
                           t.surface_height > 0;
  if (!geometry_ok) throw std::invalid_argument("SceneOptions.table: non-finite or non-positive dimension");
  if (!(std::isfinite(options_.rest_normal_speed) && options_.rest_normal_speed >= 0)) {
    throw std::invalid_argument("SceneOptions.rest_normal_speed must be >= 0");
  }
  if (options_.bounds.isEmpty() || !options_.bounds.min().allFinite() || !options_.bounds.max().allFinite()) {
    throw std::invalid_argument("SceneOptions.bounds must be a finite, non-empty box");
  }
  if (options_.max_contacts_per_step < 1) throw std::invalid_argument("SceneOptions.max_contacts_per_step must be >= 1");
}

double Scene::net_gap(const Eigen::Vector3d& p) const {
  const auto& t = options_.table;
  if (std::abs(p.y()) > t.half_width() + t.net_overhang) return std::numeric_limits<double>::infinity();
  const double zc = std::clamp(p.z(), 0.0, t.net_height);
  const double dx = p.x() - t.net_x;
  const double dz = p.z() - zc;
  return std::sqrt(dx * dx + dz * dz) - physics_.options().ball.radius;
}

std::optional<Scene::Candidate> Scene::first_contact(const BallState& a, const BallState& b,
                                                     const RacketSpan* racket) const {
  const double r = physics_.options().ball.radius;
  const auto& t = options_.table;
  std::optional<Candidate> best;
  auto offer = [&](ContactKind kind, double f) {
    f = std::clamp(f, 0.0, 1.0);
    if (!best || f < best->fraction) best = Candidate{kind, f};
  };
  auto at = [&](double f) { return Eigen::Vector3d(a.position + f * (b.position - a.position)); };

  // Table top.
  if (a.position.z() >= r - 1e-9 && b.position.z() < r) {
    const double f = (a.position.z() - r) / (a.position.z() - b.position.z());
    const Eigen::Vector3d p = at(std::clamp(f, 0.0, 1.0));
    if (t.on_table(p.x(), p.y())) offer(ContactKind::kTable, f);
  }
  // Net (only near its plane; a table without one has none).
  const double near = r + std::abs(b.position.x() - a.position.x()) + 1e-3;
  if (t.has_net() &&
      (std::abs(a.position.x() - t.net_x) < near + r || std::abs(b.position.x() - t.net_x) < near + r)) {
    const double g0 = net_gap(a.position);
    const double g1 = net_gap(b.position);
    if (g0 > 0 && g1 <= 0) {
      double lo = 0.0, hi = 1.0;
      for (int i = 0; i < 40; ++i) {
        const double mid = 0.5 * (lo + hi);
        if (net_gap(at(mid)) > 0) lo = mid; else hi = mid;
      }
      const Eigen::Vector3d p = at(hi);
      offer(p.z() > t.net_height ? ContactKind::kNetCord : ContactKind::kNetBody, hi);
    }
  }
  // Floor.
  const double floor_z = -t.surface_height + r;
  if (a.position.z() > floor_z && b.position.z() <= floor_z) {
    offer(ContactKind::kFloor, (a.position.z() - floor_z) / (a.position.z() - b.position.z()));
  }
  // Bounds.
  if (!options_.bounds.contains(b.position)) offer(ContactKind::kLeftScene, 1.0);
  // Racket.
  if (racket != nullptr) {
    const auto c = detect_racket_contact(physics_.options().ball, racket->geometry, racket->materials, a, b,
                                         racket->start, racket->end);
    if (c) offer(ContactKind::kRacket, c->fraction);
  }
  return best;
}

StepOutcome Scene::step(const BallState& state, double dt, const RacketSpan* racket) const {
  StepOutcome out;
  out.state = state;
  if (!state.is_finite() || !(std::isfinite(dt) && dt > 0)) {
    out.dead = true;
    return out;
  }
  const auto& ball = physics_.options().ball;
  const double r = ball.radius;
  const double t0 = state.t;
  BallState cur = state;
  double remaining = dt;

  // The racket over the remaining sub-interval [cur.t, cur.t + remaining].
  auto racket_at = [&](double t) {
    const double s = std::clamp((t - t0) / dt, 0.0, 1.0);
    return lerp(racket->start, racket->end, s);
  };

  for (int i = 0; i <= options_.max_contacts_per_step; ++i) {
    BallState cand = physics_.rk4_step(cur, remaining);
    if (!cand.is_finite()) {
      out.state = cur;
      out.dead = true;
      return out;
    }
    RacketSpan sub;
    const RacketSpan* sub_ptr = nullptr;
    if (racket != nullptr) {
      sub = *racket;
      sub.start = racket_at(cur.t);
      sub.end = racket_at(cur.t + remaining);
      sub_ptr = &sub;
    }
    const auto c = i < options_.max_contacts_per_step ? first_contact(cur, cand, sub_ptr) : std::nullopt;
    if (!c) {
      cur = cand;
      break;
    }
    const double h = c->fraction * remaining;
    BallState at = h > 0 ? physics_.rk4_step(cur, h) : cur;
    SceneContact contact;
    contact.kind = c->kind;
    contact.t = at.t;
    contact.before = at;
    contact.after = at;
    bool resolved = true;
    switch (c->kind) {
      case ContactKind::kTable: {
        const auto resp = resolve_contact(ball, options_.table_material, at.velocity, at.spin, Eigen::Vector3d::UnitZ());
        if (!resp) { resolved = false; break; }
        contact.response = *resp;
        contact.after.position.z() = std::max(at.position.z(), r);
        contact.after.velocity = resp->velocity;
        contact.after.spin = resp->spin;
        contact.ball_at_rest = resp->normal_speed_in < options_.rest_normal_speed;
        break;
      }
      case ContactKind::kNetCord:
      case ContactKind::kNetBody: {
        const auto& t = options_.table;
        const double zc = std::clamp(at.position.z(), 0.0, t.net_height);
        Eigen::Vector3d n(at.position.x() - t.net_x, 0.0, at.position.z() - zc);
        if (n.norm() < 1e-12) n = Eigen::Vector3d(at.velocity.x() > 0 ? -1.0 : 1.0, 0.0, 0.0);
        const ContactMaterial& m = c->kind == ContactKind::kNetCord ? options_.net_cord : options_.net_body;
        const auto resp = resolve_contact(ball, m, at.velocity, at.spin, n);
        if (!resp || resp->regime == ContactRegime::kSeparating) { resolved = false; break; }
        contact.response = *resp;
        contact.after.velocity = resp->velocity;
        contact.after.spin = resp->spin;
        break;
      }
      case ContactKind::kRacket: {
        const RacketState rs = racket_at(at.t);
        const double side = relate(at.position, rs).normal_distance >= 0 ? 1.0 : -1.0;
        contact.face = side > 0 ? RacketFace::kRed : RacketFace::kBlack;
        contact.racket = rs;
        const ContactMaterial& m = contact.face == RacketFace::kRed ? racket->materials.red : racket->materials.black;
        const auto resp = racket_impact(ball, m, at, rs, side * rs.normal());
        if (!resp || resp->regime == ContactRegime::kSeparating) { resolved = false; break; }
        contact.response = *resp;
        contact.after.velocity = resp->velocity;
        contact.after.spin = resp->spin;
        break;
      }
      case ContactKind::kFloor:
      case ContactKind::kLeftScene:
        out.contacts.push_back(contact);
        out.state = at;
        out.dead = true;
        return out;
    }
    if (!resolved) {
      cur = cand;
      break;
    }
    out.contacts.push_back(contact);
    if (contact.ball_at_rest) {
      out.state = contact.after;
      out.dead = true;
      return out;
    }
    cur = contact.after;
    remaining -= h;
    if (remaining <= 1e-12) break;
  }
  out.state = cur;
  return out;
}

}  // namespace topspin::sim
