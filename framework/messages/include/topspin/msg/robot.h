// Stroke targets, setpoints and robot state. Joint values in rad, rad/s, rad/s^2 (URDF
// conventions of the KR6 R900 sixx model; KUKA's degrees and signs are converted at the
// interface); poses in the table frame.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <optional>
#include <string>

#include "topspin/reflect.h"

namespace topspin::msg {

using Joints = Eigen::Matrix<double, 6, 1>;

// The racket state the stroke policy asks for at hitting time (stamp: when it was computed).
struct StrokeTarget {
  static constexpr std::string_view kTypeName = "topspin.StrokeTarget";
  static constexpr std::string_view kDoc = "Racket pose and velocity wanted at hitting time.";
  bool valid = false;
  Time hitting_time;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();        // racket centre, m
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();  // racket frame, z = face normal
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();        // racket centre, m/s
  Eigen::Vector3d ball_velocity = Eigen::Vector3d::Zero();   // predicted ball state at hitting time
  Eigen::Vector3d ball_spin = Eigen::Vector3d::Zero();
  std::int64_t flight = -1;
  // Reach the target as fast as possible whatever hitting_time says (a motion experiment's
  // targets): the motion planner tracks such a target late instead of aiming short of it.
  bool as_fast_as_possible = false;
  std::string note;  // for people
  template <class Self, class V>
  static void fields(Self& s, V& v) {
    v("valid", s.valid);
    v("hitting_time", s.hitting_time, "ns");
    v("position", s.position, "m");
    v("orientation", s.orientation);
    v("velocity", s.velocity, "m/s");
    v("ball_velocity", s.ball_velocity, "m/s");
    v("ball_spin", s.ball_spin, "rad/s");
    v("flight", s.flight);
    v("as_fast_as_possible", s.as_fast_as_possible);
    v("note", s.note);
  }
};

struct JointSetpoint {
  static constexpr std::string_view kTypeName = "topspin.JointSetpoint";
  static constexpr std::string_view kDoc = "Joint position, velocity and acceleration for one control cycle.";
  Joints position = Joints::Zero();
  Joints velocity = Joints::Zero();
  Joints acceleration = Joints::Zero();
  std::string phase;                 // "ready", "stroke", "return"
  std::int64_t flight = -1;
  template <class Self, class V>
  static void fields(Self& s, V& v) {
    v("position", s.position, "rad");
    v("velocity", s.velocity, "rad/s");
    v("acceleration", s.acceleration, "rad/s^2");
    v("phase", s.phase);
    v("flight", s.flight);
  }
};

struct CartesianSetpoint {
  static constexpr std::string_view kTypeName = "topspin.CartesianSetpoint";
  static constexpr std::string_view kDoc = "Racket pose and twist for one control cycle.";
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();
  Eigen::Vector3d linear_velocity = Eigen::Vector3d::Zero();
  Eigen::Vector3d angular_velocity = Eigen::Vector3d::Zero();
  std::string phase;
  template <class Self, class V>
  static void fields(Self& s, V& v) {
    v("position", s.position, "m");
    v("orientation", s.orientation);
    v("linear_velocity", s.linear_velocity, "m/s");
    v("angular_velocity", s.angular_velocity, "rad/s");
    v("phase", s.phase);
  }
};

// The racket's actual pose and velocity (from the robot, or the simulator's truth).
struct RacketPose {
  static constexpr std::string_view kTypeName = "topspin.RacketPose";
  static constexpr std::string_view kDoc = "Racket pose and velocity in the table frame.";
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();
  Eigen::Vector3d linear_velocity = Eigen::Vector3d::Zero();
  Eigen::Vector3d angular_velocity = Eigen::Vector3d::Zero();
  template <class Self, class V>
  static void fields(Self& s, V& v) {
    v("position", s.position, "m");
    v("orientation", s.orientation);
    v("linear_velocity", s.linear_velocity, "m/s");
    v("angular_velocity", s.angular_velocity, "rad/s");
  }
};

struct RobotState {
  static constexpr std::string_view kTypeName = "topspin.RobotState";
  static constexpr std::string_view kDoc = "Measured and commanded joints, racket pose, controller status.";
  Joints position = Joints::Zero();           // measured (AIPos)
  Joints velocity = Joints::Zero();
  Joints commanded = Joints::Zero();          // set point (ASPos)
  RacketPose racket;
  bool ok = true;                             // false once the controller stopped with an error
  std::string status;
  std::int64_t cycle = 0;
  template <class Self, class V>
  static void fields(Self& s, V& v) {
    v("position", s.position, "rad");
    v("velocity", s.velocity, "rad/s");
    v("commanded", s.commanded, "rad");
    v("racket", s.racket);
    v("ok", s.ok);
    v("status", s.status);
    v("cycle", s.cycle);
  }
};

// What became of one robot stroke (the referee's verdict; the learner's reward parameters).
struct StrokeOutcome {
  static constexpr std::string_view kTypeName = "topspin.StrokeOutcome";
  static constexpr std::string_view kDoc = "Result of one robot stroke: hit, return, landing point, height.";
  // The verdict (the simulator's referee, plugins/sim/lib referee.h).
  enum class Result : int {
    kReturned = 0,   // legal return onto the opponent's half
    kMissed = 1,     // no racket contact (or the stroke was not executed)
    kOwnHalf = 2,    // first table contact after the hit on the robot's half
    kOut = 3,        // no table contact after the hit (long, wide), or off the opponent's half
    kNet = 4,        // stopped by the net without reaching the opponent's half
    kVolley = 5,     // hit before the ball bounced on the robot's half
    kDoubleHit = 6,  // a second racket contact
  };
  std::int64_t flight = -1;
  bool hit = false;
  bool returned = false;                      // landed on the opponent's half
  Eigen::Vector2d landing_point = Eigen::Vector2d::Zero();   // m, table frame (x, y)
  Eigen::Vector2d target = Eigen::Vector2d::Zero();
  double error_to_target = 0;                 // m
  double height_halfway = 0;                  // m above the table, halfway to the landing point
  int rally_length = 0;
  Eigen::Matrix<double, 9, 1> ball_state_at_hit = Eigen::Matrix<double, 9, 1>::Zero();  // p, v, spin
  Result result = Result::kMissed;
  bool landed = false;                        // the ball touched the table after the hit
  // The ball just after the racket contact; absent without a hit (or where the source cannot tell).
  std::optional<Eigen::Vector3d> velocity_after;
  std::optional<double> reward;               // the referee's reward of a landed ball
  std::int64_t rally = 0;                     // the world's rally (new ball count) of the stroke
  std::int64_t index_in_rally = 0;            // the robot's strokes within the rally (1, 2, ...)
  std::string incoming;                       // the launcher's label of the ball the robot played
  std::string face;                           // the racket face that hit: red | black | ""
  std::string note;                           // for people
  template <class Self, class V>
  static void fields(Self& s, V& v) {
    v("flight", s.flight);
    v("hit", s.hit);
    v("returned", s.returned);
    v("landing_point", s.landing_point, "m");
    v("target", s.target, "m");
    v("error_to_target", s.error_to_target, "m");
    v("height_halfway", s.height_halfway, "m");
    v("rally_length", s.rally_length);
    v("ball_state_at_hit", s.ball_state_at_hit, "position m, velocity m/s, spin rad/s");
    v("result", s.result, "0 returned, 1 missed, 2 own half, 3 out, 4 net, 5 volley, 6 double hit");
    v("landed", s.landed);
    v("velocity_after", s.velocity_after, "m/s");
    v("reward", s.reward);
    v("rally", s.rally);
    v("index_in_rally", s.index_in_rally);
    v("incoming", s.incoming);
    v("face", s.face);
    v("note", s.note);
  }
};

// The result's name as the referee's reports spell it ("returned", "own_half", ...).
inline const char* to_string(StrokeOutcome::Result r) {
  switch (r) {
    case StrokeOutcome::Result::kReturned: return "returned";
    case StrokeOutcome::Result::kMissed: return "missed";
    case StrokeOutcome::Result::kOwnHalf: return "own_half";
    case StrokeOutcome::Result::kOut: return "out";
    case StrokeOutcome::Result::kNet: return "net";
    case StrokeOutcome::Result::kVolley: return "volley";
    case StrokeOutcome::Result::kDoubleHit: return "double_hit";
  }
  return "unknown";
}

}  // namespace topspin::msg
