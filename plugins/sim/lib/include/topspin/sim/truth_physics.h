// TruthPhysics: the simulated world's own ball flight physics (ground truth).
//
// What it is: the equations of motion of a spinning table tennis ball in still air, integrated
// with a fine fixed-step classical Runge-Kutta 4 (default 0.1 ms). It is deliberately NOT the
// estimators' model (dissertation eq. 3.1: constant C_D = 0.4, constant C_M = 0.6, rho = 1.29,
// constant spin), so no estimator is ever tested against its own equations.
//
// Consumes: a domain::BallState (t, position, velocity, spin) in the table frame, SI units.
// Produces: its time derivative and the state after a step (position, velocity AND spin change).
//
// Model (per unit mass, v = velocity, w = spin, S = r |w_perp| / |v| the spin parameter,
// w_perp the part of w perpendicular to v, q = rho |v|^2 A / 2, A = pi r^2):
//   dv/dt = -(q/m) C_D(Re, S) v/|v|                      drag
//           + (q/m) C_L(S) (w_perp x v/|v|) / |w_perp|    lift (Magnus), perpendicular to v and w
//           - g (1 - rho V / m) z                          gravity minus buoyancy, V = 4/3 pi r^3
//   dw/dt = -C_tau rho A |v| w / (2 k m)                   spin decay by the air torque
//                                                          tau = C_tau (rho A / 2) r^2 |v| w,
//                                                          I = k m r^2
// Sources:
//  - Drag of a smooth sphere against Reynolds number Re = |v| 2r / nu: the correlation of
//    F. A. Morrison, "An Introduction to Fluid Mechanics" (Cambridge, 2013), data fit valid to
//    Re = 1e6 (C_D ~ 0.42 at 1 m/s, ~ 0.40 at 10 m/s for a 40 mm ball). A spinning ball has a
//    higher drag (flight measurements of spinning table tennis balls, e.g. "Lift crisis of a
//    spinning table tennis ball", C_D and C_L against Re and S; Stepanek's tennis fits): we add
//    drag_spin_slope * min(S, 1). The slope is our assumption, not a fitted value.
//  - Lift: the saturating form C_L = 1 / (a + b / S) of A. Stepanek, "The aerodynamics of tennis
//    balls - the topspin lob", Am. J. Phys. 56 (1988) 138, with his coefficients a = 2.022,
//    b = 0.981 (C_L ~ 0.19 at S = 0.3, tending to 1/a ~ 0.49 for S -> infinity). A linear form
//    C_L = slope * S is available for comparisons.
//  - Spin decay: no table-tennis measurement at hand; the default C_tau = 0.02 makes a ball
//    at 6 m/s lose about 5 %/s of its spin, the few-percent-per-second order reported for golf
//    balls in flight. Set it to 0 for constant spin.
//  - Air: 20 degC, 101.325 kPa (rho = 1.204 kg/m^3, nu = 1.516e-5 m^2/s), not the
//    dissertation's 0 degC density of 1.29.
//
// Parameters that matter: the lift model (curvature of spinning balls), C_D (speed loss),
// the step (0.1 ms keeps the RK4 error far below a micrometre per flight).
// Bad input: non-finite states are the caller's business (World and the launchers reject them);
// a ball at rest (|v| < 1e-9 m/s) gets gravity and buoyancy only, never a division by zero.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "topspin/domain/ball_state.h"
#include "topspin/domain/surface_contact.h"

namespace topspin::sim {

using domain::BallState;

// The ball itself (mass, radius, inertia): the domain's rigid-body description.
using domain::BallProperties;

// Still air and gravity.
struct AirProperties {
  // Density [kg/m^3]. Default 1.204 (20 degC, sea level).
  double density = 1.204;
  // Kinematic viscosity nu [m^2/s]. Default 1.516e-5 (20 degC).
  double kinematic_viscosity = 1.516e-5;
  // Gravitational acceleration [m/s^2], toward -z. Default 9.81.
  double gravity = 9.81;
  // Include buoyancy (rho V g, about 1.5 % of the weight of a 2.7 g ball). Default true.
  bool buoyancy = true;
};

enum class DragModel {
  kConstant,        // C_D = drag_coefficient (+ spin term)
  kSphereReynolds,  // C_D = Morrison (2013) smooth-sphere correlation of Re (+ spin term)
};

enum class LiftModel {
  kSaturating,  // C_L = 1 / (lift_a + lift_b / S)   (Stepanek 1988)
  kLinear,      // C_L = lift_linear_slope * S
};

struct AerodynamicsOptions {
  // How C_D depends on the flow. Default: Reynolds-number dependent smooth sphere.
  DragModel drag_model = DragModel::kSphereReynolds;
  // C_D of the kConstant model [-]. Default 0.45.
  double drag_coefficient = 0.45;
  // Extra drag of a spinning ball per unit spin parameter, C_D += slope * min(S, 1) [-].
  // Default 0.15 (assumption; spinning balls have measurably higher drag).
  double drag_spin_slope = 0.15;
  // Lift model. Default saturating (Stepanek 1988).
  LiftModel lift_model = LiftModel::kSaturating;
  // Coefficients of C_L = 1 / (a + b / S) [-]. Defaults a = 2.022, b = 0.981 (Stepanek 1988).
  double lift_a = 2.022;
  double lift_b = 0.981;
  // Slope of the kLinear model C_L = slope * S [-]. Default 0.6.
  double lift_linear_slope = 0.6;
  // Spin-decay (air torque) coefficient C_tau [-]. Default 0.02; 0 keeps the spin constant.
  double spin_decay_coefficient = 0.02;
};

struct TruthPhysicsOptions {
  BallProperties ball;
  AirProperties air;
  AerodynamicsOptions aero;
};

// Derivative of the state: d/dt (position, velocity, spin).
struct StateDerivative {
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();      // dp/dt [m/s]
  Eigen::Vector3d acceleration = Eigen::Vector3d::Zero();  // dv/dt [m/s^2]
  Eigen::Vector3d spin_rate = Eigen::Vector3d::Zero();     // dw/dt [rad/s^2]
};

class TruthPhysics {
 public:
  // Throws std::invalid_argument if an option is non-finite or out of its physical range
  // (mass, radius, inertia factor, density, viscosity <= 0; negative coefficients).
  explicit TruthPhysics(const TruthPhysicsOptions& options = {});

  const TruthPhysicsOptions& options() const { return options_; }

  // Drag coefficient C_D at speed |v| [m/s] and spin parameter S [-]. The correlation is
  // evaluated directly (a table would save a quarter of a step's time but its kinks break the
  // RK4 convergence order).
  double drag_coefficient(double speed, double spin_parameter) const;
  // The Morrison (2013) correlation evaluated directly (for tests).
  static double sphere_drag_coefficient(double reynolds);
  // Lift coefficient C_L at spin parameter S [-] (0 for S <= 0).
  double lift_coefficient(double spin_parameter) const;

  // d/dt of (p, v, w) at velocity v and spin w (the position does not enter).
  StateDerivative derivative(const Eigen::Vector3d& velocity, const Eigen::Vector3d& spin) const;

  // One classical RK4 step of length dt [s] (dt may be any finite value, also negative);
  // advances state.t by dt.
  BallState rk4_step(const BallState& state, double dt) const;

 private:
  TruthPhysicsOptions options_;
  // Precomputed constants.
  double area_ = 0.0;
  double half_rho_area_over_m_ = 0.0;  // rho A / (2 m)
  double effective_gravity_ = 0.0;     // g (1 - rho V / m)
  double spin_decay_rate_ = 0.0;       // C_tau rho A / (2 k m)  [1/m]
  double re_per_speed_ = 0.0;          // 2 r / nu  [s/m]
};

}  // namespace topspin::sim
