// Parameters of the simulated world's physics, shared by the sim plugin's nodes, and of its
// launchers (the ball machine, the human opponent, the recorded states).
//
// Each options struct of the library (plugins/sim/lib) is described once here (a describer for
// topspin/param_struct.h): name, unit, range and doc of every field that is a parameter; the
// default is the struct's own default. The NodeSpec and the options are both made from that one
// description, so a parameter cannot be declared with one default and read into another field.
//
// sim/BallWorld declares them (add_world_physics_params) and builds its topspin::sim::WorldOptions
// from them (world_options_from_params). It publishes all its parameter values once, at the start
// of the run, in a "world_config" event; sim/ScriptedRacket rebuilds the same WorldOptions from
// that event (params_from_json + world_options_from_params), so the scripted racket's prediction
// and the world can never use different physics (as run_scenario() guarantees in the library).
//
// Every parameter is SI; the defaults are the library's (plugins/sim/lib, truth_physics.h,
// contact.h, racket.h, scene.h, world.h), where each value's source is given.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "topspin/node.h"
#include "topspin/param_struct.h"
#include "topspin/params.h"
#include "topspin/sim/ball_machine.h"
#include "topspin/sim/dataset_launcher.h"
#include "topspin/sim/human_opponent.h"
#include "topspin/sim/world.h"

namespace topspin::sim::nodes {

// A contact material (contact.h) under `prefix` ("table", "rubber"); `what` names the surface.
template <class V>
void contact_material_params(V& v, const std::string& prefix, const std::string& what, ContactMaterial& m) {
  v(prefix + "_restitution", m.restitution)
      .range(0, 1)
      .doc("Normal coefficient of restitution of ball on " + what + " at vanishing impact speed.");
  v(prefix + "_restitution_slope", m.restitution_slope)
      .unit("s/m")
      .range(0, 1)
      .doc("Decrease of that restitution per m/s of normal impact speed.");
  v(prefix + "_min_restitution", m.min_restitution).range(0, 1).doc("Lower bound of the speed-dependent restitution on " + what + ".");
  v(prefix + "_friction", m.friction)
      .range(0, 5)
      .doc("Coulomb friction coefficient between ball and " + what + " (sliding vs rolling, contact.h).");
  v(prefix + "_tangential_restitution", m.tangential_restitution)
      .range(0, 1)
      .doc("Tangential restitution at grip on " + what + ": 0 the ball rolls off, > 0 the slip reverses.");
}

// The world: truth physics, scene, racket and world timing (the table is the shared group
// settings.table, added by add_world_physics_params). The rubber describes both racket faces.
struct WorldParams {
  using Options = WorldOptions;
  template <class Self, class V>
  static void params(Self& w, V& v) {
    auto& ph = w.physics;
    v("step", w.step)
        .unit("s")
        .positive()
        .max(0.001)
        .doc("Integration step of the truth world (RK4). The truth period 1/truth_rate must be a whole number of "
             "steps.");
    v("ball_mass", ph.ball.mass).unit("kg").range(0.001, 0.01).doc("Ball mass (ITTF 40+: 2.7 g).");
    v("ball_radius", ph.ball.radius).unit("m").range(0.01, 0.05).doc("Ball radius (40 mm ball).");
    v("ball_inertia_factor", ph.ball.inertia_factor).range(0.1, 1).doc("k in I = k m r^2; 2/3 is a thin spherical shell.");
    v("air_density", ph.air.density).unit("kg/m^3").range(0.5, 2).doc("Air density (20 degC, sea level).");
    v("air_kinematic_viscosity", ph.air.kinematic_viscosity)
        .unit("m^2/s")
        .range(1e-6, 1e-4)
        .doc("Kinematic viscosity of air, for the Reynolds number of the drag model.");
    v("gravity", ph.air.gravity).unit("m/s^2").range(0, 20).doc("Gravitational acceleration (toward -z).");
    v("buoyancy", ph.air.buoyancy).doc("Include the buoyancy of the ball (about 1.5 % of its weight).");
    v("drag_model", ph.aero.drag_model)
        .choices(enum_choices<DragModel>({{DragModel::kSphereReynolds, "sphere_reynolds"}, {DragModel::kConstant, "constant"}}))
        .doc("C_D from the smooth-sphere correlation of Re (Morrison 2013), or the constant drag_coefficient; both plus "
             "drag_spin_slope * min(S, 1).");
    v("drag_coefficient", ph.aero.drag_coefficient).range(0, 2).doc("C_D of the constant drag model.");
    v("drag_spin_slope", ph.aero.drag_spin_slope).range(0, 2).doc("Extra drag of a spinning ball per unit spin parameter S (assumption).");
    v("lift_model", ph.aero.lift_model)
        .choices(enum_choices<LiftModel>({{LiftModel::kSaturating, "saturating"}, {LiftModel::kLinear, "linear"}}))
        .doc("Magnus lift C_L = 1 / (lift_a + lift_b / S) (Stepanek 1988) or C_L = lift_linear_slope * S.");
    v("lift_a", ph.aero.lift_a).range(0, 100).doc("a of the saturating lift model (Stepanek 1988: 2.022).");
    v("lift_b", ph.aero.lift_b).range(0, 100).doc("b of the saturating lift model (Stepanek 1988: 0.981).");
    v("lift_linear_slope", ph.aero.lift_linear_slope).range(0, 5).doc("Slope of the linear lift model.");
    v("spin_decay_coefficient", ph.aero.spin_decay_coefficient)
        .range(0, 1)
        .doc("Air-torque coefficient C_tau of the spin decay; 0 keeps the spin constant.");
    contact_material_params(v, "table", "the table", w.scene.table_material);
    v("rest_normal_speed", w.scene.rest_normal_speed)
        .unit("m/s")
        .range(0, 2)
        .doc("A table bounce slower than this (normal speed) ends the ball's life: it rolls.");
    contact_material_params(v, "rubber", "the racket's rubber (both faces)", w.racket_materials.red);
    v("racket_radius", w.racket_geometry.radius).unit("m").range(0.03, 0.2).doc("Radius of the racket disc.");
    v("racket_thickness", w.racket_geometry.thickness).unit("m").range(0, 0.05).doc("Thickness of blade plus rubbers.");
    v("racket_max_speed", w.racket_track.max_speed)
        .unit("m/s")
        .range(0.1, 100)
        .doc("Racket states moving faster than this are refused (counted, never used).");
    v("racket_max_angular_speed", w.racket_track.max_angular_speed)
        .unit("rad/s")
        .range(0.1, 1000)
        .doc("Racket states turning faster than this are refused.");
    v("racket_max_extrapolation", w.racket_track.max_extrapolation)
        .unit("s")
        .range(0, 1)
        .doc("Past the newest racket state its pose is extrapolated with its velocity this long, then held.");
    v("next_ball_delay", w.next_ball_delay).unit("s").range(0, 60).doc("Pause between a dead ball and the earliest next launch.");
    v("max_ball_time", w.max_ball_time)
        .unit("s")
        .positive()
        .max(600)
        .doc("A ball flying longer than this since its last launch or hit is dead (timeout).");
    v("opponent_hit_x", w.opponent_hit_x)
        .unit("m")
        .range(1.5, 6)
        .doc("The human opponent strikes the robot's return where it passes this x after its bounce ...");
    v("opponent_hit_height", w.opponent_hit_height)
        .unit("m")
        .range(-0.7, 2)
        .doc("... or where, falling after the bounce, it drops below this height.");
    v("max_launch_speed", w.max_launch_speed).unit("m/s").range(1, 100).doc("Launches faster than this are refused.");
    v("max_launch_spin", w.max_launch_spin).unit("rad/s").range(0, 5000).doc("Launches spinning faster than this are refused.");
  }
};

// The ball machine (ball_machine.h), under the prefix "machine_". Its spin setting (a type and a
// level, Table 4.4) is the node's own choice parameter machine_setting; start time, ball count,
// seed, physics and scene come from the world.
struct BallMachineParams {
  using Options = BallMachineOptions;
  template <class Self, class V>
  static void params(Self& m, V& v) {
    v("placement", m.placement)
        .choices(enum_choices<MachinePlacement>({{MachinePlacement::kFixed, "fixed"}, {MachinePlacement::kOscillating, "oscillating"}}))
        .doc("Fixed head, or a head that sweeps the landing point across the table.");
    v("target", m.target).unit("m").range(-1, 3).doc("Where the nominal ball lands on the robot's half (x < net).");
    v("head_position", m.head_position).unit("m").range(-2, 6).doc("Ball exit point of the machine's head.");
    v("period", m.period).unit("s").positive().max(600).doc("Interval between balls.");
    v("speed", m.speed)
        .unset_value(0)
        .unit("m/s")
        .range(0, 30)
        .doc("Nominal ball speed; 0 = the setting's speed (rising with the spin, like the TTMatic 404).");
    v("oscillation_half_width", m.oscillation_half_width)
        .unit("m")
        .range(0, 1)
        .doc("Oscillating head: the landing point sweeps target.y +- this.");
    v("oscillation_period", m.oscillation_period)
        .unit("s")
        .positive()
        .max(600)
        .doc("Oscillating head: duration of one left-right-left sweep.");
    v("speed_sigma", m.speed_sigma).range(0, 0.5).doc("Per-ball speed scatter (relative, 1 sigma).");
    v("spin_sigma", m.spin_sigma).range(0, 0.5).doc("Per-ball spin magnitude scatter (relative).");
    v("spin_axis_sigma", m.spin_axis_sigma).unit("rad").range(0, 1).doc("Tilt of the spin axis.");
    v("direction_sigma", m.direction_sigma).unit("rad").range(0, 0.2).doc("Scatter of the launch elevation and yaw.");
    v("position_sigma", m.position_sigma).unit("m").range(0, 0.05).doc("Scatter of the exit point, per axis.");
  }
};

// The human opponent (human_opponent.h): its drill, strokes and serves. Serve count, seed,
// physics and scene come from the world.
struct HumanOpponentParams {
  using Options = HumanOpponentOptions;
  template <class Self, class V>
  static void params(Self& h, V& v) {
    EnumChoices drills;
    for (Drill d : {Drill::kServe, Drill::kIPlay, Drill::kVPlay, Drill::kXPlay})
      drills.names.emplace_back(static_cast<std::int64_t>(d), to_string(d));
    v("drill", h.drill)
        .choices(std::move(drills))
        .doc("Drill of Appendix C: serve only, or a rally along the middle (I), to alternating sides (V), or crossing "
             "(X).");
    v("topspin_probability", h.topspin_probability)
        .range(0, 1)
        .doc("Probability that a stroke or serve carries topspin (otherwise backspin): the spin mix.");
    v("topspin_spin_min", h.topspin_min).unit("rad/s").range(0, 1000).doc("Topspin of rally strokes, uniform from ...");
    v("topspin_spin_max", h.topspin_max).unit("rad/s").range(0, 1000).doc("... to.");
    v("backspin_spin_min", h.backspin_min).unit("rad/s").range(0, 1000).doc("Backspin of rally strokes, uniform from ...");
    v("backspin_spin_max", h.backspin_max).unit("rad/s").range(0, 1000).doc("... to.");
    v("sidespin_sigma", h.sidespin_sigma).unit("rad/s").range(0, 300).doc("Sidespin scatter (1 sigma).");
    v("corkscrew_sigma", h.corkscrew_sigma).unit("rad/s").range(0, 300).doc("Spin scatter along the flight direction.");
    v("topspin_speed", h.topspin_speed).unit("m/s").positive().max(30).doc("Intended speed of topspin strokes.");
    v("backspin_speed", h.backspin_speed).unit("m/s").positive().max(30).doc("Intended speed of backspin strokes.");
    v("stroke_speed_sigma", h.speed_sigma).unit("m/s").range(0, 5).doc("Scatter of the intended speed.");
    v("depth", h.depth).unit("m").range(0.05, 1.3).doc("Intended landing depth x on the robot's half.");
    v("depth_sigma", h.depth_sigma).unit("m").range(0, 0.5).doc("Scatter of the intended depth.");
    v("lateral_sigma", h.lateral_sigma).unit("m").range(0, 0.5).doc("Scatter of the intended y.");
    v("side_offset", h.side_offset).unit("m").range(0, 0.76).doc("|y| of the side placements of V- and X-play.");
    v("execution_elevation_sigma", h.execution_elevation_sigma)
        .unit("rad")
        .range(0, 0.2)
        .doc("Execution error of the launch elevation (1 sigma).");
    v("execution_yaw_sigma", h.execution_yaw_sigma).unit("rad").range(0, 0.2).doc("Execution error of the yaw.");
    v("execution_speed_sigma", h.execution_speed_sigma).range(0, 0.5).doc("Execution error of the speed (relative).");
    v("serve_position", h.serve_position).unit("m").range(-2, 6).doc("Contact point of the serve (behind the opponent's end line).");
    v("serve_position_sigma", h.serve_position_sigma).unit("m").range(0, 0.2).doc("Its scatter per axis.");
    v("serve_target", h.serve_target).unit("m").range(-1, 3).doc("Intended landing point of the serve on the robot's half.");
    v("serve_speed", h.serve_speed).unit("m/s").positive().max(30).doc("Serve speed.");
    v("serve_spin_min", h.serve_spin_min).unit("rad/s").range(0, 1000).doc("Serve spin, uniform from ...");
    v("serve_spin_max", h.serve_spin_max).unit("rad/s").range(0, 1000).doc("... to.");
    v("serve_pause", h.serve_pause).unit("s").range(0, 60).doc("Extra pause before a serve.");
    v("success_probability", h.success_probability).range(0, 1).doc("Probability that the opponent makes a possible return at all.");
    v("reach_half_width", h.reach_half_width)
        .unit("m")
        .positive()
        .max(5)
        .doc("Balls struck farther out than this |y| are not reached.");
  }
};

// The recorded-states launcher (dataset_launcher.h), under the prefix "dataset_": what the node
// does with the usable states. Which file, which records and their kind are the node's own
// dataset_file, dataset_kind, dataset_first, dataset_count and dataset_ids.
struct DatasetLauncherParams {
  using Options = DatasetLauncherOptions;
  template <class Self, class V>
  static void params(Self& d, V& v) {
    v("shuffle", d.shuffle).doc("Launch the usable states in a seeded random order.");
    v("mirror_outgoing", d.mirror_outgoing)
        .doc("Also use states flying away from the robot, turned by 180 degrees about the table centre.");
    v("period", d.period).unit("s").positive().max(600).doc("Interval between dataset launches.");
  }
};

// Adds the physics, scene, racket and world-timing parameters to `spec`.
void add_world_physics_params(NodeSpec& spec);

// The WorldOptions for validated parameter values (of a spec that has add_world_physics_params's
// parameters). Throws std::invalid_argument naming the parameter for a combination the ranges
// cannot express (e.g. a world step that does not divide the truth period is checked by the node).
WorldOptions world_options_from_params(const Params& params);

// Parameter values of `spec` from their JSON form (Params::to_json()); parameters missing from
// `json` take their defaults. Throws std::invalid_argument when a value has the wrong JSON type
// or fails the spec's check.
Params params_from_json(const NodeSpec& spec, const Json& json);

// Helpers for list parameters.
Eigen::Vector3d vector3_param(const Params& params, std::string_view name);  // size-3 reals
Eigen::Vector2d vector2_param(const Params& params, std::string_view name);  // size-2 reals
// A flat list [x1, y1, x2, y2, ...] as points; throws std::invalid_argument (naming `what`) for
// an odd length.
std::vector<Eigen::Vector2d> points_param(const std::vector<double>& flat, const std::string& what);

}  // namespace topspin::sim::nodes
