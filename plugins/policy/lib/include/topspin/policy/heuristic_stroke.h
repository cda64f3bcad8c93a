// HeuristicStroke: the hand-made stroke of the spin-play demonstration (dissertation Appendix B,
// section VI).
//
// Consumes: the predicted ball state at hitting time (position, velocity, spin) and a target
//           point on the opponent's half.
// Produces: a stroke action (stroke_action.h: yaw = z angle, pitch = y angle, speed) and the
//           racket's x angle (roll), i.e. the racket orientation as z-y-x Euler angles and the
//           racket velocity toward the opponent.
//
// The rule (Appendix B VI): "The z- and x-angle are still only dependent on the y-position of
// the hitting point. However, the y-angle beta is linearly dependent on the y-component of the
// fitted rotational velocity of the ball. For a topspin or backspin ball with
// beta_spin = +-360 deg/s, we use a beta of 28 deg and -40 deg, respectively. For other values
// we interpolate linearly. At the time of hitting the racket has a velocity of approximately
// 1 m/s in the direction of the human opponent."
//   z angle (yaw)    = yaw_gain * atan2(target_y - y_hit, target_x - x_hit) + yaw_offset
//                      (a function of the hitting point's y for a fixed target; yaw_gain = 0.5
//                      is the mirror law of a flat racket for a ball arriving along -x: the face
//                      normal bisects the incoming and the outgoing direction)
//   x angle (roll)   = roll.offset + roll.per_metre * y_hit
//   y angle (pitch)  = linear in w_y through (topspin_spin_y, topspin_pitch) and
//                      (backspin_spin_y, backspin_pitch), clamped outside the two end points
//   velocity         = speed * (1, 0, 0)
//
// The spin end points. The text's +-360 deg/s (= +-6.3 rad/s = +-1 rev/s) is 15-30 times
// smaller than the spins the same system measured for such balls (dissertation Table 4.5,
// trajectory fit: topspin w_y -19.2 / -25.1 / -28.9 rev/s, backspin +15.5 / +19.8 / +20.1 rev/s
// for low / medium / high): with the literal values every real topspin or backspin ball lies
// outside the interpolation range and gets the clamped 28 deg or -40 deg, so the "linear" rule
// is a sign switch. Our defaults put the end points at the mean Table 4.5 medians,
// topspin -24.4 rev/s = -153.3 rad/s (-8784 deg/s) -> 28 deg and
// backspin +18.5 rev/s = +116.0 rad/s (+6648 deg/s) -> -40 deg,
// so the angle varies over the measured range; HeuristicOptions::paper_literal() gives the
// printed +-360 deg/s. See docs/learning.md.
#pragma once

#include "topspin/policy/stroke_action.h"

namespace topspin::policy {

struct HeuristicOptions {
  // Target point on the opponent's half (x, y) [m]. Default (2.4, 0) (I-play's goal).
  GoalVector target = GoalVector(2.4, 0.0);
  // Spin end points w_y [rad/s] and their pitch angles [rad]. Defaults: -153.3 rad/s -> 28 deg
  // (topspin), +116.0 rad/s -> -40 deg (backspin); see the header comment.
  double topspin_spin_y = -153.3;
  double topspin_pitch = 0.4886921905584123;    // 28 deg
  double backspin_spin_y = 116.0;
  double backspin_pitch = -0.6981317007977318;  // -40 deg
  // Yaw rule: gain [-] and offset [rad]. Defaults 0.5 and 0.
  double yaw_gain = 0.5;
  double yaw_offset = 0.0;
  // Roll (x angle) as a linear function of the hitting point's y. Default 0.
  RollFromY roll;
  // Racket speed toward the opponent [m/s]. Default 1.0 (Appendix B VI).
  double speed = 1.0;

  // The end points as printed in Appendix B VI: +-360 deg/s.
  static HeuristicOptions paper_literal();
  // Throws std::invalid_argument naming the field (non-finite values, equal spin end points,
  // target not on the opponent's half, speed <= 0).
  void validate() const;
};

struct HeuristicStrokeResult {
  ActionVector action = ActionVector::Zero();  // yaw, pitch, speed
  double roll = 0;                              // rad
};

// Pitch for spin w_y [rad/s] by the rule above.
double heuristic_pitch(double spin_y, const HeuristicOptions& options);
// The full rule; `state` is the predicted ball state at hitting time.
HeuristicStrokeResult heuristic_stroke(const StateVector& state, const HeuristicOptions& options);

}  // namespace topspin::policy
