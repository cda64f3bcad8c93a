// Launch events and the interface every launcher implements (ball machine, human opponent,
// recorded dataset states), so the world can be fed by any of them.
//
// A LaunchEvent is the ball's state at the instant it leaves the launcher: time, position,
// velocity, spin (table frame, SI) and a label (the machine setting, the drill stroke, the
// dataset id). The world (world.h) asks its BallSource for a new ball when the previous one is
// dead, and offers it the robot's returns that came legally to its side.
#pragma once

#include <cmath>
#include <optional>
#include <string>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "topspin/domain/ball_state.h"
#include "topspin/sim/events.h"

namespace topspin::sim {

struct LaunchEvent {
  double t = 0.0;                                      // s
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  // m
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();  // m/s
  Eigen::Vector3d spin = Eigen::Vector3d::Zero();      // rad/s
  LaunchKind kind = LaunchKind::kBallMachine;
  std::string label;       // for people: setting / drill stroke / dataset id
  // The spin class an evaluator scores against: the ball machine's setting ("topspin_high"),
  // "topspin" / "backspin" for a human's strokes and serves, "" for recorded states.
  std::string spin_class;

  domain::BallState state() const {
    domain::BallState s;
    s.t = t;
    s.position = position;
    s.velocity = velocity;
    s.spin = spin;
    return s;
  }
  bool is_finite() const {
    return std::isfinite(t) && position.allFinite() && velocity.allFinite() && spin.allFinite();
  }
};

class BallSource {
 public:
  virtual ~BallSource() = default;

  // A new ball, launched at or after `earliest` [s] (the previous ball is dead, or the session
  // starts). std::nullopt: the source has no more balls.
  virtual std::optional<LaunchEvent> next_ball(double earliest) = 0;

  // Whether this source plays the robot's returns back (a human opponent does, machines don't).
  virtual bool plays_back() const { return false; }

  // The robot's return reached the source's side legally and is at `ball` now, the moment the
  // opponent strikes it. Returns the opponent's stroke, or std::nullopt for a miss.
  virtual std::optional<LaunchEvent> play_back(const domain::BallState& ball) {
    (void)ball;
    return std::nullopt;
  }
};

}  // namespace topspin::sim
