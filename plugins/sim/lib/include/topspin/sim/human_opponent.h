// HumanOpponent: a human-like player at the opponent's end who serves and keeps the rally
// going in the drills of the dissertation (Appendix C, section VII-B; chapter 4.4).
//
// Consumes: the drill, the stroke mix (topspin and backspin mixed in one rally), placement and
// execution-error parameters, a seed; at run time, the robot's return at the moment the human
// strikes it (World calls play_back()).
// Produces: LaunchEvents: serves (kServe, "<drill>:serve:<spin>") and rally strokes
// (kRallyStroke, "<drill>:stroke<k>:<spin>"), or a miss.
//
// Drills (robot goals in brackets, see drill_goals(); the human's placement on the robot's half):
//  - kServe:  serves only, no rally (robot's goal [2.0, 0]); the paper's "same serve every
//             ball" is topspin_probability 0 or 1 (graphs/drill_serve.yaml: backspin).
//  - kIPlay:  serve, then the rally goes along the middle line: the human places every ball
//             at (depth, 0) ([2.4, 0]).
//  - kVPlay:  serve, then the human alternates between the robot's left and right
//             (y = -+ side_offset), the robot plays to the middle: an inverted V ([2.4, 0]).
//  - kXPlay:  serve, then both alternate sides: the human plays down the line (to the side of
//             the table the ball came to him on), the robot cross-court: an X
//             ([2.2, -0.3] and [2.2, 0.3] alternately).
// Stroke model: the human intends a landing point (drill placement plus a per-stroke
// placement scatter), a speed and a spin (topspin with probability topspin_probability, else
// backspin, magnitudes uniform in their ranges, plus a little sidespin); aim.h turns the
// intention into a launch velocity with the world's physics (the lowest arc at that speed that
// clears the net; if none exists at that speed the player varies it). The execution then
// deviates by the execution sigmas (elevation, yaw, speed), so some strokes go into the net or
// off the table as real ones do. A stroke fails outright with 1 - success_probability, or if
// the ball is out of reach (|y| > reach_half_width at the striking point).
#pragma once

#include <cstdint>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "topspin/sim/aim.h"
#include "topspin/sim/launch.h"

namespace topspin::sim {

enum class Drill { kServe, kIPlay, kVPlay, kXPlay };

const char* to_string(Drill drill);
std::optional<Drill> parse_drill(const std::string& name);  // "serve", "i_play", "v_play", "x_play"
// The robot's goal points of the drill (Appendix C), cycled per robot stroke.
std::vector<Eigen::Vector2d> drill_goals(Drill drill);

struct HumanOpponentOptions {
  // The drill. Default I-play.
  Drill drill = Drill::kIPlay;
  // Probability that a stroke (or serve) carries topspin; otherwise backspin [-]. Default 0.5.
  double topspin_probability = 0.5;
  // Topspin and backspin magnitudes of rally strokes, uniform in [min, max] [rad/s].
  // Defaults topspin 40..150, backspin 30..110.
  double topspin_min = 40.0, topspin_max = 150.0;
  double backspin_min = 30.0, backspin_max = 110.0;
  // Sidespin and corkscrew scatter (1 sigma) [rad/s]. Defaults 10 and 5.
  double sidespin_sigma = 10.0;
  double corkscrew_sigma = 5.0;
  // Intended speed of topspin / backspin rally strokes [m/s] and its scatter (1 sigma).
  // Defaults 6.5, 5.0, 0.5.
  double topspin_speed = 6.5;
  double backspin_speed = 5.0;
  double speed_sigma = 0.5;
  // Placement on the robot's half: intended depth x [m] and scatter (1 sigma) of the
  // intended point [m]. Defaults 0.45, 0.10 (depth), 0.06 (lateral).
  double depth = 0.45;
  double depth_sigma = 0.10;
  double lateral_sigma = 0.06;
  // |y| of the side placements in V- and X-play [m]. Default 0.45.
  double side_offset = 0.45;
  // Execution error (1 sigma): elevation [rad], yaw [rad], speed (relative). Defaults 0.4 deg,
  // 0.8 deg, 2 %.
  double execution_elevation_sigma = 0.007;
  double execution_yaw_sigma = 0.014;
  double execution_speed_sigma = 0.02;
  // Serve: contact point behind the end line [m], its scatter (1 sigma, per axis) [m], the
  // intended landing point on the robot's half [m], speed [m/s], spin magnitude range [rad/s].
  // Defaults (2.90, 0.15, 0.28), 0.02, (0.55, 0), 6.0, 30..90: the DeepMind serve states have a
  // median contact height of 0.26 m and speed of about 5.4 m/s.
  Eigen::Vector3d serve_position{2.90, 0.15, 0.28};
  double serve_position_sigma = 0.02;
  Eigen::Vector2d serve_target{0.55, 0.0};
  double serve_speed = 6.0;
  double serve_spin_min = 30.0, serve_spin_max = 90.0;
  // Probability that a possible return is made at all [-]. Default 0.98.
  double success_probability = 0.98;
  // Balls struck farther out than this |y| [m] are not reached. Default 1.1.
  double reach_half_width = 1.1;
  // Extra pause before a serve [s]: the serve comes at the `earliest` time the world asks for
  // (the dead ball's time + WorldOptions::next_ball_delay) plus this. Default 0.
  double serve_pause = 0.0;
  // Number of serves, 0 = unlimited. Default 0.
  int max_serves = 0;
  std::uint64_t seed = 1;
  // Physics for aiming (must be the world's).
  TruthPhysicsOptions physics;
  SceneOptions scene;
  AimOptions aim;
};

class HumanOpponent final : public BallSource {
 public:
  // Throws std::invalid_argument for out-of-range options.
  explicit HumanOpponent(const HumanOpponentOptions& options);

  std::optional<LaunchEvent> next_ball(double earliest) override;
  bool plays_back() const override { return options_.drill != Drill::kServe; }
  std::optional<LaunchEvent> play_back(const domain::BallState& ball) override;

  const HumanOpponentOptions& options() const { return options_; }
  int serves() const { return serves_; }
  // Why the last play_back() returned no stroke ("success draw", "out of reach", the aim's
  // failure reason); empty after a stroke.
  const std::string& last_miss_reason() const { return last_miss_; }

 private:
  // The intended landing point of the next rally stroke (stroke index k within the rally).
  Eigen::Vector2d placement(const domain::BallState& ball);
  // Spin draw: (is topspin, spec).
  std::pair<bool, SpinSpec> draw_spin(double min_top, double max_top, double min_back, double max_back);
  std::optional<LaunchEvent> execute(const Eigen::Vector3d& start, double speed, const SpinSpec& spin,
                                     const Eigen::Vector2d& target, BouncePlan plan, double t);

  HumanOpponentOptions options_;
  Aimer aimer_;
  std::mt19937_64 rng_;
  int serves_ = 0;
  int stroke_in_rally_ = 0;
  int side_ = 1;  // V/X-play alternation
  std::string last_miss_;
};

}  // namespace topspin::sim
