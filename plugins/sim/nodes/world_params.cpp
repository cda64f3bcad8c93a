// The simulated world's physics parameters (see world_params.h).
#include "world_params.h"

#include <cmath>
#include <stdexcept>
#include <topspin/domain_params/table_params.h>

namespace topspin::sim::nodes {

namespace {

void add_material(NodeSpec& spec, const std::string& prefix, const std::string& what, const ContactMaterial& d) {
  spec.param(ParamSpec::real(prefix + "_restitution", d.restitution)
                 .range(0, 1)
                 .doc("Normal coefficient of restitution of ball on " + what + " at vanishing impact speed."));
  spec.param(ParamSpec::real(prefix + "_restitution_slope", d.restitution_slope)
                 .unit("s/m")
                 .range(0, 1)
                 .doc("Decrease of that restitution per m/s of normal impact speed."));
  spec.param(ParamSpec::real(prefix + "_min_restitution", d.min_restitution)
                 .range(0, 1)
                 .doc("Lower bound of the speed-dependent restitution on " + what + "."));
  spec.param(ParamSpec::real(prefix + "_friction", d.friction)
                 .range(0, 5)
                 .doc("Coulomb friction coefficient between ball and " + what + " (sliding vs rolling, contact.h)."));
  spec.param(ParamSpec::real(prefix + "_tangential_restitution", d.tangential_restitution)
                 .range(0, 1)
                 .doc("Tangential restitution at grip on " + what + ": 0 the ball rolls off, > 0 the slip reverses."));
}

ContactMaterial material_from(const Params& p, const std::string& prefix) {
  ContactMaterial m;
  m.restitution = p.real(prefix + "_restitution");
  m.restitution_slope = p.real(prefix + "_restitution_slope");
  m.min_restitution = p.real(prefix + "_min_restitution");
  m.friction = p.real(prefix + "_friction");
  m.tangential_restitution = p.real(prefix + "_tangential_restitution");
  return m;
}

}  // namespace

void add_world_physics_params(NodeSpec& spec) {
  const WorldOptions w;
  const TruthPhysicsOptions& ph = w.physics;
  spec.param(ParamSpec::real("step", w.step)
                 .unit("s")
                 .positive()
                 .max(0.001)
                 .doc("Integration step of the truth world (RK4). The truth period 1/truth_rate must be a whole "
                      "number of steps."));
  spec.param(ParamSpec::real("ball_mass", ph.ball.mass).unit("kg").range(0.001, 0.01).doc("Ball mass (ITTF 40+: 2.7 g)."));
  spec.param(ParamSpec::real("ball_radius", ph.ball.radius).unit("m").range(0.01, 0.05).doc("Ball radius (40 mm ball)."));
  spec.param(ParamSpec::real("ball_inertia_factor", ph.ball.inertia_factor)
                 .range(0.1, 1)
                 .doc("k in I = k m r^2; 2/3 is a thin spherical shell."));
  spec.param(ParamSpec::real("air_density", ph.air.density).unit("kg/m^3").range(0.5, 2).doc("Air density (20 degC, sea level)."));
  spec.param(ParamSpec::real("air_kinematic_viscosity", ph.air.kinematic_viscosity)
                 .unit("m^2/s")
                 .range(1e-6, 1e-4)
                 .doc("Kinematic viscosity of air, for the Reynolds number of the drag model."));
  spec.param(ParamSpec::real("gravity", ph.air.gravity).unit("m/s^2").range(0, 20).doc("Gravitational acceleration (toward -z)."));
  spec.param(ParamSpec::boolean("buoyancy", ph.air.buoyancy).doc("Include the buoyancy of the ball (about 1.5 % of its weight)."));
  spec.param(ParamSpec::choice("drag_model", "sphere_reynolds", {"sphere_reynolds", "constant"})
                 .doc("C_D from the smooth-sphere correlation of Re (Morrison 2013), or the constant drag_coefficient; "
                      "both plus drag_spin_slope * min(S, 1)."));
  spec.param(ParamSpec::real("drag_coefficient", ph.aero.drag_coefficient).range(0, 2).doc("C_D of the constant drag model."));
  spec.param(ParamSpec::real("drag_spin_slope", ph.aero.drag_spin_slope)
                 .range(0, 2)
                 .doc("Extra drag of a spinning ball per unit spin parameter S (assumption)."));
  spec.param(ParamSpec::choice("lift_model", "saturating", {"saturating", "linear"})
                 .doc("Magnus lift C_L = 1 / (lift_a + lift_b / S) (Stepanek 1988) or C_L = lift_linear_slope * S."));
  spec.param(ParamSpec::real("lift_a", ph.aero.lift_a).range(0, 100).doc("a of the saturating lift model (Stepanek 1988: 2.022)."));
  spec.param(ParamSpec::real("lift_b", ph.aero.lift_b).range(0, 100).doc("b of the saturating lift model (Stepanek 1988: 0.981)."));
  spec.param(ParamSpec::real("lift_linear_slope", ph.aero.lift_linear_slope).range(0, 5).doc("Slope of the linear lift model."));
  spec.param(ParamSpec::real("spin_decay_coefficient", ph.aero.spin_decay_coefficient)
                 .range(0, 1)
                 .doc("Air-torque coefficient C_tau of the spin decay; 0 keeps the spin constant."));
  const SceneOptions& sc = w.scene;
  add_material(spec, "table", "the table", sc.table_material);
  spec.param(ParamSpec::real("rest_normal_speed", sc.rest_normal_speed)
                 .unit("m/s")
                 .range(0, 2)
                 .doc("A table bounce slower than this (normal speed) ends the ball's life: it rolls."));
  add_material(spec, "rubber", "the racket's rubber (both faces)", w.racket_materials.red);
  spec.param(ParamSpec::real("racket_radius", w.racket_geometry.radius).unit("m").range(0.03, 0.2).doc("Radius of the racket disc."));
  spec.param(ParamSpec::real("racket_thickness", w.racket_geometry.thickness)
                 .unit("m")
                 .range(0, 0.05)
                 .doc("Thickness of blade plus rubbers."));
  spec.param(ParamSpec::real("racket_max_speed", w.racket_track.max_speed)
                 .unit("m/s")
                 .range(0.1, 100)
                 .doc("Racket states moving faster than this are refused (counted, never used)."));
  spec.param(ParamSpec::real("racket_max_angular_speed", w.racket_track.max_angular_speed)
                 .unit("rad/s")
                 .range(0.1, 1000)
                 .doc("Racket states turning faster than this are refused."));
  spec.param(ParamSpec::real("racket_max_extrapolation", w.racket_track.max_extrapolation)
                 .unit("s")
                 .range(0, 1)
                 .doc("Past the newest racket state its pose is extrapolated with its velocity this long, then held."));
  spec.param(ParamSpec::real("next_ball_delay", w.next_ball_delay)
                 .unit("s")
                 .range(0, 60)
                 .doc("Pause between a dead ball and the earliest next launch."));
  spec.param(ParamSpec::real("max_ball_time", w.max_ball_time)
                 .unit("s")
                 .positive()
                 .max(600)
                 .doc("A ball flying longer than this since its last launch or hit is dead (timeout)."));
  spec.param(ParamSpec::real("opponent_hit_x", w.opponent_hit_x)
                 .unit("m")
                 .range(1.5, 6)
                 .doc("The human opponent strikes the robot's return where it passes this x after its bounce ..."));
  spec.param(ParamSpec::real("opponent_hit_height", w.opponent_hit_height)
                 .unit("m")
                 .range(-0.7, 2)
                 .doc("... or where, falling after the bounce, it drops below this height."));
  spec.param(ParamSpec::real("max_launch_speed", w.max_launch_speed)
                 .unit("m/s")
                 .range(1, 100)
                 .doc("Launches faster than this are refused."));
  spec.param(ParamSpec::real("max_launch_spin", w.max_launch_spin)
                 .unit("rad/s")
                 .range(0, 5000)
                 .doc("Launches spinning faster than this are refused."));
  // The simulated world puts the surface at z = 0: a dataset in another frame is moved at its source.
  domain_params::add_table_params(spec, /*surface_z_supported=*/false);
}

WorldOptions world_options_from_params(const Params& p) {
  WorldOptions w;
  w.step = p.real("step");
  auto& ph = w.physics;
  ph.ball.mass = p.real("ball_mass");
  ph.ball.radius = p.real("ball_radius");
  ph.ball.inertia_factor = p.real("ball_inertia_factor");
  ph.air.density = p.real("air_density");
  ph.air.kinematic_viscosity = p.real("air_kinematic_viscosity");
  ph.air.gravity = p.real("gravity");
  ph.air.buoyancy = p.boolean("buoyancy");
  ph.aero.drag_model = p.text("drag_model") == "constant" ? DragModel::kConstant : DragModel::kSphereReynolds;
  ph.aero.drag_coefficient = p.real("drag_coefficient");
  ph.aero.drag_spin_slope = p.real("drag_spin_slope");
  ph.aero.lift_model = p.text("lift_model") == "linear" ? LiftModel::kLinear : LiftModel::kSaturating;
  ph.aero.lift_a = p.real("lift_a");
  ph.aero.lift_b = p.real("lift_b");
  ph.aero.lift_linear_slope = p.real("lift_linear_slope");
  ph.aero.spin_decay_coefficient = p.real("spin_decay_coefficient");
  if (ph.aero.lift_model == LiftModel::kSaturating && !(ph.aero.lift_a > 0 || ph.aero.lift_b > 0)) {
    throw std::invalid_argument("parameters 'lift_a' and 'lift_b' must not both be 0 (C_L = 1 / (a + b / S))");
  }
  w.scene.table = domain_params::table_from_params(p);
  w.scene.table_material = material_from(p, "table");
  w.scene.rest_normal_speed = p.real("rest_normal_speed");
  w.racket_materials.red = material_from(p, "rubber");
  w.racket_materials.black = w.racket_materials.red;
  w.racket_geometry.radius = p.real("racket_radius");
  w.racket_geometry.thickness = p.real("racket_thickness");
  w.racket_track.max_speed = p.real("racket_max_speed");
  w.racket_track.max_angular_speed = p.real("racket_max_angular_speed");
  w.racket_track.max_extrapolation = p.real("racket_max_extrapolation");
  w.next_ball_delay = p.real("next_ball_delay");
  w.max_ball_time = p.real("max_ball_time");
  w.opponent_hit_x = p.real("opponent_hit_x");
  w.opponent_hit_height = p.real("opponent_hit_height");
  w.max_launch_speed = p.real("max_launch_speed");
  w.max_launch_spin = p.real("max_launch_spin");
  return w;
}

Params params_from_json(const NodeSpec& spec, const Json& json) {
  if (!json.is_object()) throw std::invalid_argument("world parameters: expected a JSON object");
  Params out;
  for (const ParamSpec& ps : spec.params()) {
    const auto it = json.find(ps.name());
    if (it == json.end()) {
      if (!ps.default_value()) throw std::invalid_argument("world parameters: '" + ps.name() + "' missing");
      out.set(ps.name(), *ps.default_value());
      continue;
    }
    const Json& v = *it;
    ParamValue value;
    auto wrong = [&](const char* expected) {
      return std::invalid_argument("world parameters: '" + ps.name() + "' must be " + expected + ", not " + v.dump());
    };
    switch (ps.type()) {
      case ParamType::kBool:
        if (!v.is_boolean()) throw wrong("a boolean");
        value = v.get<bool>();
        break;
      case ParamType::kInt:
        if (!v.is_number_integer()) throw wrong("an integer");
        value = v.get<std::int64_t>();
        break;
      case ParamType::kReal:
        if (!v.is_number()) throw wrong("a number");
        value = v.get<double>();
        break;
      case ParamType::kText:
      case ParamType::kChoice:
      case ParamType::kPath:
        if (!v.is_string()) throw wrong("a string");
        value = v.get<std::string>();
        break;
      case ParamType::kReals: {
        if (!v.is_array()) throw wrong("a list of numbers");
        std::vector<double> xs;
        for (const Json& x : v) {
          if (!x.is_number()) throw wrong("a list of numbers");
          xs.push_back(x.get<double>());
        }
        value = std::move(xs);
        break;
      }
      case ParamType::kTexts: {
        if (!v.is_array()) throw wrong("a list of strings");
        std::vector<std::string> xs;
        for (const Json& x : v) {
          if (!x.is_string()) throw wrong("a list of strings");
          xs.push_back(x.get<std::string>());
        }
        value = std::move(xs);
        break;
      }
    }
    // Paths were checked when the world's graph was validated; a must_exist check here would
    // only repeat it.
    if (ps.type() != ParamType::kPath) {
      if (auto err = ps.check(value)) throw std::invalid_argument("world parameters: " + *err);
    }
    out.set(ps.name(), std::move(value));
  }
  return out;
}

Eigen::Vector3d vector3_param(const Params& params, std::string_view name) {
  const auto& v = params.reals(name);
  if (v.size() != 3) throw std::logic_error("parameter '" + std::string(name) + "' is not a 3-vector");
  return Eigen::Vector3d(v[0], v[1], v[2]);
}

Eigen::Vector2d vector2_param(const Params& params, std::string_view name) {
  const auto& v = params.reals(name);
  if (v.size() != 2) throw std::logic_error("parameter '" + std::string(name) + "' is not a 2-vector");
  return Eigen::Vector2d(v[0], v[1]);
}

std::vector<Eigen::Vector2d> points_param(const std::vector<double>& flat, const std::string& what) {
  if (flat.size() % 2 != 0) {
    throw std::invalid_argument(what + " must list x, y pairs (an even number of values), not " +
                                std::to_string(flat.size()) + " values");
  }
  std::vector<Eigen::Vector2d> out;
  for (std::size_t i = 0; i + 1 < flat.size(); i += 2) out.emplace_back(flat[i], flat[i + 1]);
  return out;
}

}  // namespace topspin::sim::nodes
