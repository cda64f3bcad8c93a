// The ball flight model of eq. 3.1 (topspin/domain/ball_flight_model.h, BallPhysicsOptions) as
// the shared parameter group `ball`, declared once for every node that models a ball's flight
// (the estimators, the predictor, the spin sources, the stroke policies):
//   ball.{mass, gravity, drag_coefficient, air_density, lift_coefficient, radius, k_d, k_m}
// k_d / k_m = 0: derived from the coefficients (eqs. 3.2-3.3); > 0: a calibrated value, which
// replaces the derived one. The spin source and every consumer of its spin must use the same k_m
// (the Magnus fit measures k_m w), so a graph sets the model once for all of its nodes:
//   settings: {ball: {k_d: 0.131837, k_m: 0.00259503, gravity: 9.56353}}
// and a node that deliberately models another ball overrides it with its own params:
//   nodes: {est: {type: estimation/Ekf, params: {ball.k_m: 0.0036}}}
// The world's true physics (sim/BallWorld) is not this model and has its own parameters.
//   add_ball_physics_params(spec)     declares the group
//   ball_physics_from_params(params)  reads it back
#pragma once

#include <topspin/node.h>
#include <topspin/param_struct.h>

#include "topspin/domain/ball_flight_model.h"

namespace topspin::domain_params {

struct BallPhysicsParams {
  using Options = domain::BallPhysicsOptions;
  template <class Self, class V>
  static void params(Self& o, V& v) {
    v("mass", o.mass).unit("kg").range(1e-4, 0.1).doc("Ball mass m (eq. 3.2-3.3). Default 2.7 g.");
    v("gravity", o.gravity).unit("m/s^2").range(0, 20).doc("Gravitational acceleration g along -z.");
    v("drag_coefficient", o.drag_coefficient).range(0, 2).doc("Drag coefficient C_D (eq. 3.2).");
    v("air_density", o.air_density).unit("kg/m^3").range(0.5, 2).doc("Air density rho_a.");
    v("lift_coefficient", o.lift_coefficient).range(0, 2).doc("Magnus (lift) coefficient C_M (eq. 3.3).");
    v("radius", o.radius).unit("m").range(0.005, 0.05).doc("Ball radius r; also the ball-centre height above the table at contact.");
    v("k_d", o.k_d_override)
        .unset_value(0)
        .unit("1/m")
        .range(0, 10)
        .doc("Drag factor k_D of eq. 3.1; 0 = derived from C_D, rho_a, r, m (0.1201 with the defaults).");
    v("k_m", o.k_m_override)
        .unset_value(0)
        .range(0, 1)
        .doc("Magnus factor k_M of eq. 3.1; 0 = derived from C_M, rho_a, r, m (3.602e-3 with the defaults). A "
             "calibrated value goes here; spin source and predictor must use the same k_M.");
  }
};

inline constexpr const char* kBallGroup = "ball";

inline void add_ball_physics_params(NodeSpec& spec) { add_param_group<BallPhysicsParams>(spec, kBallGroup); }

inline domain::BallPhysicsOptions ball_physics_from_params(const Params& p) {
  return param_group_as<BallPhysicsParams>(p, kBallGroup);
}

}  // namespace topspin::domain_params
