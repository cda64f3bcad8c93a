// Per-flight labels for evaluators: the simulator's ground truth of each flight (sim.FlightLabel,
// published by sim/BallWorld) and the labels of recorded flights (eval.FlightLabel, published by
// eval/CsvFlightSource). The sim, eval and vision plugins and their tests share them, so they live
// here; the type names keep their plugin prefixes so recordings that hold them stay readable.
//
// Flight ids: sim/BallWorld numbers flights 1, 2, 3, ... over the run (the `flight` field of its
// topspin.BallState truth, of sim/ObservationModel's topspin.BallObservation, of every
// topspin.WorldEvent, of topspin.StrokeOutcome and of sim.FlightLabel), so an evaluator joins
// predictions, observations and truth by it. eval/CsvFlightSource stamps its own ids into its
// observations and labels the same way.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

#include <Eigen/Core>

#include "topspin/reflect.h"
#include "topspin/time.h"

namespace topspin::msg {

// sim.FlightLabel — the ground truth of one simulated flight. A flight is the ball's path
// between two strokes: it starts at a launch (ball machine, human serve or rally stroke,
// recorded dataset state) or at a racket hit of the robot, and ends at the next launch or
// racket hit or when the ball dies (floor, left the scene, at rest on the table, timeout).
//
// The hitting plane: `plane_*` is where and when the ball crosses x = plane_x (moving toward
// the robot, the first crossing of the flight). If the robot's racket touched the ball before
// it got there, the crossing is computed from the ball just before that contact with the same
// truth physics and no racket (`plane_counterfactual` = true): the state an estimator/predictor
// should have predicted. `reaches_plane` = false when the ball never gets there (net, out,
// flying away, died).
struct SimFlightLabel {
  static constexpr std::string_view kTypeName = "sim.FlightLabel";
  static constexpr std::string_view kDoc =
      "Ground truth of one simulated flight: launcher and label, start state, first bounce, hitting-plane crossing.";

  std::int64_t flight = -1;        // run-wide flight id (1, 2, ...)
  std::int64_t rally = 0;          // new ball count of the world (1, 2, ...)
  std::int64_t flight_in_rally = 0;
  // "ball_machine", "serve", "rally_stroke" (launches) or "robot" (the robot's racket hit).
  std::string kind;
  // The launcher's label ("ball_machine:topspin_high", "i_play:stroke2:backspin",
  // "deepmind:rallies:1234"), or "robot:red" / "robot:black"; for people.
  std::string label;
  // The spin class an evaluator scores against, from the launcher: the ball machine's setting
  // ("topspin_high"), "topspin" / "backspin" for human strokes, "" otherwise.
  std::string spin_class;
  bool toward_robot = false;       // the flight started with v_x < 0

  Time start_time;
  Eigen::Vector3d start_position = Eigen::Vector3d::Zero();  // m
  Eigen::Vector3d start_velocity = Eigen::Vector3d::Zero();  // m/s
  Eigen::Vector3d start_spin = Eigen::Vector3d::Zero();      // rad/s

  // First table contact of the flight.
  bool bounced = false;
  bool bounce_on_robot_half = false;
  Time bounce_time;
  Eigen::Vector3d bounce_position = Eigen::Vector3d::Zero();      // m, ball centre at the contact
  Eigen::Vector3d bounce_velocity_in = Eigen::Vector3d::Zero();   // m/s
  Eigen::Vector3d bounce_velocity_out = Eigen::Vector3d::Zero();  // m/s
  Eigen::Vector3d bounce_spin_in = Eigen::Vector3d::Zero();       // rad/s
  Eigen::Vector3d bounce_spin_out = Eigen::Vector3d::Zero();      // rad/s

  // Crossing of the hitting plane x = plane_x.
  double plane_x = 0.1;            // m
  bool reaches_plane = false;
  bool plane_counterfactual = false;
  bool plane_after_bounce = false;  // the ball had bounced on the robot's half before
  Time plane_time;
  Eigen::Vector3d plane_position = Eigen::Vector3d::Zero();  // m
  Eigen::Vector3d plane_velocity = Eigen::Vector3d::Zero();  // m/s
  Eigen::Vector3d plane_spin = Eigen::Vector3d::Zero();      // rad/s

  Time end_time;
  // What ended it: "launch", "racket_hit", "floor", "left_scene", "ball_at_rest", "timeout".
  std::string end;

  template <class Self, class V>
  static void fields(Self& s, V& v) {
    v("flight", s.flight);
    v("rally", s.rally);
    v("flight_in_rally", s.flight_in_rally);
    v("kind", s.kind);
    v("label", s.label);
    v("spin_class", s.spin_class);
    v("toward_robot", s.toward_robot);
    v("start_time", s.start_time, "ns");
    v("start_position", s.start_position, "m");
    v("start_velocity", s.start_velocity, "m/s");
    v("start_spin", s.start_spin, "rad/s");
    v("bounced", s.bounced);
    v("bounce_on_robot_half", s.bounce_on_robot_half);
    v("bounce_time", s.bounce_time, "ns");
    v("bounce_position", s.bounce_position, "m");
    v("bounce_velocity_in", s.bounce_velocity_in, "m/s");
    v("bounce_velocity_out", s.bounce_velocity_out, "m/s");
    v("bounce_spin_in", s.bounce_spin_in, "rad/s");
    v("bounce_spin_out", s.bounce_spin_out, "rad/s");
    v("plane_x", s.plane_x, "m");
    v("reaches_plane", s.reaches_plane);
    v("plane_counterfactual", s.plane_counterfactual);
    v("plane_after_bounce", s.plane_after_bounce);
    v("plane_time", s.plane_time, "ns");
    v("plane_position", s.plane_position, "m");
    v("plane_velocity", s.plane_velocity, "m/s");
    v("plane_spin", s.plane_spin, "rad/s");
    v("end_time", s.end_time, "ns");
    v("end", s.end);
  }
};

// eval.FlightLabel — per-flight labels of a recorded dataset (eval/CsvFlightSource): the flight
// id the source stamps into its observations, the file it came from, the class label (a spin
// setting, a dataset's set; from the index file or the parent folder), and the flight's first
// and last stamps. The evaluator scores spin classification against `label`. Simulated flights
// come with sim.FlightLabel instead, which also carries the true bounce and hitting-plane crossing.
struct RecordedFlightLabel {
  static constexpr std::string_view kTypeName = "eval.FlightLabel";
  static constexpr std::string_view kDoc = "Label of one recorded flight: id, file, class label, time span.";
  std::int64_t flight = -1;
  std::string file;
  std::string label;
  std::int64_t samples = 0;
  Time start_time;
  Time end_time;
  template <class Self, class V>
  static void fields(Self& s, V& v) {
    v("flight", s.flight);
    v("file", s.file);
    v("label", s.label);
    v("samples", s.samples);
    v("start_time", s.start_time, "ns");
    v("end_time", s.end_time, "ns");
  }
};

}  // namespace topspin::msg
