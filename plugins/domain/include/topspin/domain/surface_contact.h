// Impulsive contact of a hollow ball with a surface: restitution plus Coulomb friction with the
// switch between sliding and rolling (gripping) during the contact.
//
// What it is: the one rigid-body impact model of topspin. The simulated world resolves every
// contact with it (table, racket rubber, net cord and mesh); the stroke model's racket rebound
// (racket_rebound.h) and the predictor's friction bounce (friction_bounce.h) are this model with
// their surfaces' defaults. It is not the estimators' linear bounce matrix (eq. 3.8): the outcome
// depends on whether the contact point keeps sliding during the whole impact or comes to rest
// (rolls) before the ball leaves, which makes the map from incoming to outgoing state
// piecewise and nonlinear.
//
// Consumes: ball velocity v and spin w, the surface's outward unit normal n (pointing toward the
// ball), the velocity of the surface material at the contact point (zero for the table; the
// racket's point velocity for the racket), the ball's properties and the contact material.
// Produces: velocity and spin after the impact, which regime occurred, and the impulses.
//
// Model (impulse form; Garwin, Am. J. Phys. 37 (1969) 88; R. Cross, "Grip-slip behavior of a
// bouncing ball", Am. J. Phys. 70 (2002) 1093; applied to table tennis by A. Nakashima et al.,
// "Modeling of rebound phenomenon of a rigid ball with friction and elastic effects",
// ACC 2010): with the relative velocity u = v - v_surface, the normal part u_n = u.n < 0,
//   normal:      u_n' = -e(|u_n|) u_n,  normal impulse P = m (1 + e) |u_n|;
//   contact point slip s = u + w x (-r n), tangential part s_t = s - (s.n) n;
//   an impulse J (tangential) changes v by J/m and w by (-r n) x J / I, and the slip by
//   J (1 + 1/k) / m (k = I / (m r^2)). Bringing the slip to -e_t s_t (rolling for e_t = 0,
//   Cross's grip with tangential elastic rebound for e_t > 0) needs
//   J_grip = -(1 + e_t) k / (1 + k) m s_t.
//   If |J_grip| <= mu P the ball grips (kRolling); otherwise it slides throughout and
//   J = -mu P s_t / |s_t| (kSliding).
// The restitution falls with the impact speed: e = clamp(e0 - slope |u_n|, e_min, 1).
//
// Parameters that matter: mu decides how much spin the ball picks up or loses; e_t (> 0 only
// for elastic rubbers) sets the spin reversal at grip; e0 and slope set the outgoing normal speed.
// Bad input: a non-finite vector or normal is rejected (std::nullopt), a contact that is not
// approaching (u_n >= 0) leaves the state unchanged (regime kSeparating).
#pragma once

#include <optional>

#include <Eigen/Core>
#include <Eigen/Geometry>


namespace topspin::domain {

// The ball as a rigid body.
struct BallProperties {
  // Mass [kg]. Default 2.7 g (ITTF 40+ ball).
  double mass = 0.0027;
  // Radius [m]. Default 0.02 (40 mm ball).
  double radius = 0.020;
  // Moment of inertia factor k in I = k m r^2 [-]. Default 2/3, a thin spherical shell.
  double inertia_factor = 2.0 / 3.0;

  double inertia() const { return inertia_factor * mass * radius * radius; }
  double area() const;    // cross-section pi r^2 [m^2]
  double volume() const;  // 4/3 pi r^3 [m^3]
};

struct ContactMaterial {
  // Normal coefficient of restitution at vanishing impact speed [-]. Default 0.93.
  double restitution = 0.93;
  // Decrease of the restitution per m/s of normal impact speed [s/m]. Default 0.
  double restitution_slope = 0.0;
  // Lower bound of the restitution [-]. Default 0.
  double min_restitution = 0.0;
  // Coulomb friction coefficient between ball and surface [-]. Default 0.25.
  double friction = 0.25;
  // Tangential coefficient of restitution at grip [-]: 0 = the ball rolls off, > 0 = the
  // contact point's slip reverses (elastic tangential rebound of rubbers). Default 0.
  double tangential_restitution = 0.0;

  // e(|u_n|) for a normal impact speed [m/s].
  double restitution_at(double normal_speed) const;
  // Throws std::invalid_argument naming the field if a value is non-finite or out of range
  // (e0, e_min, e_t in [0, 1]; slope, mu >= 0).
  void validate(const char* what) const;
};


enum class ContactRegime {
  kSeparating,  // not approaching: nothing changed
  kSliding,     // the contact point slid during the whole impact (|J| = mu P)
  kRolling,     // the slip came to rest (or reversed by e_t) before the ball left
};

const char* to_string(ContactRegime regime);

struct ContactResponse {
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();  // m/s, after the impact
  Eigen::Vector3d spin = Eigen::Vector3d::Zero();      // rad/s, after the impact
  ContactRegime regime = ContactRegime::kSeparating;
  double normal_speed_in = 0.0;         // m/s, |u_n| before
  double restitution = 0.0;             // e used
  double normal_impulse = 0.0;          // N s
  Eigen::Vector3d tangential_impulse = Eigen::Vector3d::Zero();  // N s, J (in the contact plane)
};

// Resolve one impact. `normal` need not be normalised (it is normalised here); returns
// std::nullopt if any input is non-finite or the normal has zero length.
std::optional<ContactResponse> resolve_contact(const BallProperties& ball, const ContactMaterial& material,
                                               const Eigen::Vector3d& velocity, const Eigen::Vector3d& spin,
                                               const Eigen::Vector3d& normal,
                                               const Eigen::Vector3d& surface_velocity = Eigen::Vector3d::Zero());

}  // namespace topspin::domain
