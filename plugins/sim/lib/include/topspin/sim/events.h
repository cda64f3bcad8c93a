// What happens in the simulated world, timestamped: launches, bounces, net, racket, floor, end
// of a ball. The referee (referee.h) scores these; a node publishes them.
//
// Every event carries the time of the contact (interpolated inside the 0.1 ms step), the ball's
// state just after it (for contacts also the velocity just before), the rally it belongs to and
// the flight within the rally.
#pragma once

#include <string>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "topspin/domain/ball_state.h"

namespace topspin::sim {

enum class EventType {
  kLaunch,              // a ball machine, dataset or human stroke put the ball into flight
  kBounceRobotHalf,     // table contact at x < net_x
  kBounceOpponentHalf,  // table contact at x >= net_x
  kNetCord,             // contact with the net's top edge (the ball deflects, may go over)
  kNetBody,             // contact with the net mesh below the cord (the ball is stopped)
  kRacketHit,           // contact with the robot's racket (face in `face`)
  kOpponentMiss,        // the human opponent failed to return the ball
  kFloor,               // the ball reached the floor: it is dead
  kLeftScene,           // the ball left the scene's bounds: it is dead
  kBallAtRest,          // the ball stopped bouncing on the table (rolls): it is dead
  kTimeout,             // the ball was in play for longer than the world's limit: it is dead
};

const char* to_string(EventType type);

// Who put the ball into flight (for kLaunch). Recorded dataset states come as kServe or
// kRallyStroke (from their file), with the dataset id in the label.
enum class LaunchKind {
  kServe,        // a human serve: must bounce on the server's half, then on the robot's half
  kRallyStroke,  // a human rally stroke: must bounce on the robot's half first
  kBallMachine,  // a ball machine ball: must bounce on the robot's half first
};

const char* to_string(LaunchKind kind);

// Ends the ball's life (the world waits for the next launch).
inline bool is_terminal(EventType type) {
  return type == EventType::kFloor || type == EventType::kLeftScene || type == EventType::kBallAtRest ||
         type == EventType::kTimeout;
}

struct WorldEvent {
  double t = 0.0;                                             // s
  EventType type = EventType::kLaunch;
  domain::BallState ball;                                     // state just after the event
  Eigen::Vector3d velocity_before = Eigen::Vector3d::Zero();  // m/s, for contacts
  Eigen::Vector3d spin_before = Eigen::Vector3d::Zero();      // rad/s, for contacts
  int rally = 0;          // counts serves / machine balls / dataset launches (a new ball), from 1
  int flight = 0;         // launches and racket hits within the rally, from 1
  // kLaunch only:
  LaunchKind launch_kind = LaunchKind::kBallMachine;
  std::string label;      // setting / drill stroke / dataset id
  std::string spin_class;  // the launcher's spin class (LaunchEvent::spin_class)
  // kRacketHit only: "red" or "black", and the contact regime ("rolling"/"sliding").
  std::string face;
  std::string regime;
};

// The truth ball at one instant of the world's fixed step (recorded while a ball is in play).
struct TruthSample {
  domain::BallState ball;
  int rally = 0;
  int flight = 0;
};

}  // namespace topspin::sim
