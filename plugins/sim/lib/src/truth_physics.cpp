#include "topspin/sim/truth_physics.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

namespace topspin::sim {

namespace {

void require(bool ok, const std::string& what) {
  if (!ok) throw std::invalid_argument("TruthPhysicsOptions: " + what);
}

bool positive(double x) { return std::isfinite(x) && x > 0; }
bool non_negative(double x) { return std::isfinite(x) && x >= 0; }

// Morrison (2013) smooth-sphere drag correlation, valid for Re < 1e6.
double morrison_drag(double re) {
  re = std::max(re, 1e-3);
  const double a = re / 5.0;
  const double term1 = 24.0 / re;
  const double term2 = 2.6 * a / (1.0 + std::pow(a, 1.52));
  const double b = re / 2.63e5;
  const double b_m8 = 1.0 / (b * b * b * b * b * b * b * b);  // b^-8
  const double term3 = 0.411 * std::pow(b, -7.94) / (1.0 + b_m8);
  const double c = re / 1e6;
  const double term4 = 0.25 * c / (1.0 + c);
  return term1 + term2 + term3 + term4;
}

}  // namespace

TruthPhysics::TruthPhysics(const TruthPhysicsOptions& options) : options_(options) {
  const auto& b = options_.ball;
  const auto& air = options_.air;
  const auto& aero = options_.aero;
  require(positive(b.mass), "ball.mass must be > 0");
  require(positive(b.radius), "ball.radius must be > 0");
  require(positive(b.inertia_factor) && b.inertia_factor <= 1.0, "ball.inertia_factor must be in (0, 1]");
  require(non_negative(air.density), "air.density must be >= 0");
  require(positive(air.kinematic_viscosity), "air.kinematic_viscosity must be > 0");
  require(non_negative(air.gravity), "air.gravity must be >= 0");
  require(non_negative(aero.drag_coefficient), "aero.drag_coefficient must be >= 0");
  require(non_negative(aero.drag_spin_slope), "aero.drag_spin_slope must be >= 0");
  require(positive(aero.lift_a) && non_negative(aero.lift_b), "aero.lift_a must be > 0, lift_b >= 0");
  require(non_negative(aero.lift_linear_slope), "aero.lift_linear_slope must be >= 0");
  require(non_negative(aero.spin_decay_coefficient), "aero.spin_decay_coefficient must be >= 0");

  area_ = b.area();
  half_rho_area_over_m_ = air.density * area_ / (2.0 * b.mass);
  const double buoyancy_fraction = air.buoyancy ? air.density * b.volume() / b.mass : 0.0;
  effective_gravity_ = air.gravity * (1.0 - buoyancy_fraction);
  spin_decay_rate_ = aero.spin_decay_coefficient * air.density * area_ / (2.0 * b.inertia_factor * b.mass);
  re_per_speed_ = 2.0 * b.radius / air.kinematic_viscosity;
}

double TruthPhysics::sphere_drag_coefficient(double reynolds) { return morrison_drag(reynolds); }

double TruthPhysics::drag_coefficient(double speed, double spin_parameter) const {
  const auto& aero = options_.aero;
  double cd = aero.drag_coefficient;
  if (aero.drag_model == DragModel::kSphereReynolds) {
    cd = morrison_drag(std::abs(speed) * re_per_speed_);
  }
  return cd + aero.drag_spin_slope * std::clamp(spin_parameter, 0.0, 1.0);
}

double TruthPhysics::lift_coefficient(double spin_parameter) const {
  if (!(spin_parameter > 0)) return 0.0;
  const auto& aero = options_.aero;
  if (aero.lift_model == LiftModel::kLinear) return aero.lift_linear_slope * spin_parameter;
  return 1.0 / (aero.lift_a + aero.lift_b / spin_parameter);
}

StateDerivative TruthPhysics::derivative(const Eigen::Vector3d& velocity, const Eigen::Vector3d& spin) const {
  StateDerivative d;
  d.velocity = velocity;
  d.acceleration = Eigen::Vector3d(0.0, 0.0, -effective_gravity_);
  const double speed = velocity.norm();
  if (speed < 1e-9) return d;  // at rest: gravity and buoyancy only, no spin decay from flow
  const Eigen::Vector3d dir = velocity / speed;
  const Eigen::Vector3d spin_perp = spin - spin.dot(dir) * dir;
  const double spin_perp_norm = spin_perp.norm();
  const double s = options_.ball.radius * spin_perp_norm / speed;
  const double q_over_m = half_rho_area_over_m_ * speed * speed;  // (rho A |v|^2 / 2) / m
  d.acceleration -= q_over_m * drag_coefficient(speed, s) * dir;
  if (spin_perp_norm > 1e-9) {
    d.acceleration += q_over_m * lift_coefficient(s) * spin_perp.cross(dir) / spin_perp_norm;
  }
  d.spin_rate = -spin_decay_rate_ * speed * spin;
  return d;
}

BallState TruthPhysics::rk4_step(const BallState& s, double dt) const {
  const StateDerivative k1 = derivative(s.velocity, s.spin);
  const Eigen::Vector3d v2 = s.velocity + 0.5 * dt * k1.acceleration;
  const Eigen::Vector3d w2 = s.spin + 0.5 * dt * k1.spin_rate;
  const StateDerivative k2 = derivative(v2, w2);
  const Eigen::Vector3d v3 = s.velocity + 0.5 * dt * k2.acceleration;
  const Eigen::Vector3d w3 = s.spin + 0.5 * dt * k2.spin_rate;
  const StateDerivative k3 = derivative(v3, w3);
  const Eigen::Vector3d v4 = s.velocity + dt * k3.acceleration;
  const Eigen::Vector3d w4 = s.spin + dt * k3.spin_rate;
  const StateDerivative k4 = derivative(v4, w4);
  BallState out;
  out.t = s.t + dt;
  out.position = s.position + dt / 6.0 * (k1.velocity + 2.0 * k2.velocity + 2.0 * k3.velocity + k4.velocity);
  out.velocity = s.velocity + dt / 6.0 * (k1.acceleration + 2.0 * k2.acceleration + 2.0 * k3.acceleration + k4.acceleration);
  out.spin = s.spin + dt / 6.0 * (k1.spin_rate + 2.0 * k2.spin_rate + 2.0 * k3.spin_rate + k4.spin_rate);
  return out;
}

}  // namespace topspin::sim
