// The stroke learning problem's vectors: state, goal, action, outcome; the racket state an action
// stands for; the safe action box.
//
// What it is (dissertation Appendix C, section III-A; the one-step MDP):
//   state   s (9-D)  ball position [m], velocity [m/s], spin [rad/s] at hitting time, table frame
//   goal    g (2-D)  target landing point (x, y) [m] on the opponent's half
//   action  a (3-D)  (yaw, pitch, speed):
//             yaw   [rad]  z angle of the racket's z-y-x Euler angles (turns the face normal
//                          toward +y for yaw > 0)
//             pitch [rad]  y angle (tilts the face normal down, "closes" the racket, for
//                          pitch > 0; the heuristic of Appendix B VI uses +28 deg for topspin
//                          and -40 deg for backspin)
//             speed [m/s]  racket centre speed at hitting time, along +x (toward the opponent)
//   outcome q (3-D)  landing point (x, y) [m] of the return on the table plane and the ball
//                    centre's height h [m] above the table halfway (horizontally) between the
//                    hitting point and the landing point
//   reward  r = -|g - q_xy| - alpha * h     (Appendix C, section III-B)
//
// Racket frame (msg::StrokeTarget: z = face normal). The orientation is
//     R = Rz(yaw) * Ry(pitch) * Rx(roll) * R0,
// R0 maps the racket axes to the table frame for all angles zero: racket z (normal) -> +x
// (facing the opponent), racket x -> +z (up), racket y -> -y. The normal is therefore
//     n = (cos yaw cos pitch, sin yaw cos pitch, -sin pitch),
// independent of the roll (the x angle), which only turns the racket about its own normal; the
// learner does not choose the roll: like the heuristic's x angle it is a linear function of the
// hitting point's y (a parameter of the robot set-up, see RollFromY).
//
// The racket centre is placed one ball radius behind the ball centre along the normal, so that
// at hitting time the ball touches the face: position = hitting_point - ball_radius * n.
//
// ActionBox is the safe box of the Safety rules: every action the learner or its
// exploration asks for is clamped into it; its bounds are parameters of the robot set-up.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>

namespace topspin::policy {

inline constexpr int kStateDim = 9;
inline constexpr int kGoalDim = 2;
inline constexpr int kActionDim = 3;
inline constexpr int kOutcomeDim = 3;

using StateVector = Eigen::Matrix<double, kStateDim, 1>;      // p [m], v [m/s], w [rad/s]
using GoalVector = Eigen::Vector2d;                            // m
using ActionVector = Eigen::Vector3d;                          // yaw [rad], pitch [rad], speed [m/s]
using OutcomeVector = Eigen::Vector3d;                         // landing x, y [m], height [m]

inline constexpr int kYaw = 0;
inline constexpr int kPitch = 1;
inline constexpr int kSpeed = 2;

inline double deg_to_rad(double deg) { return deg * 0.017453292519943295; }
inline double rad_to_deg(double rad) { return rad * 57.29577951308232; }

StateVector make_state(const Eigen::Vector3d& position, const Eigen::Vector3d& velocity,
                       const Eigen::Vector3d& spin);

// Reward of Appendix C III-B: -|g - q_xy| - alpha * h  [m].
double stroke_reward(const OutcomeVector& outcome, const GoalVector& goal, double height_weight);
// |g - q_xy| [m].
double goal_error(const OutcomeVector& outcome, const GoalVector& goal);

// The safe action box (per component lower and upper bound, yaw/pitch in rad, speed in m/s).
struct ActionBox {
  // Default: yaw in [-40, 40] deg, pitch in [-60, 45] deg, speed in [0.3, 3.0] m/s: the range
  // a KR6 R900 reaches with a racket in front of the table; narrow it for a
  // real robot set-up.
  ActionVector lower = ActionVector(-0.6981317007977318, -1.0471975511965976, 0.3);
  ActionVector upper = ActionVector(0.6981317007977318, 0.7853981633974483, 3.0);

  // Throws std::invalid_argument unless every bound is finite, lower < upper and the pitch stays
  // inside (-90, 90) deg. A box of absolute actions also needs a speed bound >= 0 (checked by its
  // users: a box of residuals on a base policy, OnlineLearnerOptions::base_policy, may not).
  void validate() const;
  bool contains(const ActionVector& a) const;
  // Component-wise clamp; a non-finite component becomes the box centre's.
  ActionVector clamp(const ActionVector& a) const;
  // Affine map of the box onto [-1, 1]^3 and back (the networks work in these units).
  ActionVector to_unit(const ActionVector& a) const;
  ActionVector from_unit(const ActionVector& u) const;
  ActionVector centre() const { return 0.5 * (lower + upper); }
  ActionVector half_width() const { return 0.5 * (upper - lower); }
};

// The goal region: where goals are drawn from (simulation) and where the actor is trained for.
struct GoalRegion {
  // Default x in [2.0, 2.5] m, y in [-0.4, 0.4] m: the opponent's half, away from the net and
  // the edges (the drills' goals of Appendix C all lie inside it).
  GoalVector lower = GoalVector(2.0, -0.4);
  GoalVector upper = GoalVector(2.5, 0.4);
  void validate() const;  // finite, lower <= upper
};

// The racket's x (roll) angle as a linear function of the hitting point's y.
struct RollFromY {
  double offset = 0.0;     // rad, roll at y = 0. Default 0.
  double per_metre = 0.0;  // rad/m. Default 0.
  double at(double y) const { return offset + per_metre * y; }
};

// The racket state at hitting time that an action stands for.
struct RacketState {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();                // racket centre, m
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();   // racket frame, z = normal
  Eigen::Vector3d normal = Eigen::Vector3d::UnitX();                 // face normal (unit)
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();                // racket centre, m/s
};

// Racket rotation for z-y-x Euler angles (see the header comment).
Eigen::Quaterniond racket_orientation(double yaw, double pitch, double roll);
// Face normal of an action's orientation.
Eigen::Vector3d racket_normal(double yaw, double pitch);
// Recovers (yaw, pitch, roll) from a racket orientation (inverse of racket_orientation for
// |pitch| < 90 deg).
Eigen::Vector3d racket_euler_angles(const Eigen::Quaterniond& orientation);

// The racket state for `action` when the ball centre is at `ball_position` at hitting time.
RacketState racket_state_for(const ActionVector& action, const Eigen::Vector3d& ball_position,
                             double roll, double ball_radius = 0.02);

// An action back from a racket state: yaw and pitch from the orientation, speed = |velocity|.
ActionVector action_from_racket(const Eigen::Quaterniond& orientation, const Eigen::Vector3d& velocity);

std::string format_action(const ActionVector& a);  // "yaw 3.1 deg, pitch -12.0 deg, speed 1.20 m/s"

}  // namespace topspin::policy
