// The simulated world's own streams (sim/BallWorld, docs/sim.md): its configuration, published
// once at the start of a run, and its events. SI units, table frame.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "topspin/reflect.h"
#include "topspin/time.h"

namespace topspin::msg {

// The physics, scene and racket a simulated world runs with, and its referee's goals: what a
// node that predicts the world's flights needs (sim/ScriptedRacket), so the two can never use
// different physics. Published once on sim/BallWorld's `config` port at the start of the run.
struct WorldConfig {
  static constexpr std::string_view kTypeName = "topspin.WorldConfig";
  static constexpr std::string_view kDoc =
      "A simulated world's physics, table, racket and goals (published once at the start of the run).";

  // A contact material of the impulsive contact model (restitution with a speed slope, Coulomb
  // friction, tangential restitution at grip).
  struct Material {
    double restitution = 0.93;
    double restitution_slope = 0.0;   // s/m
    double min_restitution = 0.0;
    double friction = 0.25;
    double tangential_restitution = 0.0;
    template <class Self, class V>
    static void fields(Self& s, V& v) {
      v("restitution", s.restitution);
      v("restitution_slope", s.restitution_slope, "s/m");
      v("min_restitution", s.min_restitution);
      v("friction", s.friction);
      v("tangential_restitution", s.tangential_restitution);
    }
  };
  enum class DragModel : int { kConstant = 0, kSphereReynolds = 1 };
  enum class LiftModel : int { kSaturating = 0, kLinear = 1 };

  std::string source;                 // the launcher: ball_machine | human | dataset
  std::string drill;                  // the human opponent's drill; "" for the other sources
  std::vector<Eigen::Vector2d> goals;  // m, the referee's goal points, cycled per stroke in a rally
  double hitting_plane_x = 0.1;        // m, of the flight labels
  double step = 1e-4;                  // s, the truth world's integration step

  // The ball and the air.
  double ball_mass = 0.0027;            // kg
  double ball_radius = 0.02;            // m
  double ball_inertia_factor = 2.0 / 3.0;
  double air_density = 1.204;           // kg/m^3
  double air_kinematic_viscosity = 1.516e-5;  // m^2/s
  double gravity = 9.81;                // m/s^2
  bool buoyancy = true;
  DragModel drag_model = DragModel::kSphereReynolds;
  double drag_coefficient = 0.45;
  double drag_spin_slope = 0.15;
  LiftModel lift_model = LiftModel::kSaturating;
  double lift_a = 2.022;
  double lift_b = 0.981;
  double lift_linear_slope = 0.6;
  double spin_decay_coefficient = 0.02;

  // The table, net and floor.
  double table_length = 2.74;           // m
  double table_width = 1.525;           // m
  double net_x = 1.37;                  // m
  double net_height = 0.1525;           // m
  double net_overhang = 0.1525;         // m
  double surface_height = 0.76;         // m above the floor
  double surface_z = 0.0;               // m
  Material table_material;
  Material net_cord;
  Material net_body;
  double rest_normal_speed = 0.15;      // m/s
  std::int64_t max_contacts_per_step = 4;

  // The robot's racket.
  double racket_radius = 0.076;         // m
  double racket_thickness = 0.010;      // m
  Material racket_red;                  // +normal face
  Material racket_black;                // -normal face

  template <class Self, class V>
  static void fields(Self& s, V& v) {
    v("source", s.source);
    v("drill", s.drill);
    v("goals", s.goals, "m, table frame (x, y)");
    v("hitting_plane_x", s.hitting_plane_x, "m");
    v("step", s.step, "s");
    v("ball_mass", s.ball_mass, "kg");
    v("ball_radius", s.ball_radius, "m");
    v("ball_inertia_factor", s.ball_inertia_factor, "k in I = k m r^2");
    v("air_density", s.air_density, "kg/m^3");
    v("air_kinematic_viscosity", s.air_kinematic_viscosity, "m^2/s");
    v("gravity", s.gravity, "m/s^2");
    v("buoyancy", s.buoyancy);
    v("drag_model", s.drag_model, "0 constant, 1 sphere (Reynolds)");
    v("drag_coefficient", s.drag_coefficient);
    v("drag_spin_slope", s.drag_spin_slope);
    v("lift_model", s.lift_model, "0 saturating, 1 linear");
    v("lift_a", s.lift_a);
    v("lift_b", s.lift_b);
    v("lift_linear_slope", s.lift_linear_slope);
    v("spin_decay_coefficient", s.spin_decay_coefficient);
    v("table_length", s.table_length, "m");
    v("table_width", s.table_width, "m");
    v("net_x", s.net_x, "m");
    v("net_height", s.net_height, "m");
    v("net_overhang", s.net_overhang, "m");
    v("surface_height", s.surface_height, "m");
    v("surface_z", s.surface_z, "m");
    v("table_material", s.table_material);
    v("net_cord", s.net_cord);
    v("net_body", s.net_body);
    v("rest_normal_speed", s.rest_normal_speed, "m/s");
    v("max_contacts_per_step", s.max_contacts_per_step);
    v("racket_radius", s.racket_radius, "m");
    v("racket_thickness", s.racket_thickness, "m");
    v("racket_red", s.racket_red);
    v("racket_black", s.racket_black);
  }
};

// One event of a simulated world, stamped with its time (published by sim/BallWorld on `events`):
// a launch, a table, net or racket contact, the opponent's miss, or the ball's death.
struct WorldEvent {
  static constexpr std::string_view kTypeName = "topspin.WorldEvent";
  static constexpr std::string_view kDoc = "An event of the simulated world: launch, contact, miss, end of a ball.";
  // launch, bounce_robot_half, bounce_opponent_half, net_cord, net_body, racket_hit,
  // opponent_miss, floor, left_scene, ball_at_rest, timeout.
  std::string name;
  double t = 0;                      // s, the event's exact time (the stamp is rounded to ns)
  std::int64_t flight = -1;          // the flight after the event (run-wide id)
  std::int64_t rally = 0;            // new ball count of the world (1, 2, ...)
  std::int64_t flight_in_rally = 0;  // launches and racket hits within the rally (1, 2, ...)
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  // m, the ball at the event
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();  // m/s, just after it
  Eigen::Vector3d spin = Eigen::Vector3d::Zero();      // rad/s, just after it
  // Contacts: the ball just before, and the contact regime (rolling | sliding; table and racket).
  Eigen::Vector3d velocity_before = Eigen::Vector3d::Zero();  // m/s
  Eigen::Vector3d spin_before = Eigen::Vector3d::Zero();      // rad/s
  std::string regime;
  // Launches: ball_machine | serve | rally_stroke, the launcher's label (for people) and the spin
  // class an evaluator scores against (sim.FlightLabel's spin_class).
  std::string launch_kind;
  std::string label;
  std::string spin_class;
  // Racket hits: the face (red | black) and the flight the racket hit.
  std::string face;
  std::int64_t incoming_flight = -1;

  template <class Self, class V>
  static void fields(Self& s, V& v) {
    v("name", s.name);
    v("t", s.t, "s");
    v("flight", s.flight);
    v("rally", s.rally);
    v("flight_in_rally", s.flight_in_rally);
    v("position", s.position, "m");
    v("velocity", s.velocity, "m/s");
    v("spin", s.spin, "rad/s");
    v("velocity_before", s.velocity_before, "m/s");
    v("spin_before", s.spin_before, "rad/s");
    v("regime", s.regime);
    v("launch_kind", s.launch_kind);
    v("label", s.label);
    v("spin_class", s.spin_class);
    v("face", s.face);
    v("incoming_flight", s.incoming_flight);
  }
};

// One stroke planned by sim/ScriptedRacket (its `plans` port), stamped with the truth sample that
// made it: the predicted ball at the hit and the racket that meets it. Table frame, SI units.
struct RacketPlan {
  static constexpr std::string_view kTypeName = "topspin.RacketPlan";
  static constexpr std::string_view kDoc = "A stroke planned by sim/ScriptedRacket: the ball at the hit and the racket.";
  std::int64_t flight = -1;  // the incoming flight (run-wide id)
  std::int64_t rally = 0;
  double t_hit = 0;  // s
  Eigen::Vector3d ball_position = Eigen::Vector3d::Zero();  // m, the predicted ball at the hit
  Eigen::Vector3d ball_velocity = Eigen::Vector3d::Zero();  // m/s, just before it
  Eigen::Vector3d ball_spin = Eigen::Vector3d::Zero();      // rad/s
  Eigen::Vector3d racket_position = Eigen::Vector3d::Zero();  // m, racket centre at the hit
  Eigen::Vector3d normal = Eigen::Vector3d::UnitX();          // the red face's unit normal
  Eigen::Vector3d racket_velocity = Eigen::Vector3d::Zero();  // m/s
  double speed = 0;                                           // m/s, |racket_velocity|
  Eigen::Vector2d goal = Eigen::Vector2d::Zero();             // m, the aimed landing point (x, y)
  Eigen::Vector2d expected_landing = Eigen::Vector2d::Zero(); // m, where the planned shot lands
  bool converged = false;                                     // the landing is within 2 cm of the goal

  template <class Self, class V>
  static void fields(Self& s, V& v) {
    v("flight", s.flight);
    v("rally", s.rally);
    v("t_hit", s.t_hit, "s");
    v("ball_position", s.ball_position, "m");
    v("ball_velocity", s.ball_velocity, "m/s");
    v("ball_spin", s.ball_spin, "rad/s");
    v("racket_position", s.racket_position, "m");
    v("normal", s.normal);
    v("racket_velocity", s.racket_velocity, "m/s");
    v("speed", s.speed, "m/s");
    v("goal", s.goal, "m");
    v("expected_landing", s.expected_landing, "m");
    v("converged", s.converged);
  }
};

}  // namespace topspin::msg
