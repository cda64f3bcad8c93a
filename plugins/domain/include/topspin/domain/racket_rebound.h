// Racket rebound: the ball's velocity and spin just after an impact on a moving racket face,
// as the robot's stroke model sees it (restitution + Coulomb friction with grip and tangential
// elastic rebound of the rubber).
//
// Consumes: the ball state at the contact instant, the outward unit normal of the struck face
//           (pointing toward the ball) and the racket's velocity (translation only: the racket's
//           rotation during the contact is neglected), RacketReboundOptions.
// Produces: the ball state just after the impact (same t and position) and whether the ball
//           slid during the whole impact.
//
// Model: the impact model of surface_contact.h with the rubber's defaults (per unit ball mass; R. Garwin, Am. J. Phys. 37 (1969) 88; R. Cross, "Grip-slip behavior
// of a bouncing ball", Am. J. Phys. 70 (2002) 1093; A. Nakashima et al., ACC 2010). With the
// relative velocity u = v - v_racket and u_n = u.n < 0 (approaching):
//   normal      e = clamp(e0 - slope |u_n|, e_min, 1), impulse p = (1 + e) |u_n| along n;
//   slip        s = u + w x (-r n), tangential part s_t = s - (s.n) n;
//   grip        j = -(1 + e_t) k / (1 + k) s_t  (k = I / (m r^2)) if |j| <= mu p, else the ball
//               slides: j = -mu p s_t / |s_t|;
//   after       v' = v + p n + j,  w' = w + (-r n) x j / (k r^2).
// A high-friction inverted rubber grips in practically every stroke, so the outgoing direction
// depends strongly on the incoming spin (dissertation ch. 4.6). The defaults describe such a
// rubber (mu 0.9, e_t 0.25, e = 0.88 - 0.012 |u_n| bounded below by 0.6): values of the order
// Rinaldi et al. (Appl. Sci. 9 (2019) 158) measured for ball-on-rubber restitution; calibrate
// them against recorded returns of your racket.
// Bad input: a non-finite state, normal or velocity, or a zero normal, gives std::nullopt; a
// ball that does not approach the face (u_n >= 0) comes back unchanged with `impact` false.
#pragma once

#include <optional>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "topspin/domain/ball_state.h"

namespace topspin::domain {

struct RacketReboundOptions {
  // Normal restitution at vanishing impact speed e0 [-]. Default 0.88.
  double restitution = 0.88;
  // Decrease of the restitution per m/s of normal impact speed [s/m]. Default 0.012.
  double restitution_slope = 0.012;
  // Lower bound of the restitution [-]. Default 0.6.
  double min_restitution = 0.6;
  // Coulomb friction coefficient ball-rubber [-]. Default 0.9.
  double friction = 0.9;
  // Tangential restitution at grip e_t [-] (0: the ball rolls off; > 0: the rubber's elastic
  // rebound reverses the contact point's slip). Default 0.25.
  double tangential_restitution = 0.25;
  // Moment of inertia factor k = I / (m r^2) [-]. Default 2/3 (thin spherical shell).
  double inertia_factor = 2.0 / 3.0;
  // Ball radius [m]. Default 0.02.
  double radius = 0.02;
  // Throws std::invalid_argument naming the field for a non-finite or out-of-range value
  // (e0 and e_min in [0, 1], e_min <= e0, slope >= 0, mu >= 0, e_t in [0, 1], k > 0, r > 0).
  void validate() const;
};

struct RacketRebound {
  BallState after;       // same t and position as the state before
  bool impact = false;   // false: the ball did not approach the face (state unchanged)
  bool sliding = false;  // slid during the whole impact (else gripped)
};

std::optional<RacketRebound> racket_rebound(const BallState& before, const Eigen::Vector3d& face_normal,
                                            const Eigen::Vector3d& racket_velocity,
                                            const RacketReboundOptions& options = {});

}  // namespace topspin::domain
