// FrictionBounce: a table bounce with restitution and Coulomb friction, sliding or rolling
// (gripping) during the impact — the physical model that the linear bounce matrix of eq. 3.8
// linearises (A. Nakashima et al., "Modeling of rebound phenomenon of a rigid ball with
// friction and elastic effects", ACC 2010; R. Garwin, Am. J. Phys. 37 (1969) 88; R. Cross,
// "Grip-slip behavior of a bouncing ball", Am. J. Phys. 70 (2002) 1093). Our own code from the
// equations of those papers.
//
// Why: the recorded MPI launcher bounces (tests/ball/bounce_real_data_test.cpp) do not follow
// one linear row: balls without spin keep vx+/vx- = 0.53 (a sliding contact, mu ~ 0.26) while
// topspin balls keep ~1.05 (they roll off). One friction coefficient describes both; a linear
// row cannot. estimation/Predictor uses this model with `bounce_model: friction`.
//
// Consumes: the ball state at the contact instant (velocity v, spin w; table normal +z, table
//           at rest), FrictionBounceOptions.
// Produces: velocity and spin just after the contact, and whether the ball slid throughout.
// Model: the impact model of surface_contact.h on a table at rest (normal +z), with no lower
//   bound on the restitution and no tangential rebound (e_t = 0: the ball rolls off when it
//   grips): e = clamp(e0 - slope |vz|, 0, 1), normal impulse p = (1 + e)|vz| per unit mass,
//   contact-point slip s = (vx - r wy, vy + r wx); the impulse that stops the slip is
//   j = -k/(1 + k) s with k = I/(m r^2); if |j| > mu p the ball slides and j = -mu p s/|s|.
// Parameters that matter: mu (how much spin a ball picks up or loses and when it rolls), e0.
#pragma once

#include <Eigen/Core>

#include "topspin/domain/ball_state.h"

namespace topspin::domain {

struct FrictionBounceOptions {
  // Coulomb friction coefficient ball-table [-]. Default 0.25 (Nakashima et al. 2010; the MPI
  // launcher bounces give 0.26).
  double friction = 0.25;
  // Normal restitution at vanishing impact speed e0 [-]. Default 0.93 (Nakashima et al. 2010).
  double restitution = 0.93;
  // Decrease of the restitution per m/s of normal impact speed [s/m]. Default 0.
  double restitution_slope = 0.0;
  // Moment of inertia factor k = I/(m r^2) [-]. Default 2/3 (thin spherical shell).
  double inertia_factor = 2.0 / 3.0;
  // Ball radius [m]. Default 0.02.
  double radius = 0.02;
  // Throws std::invalid_argument if a value is non-finite or out of range (mu >= 0,
  // e0 in [0, 1.2], slope >= 0, k > 0, r > 0).
  void validate() const;
};

struct FrictionBounceResult {
  BallState after;  // same t and position as `before`
  bool sliding = false;     // slid during the whole impact (else rolled off)
};

FrictionBounceResult friction_bounce(const BallState& before, const FrictionBounceOptions& options = {});

}  // namespace topspin::domain
