// Referee: scores the robot's strokes from the world's events (pure logic, no physics).
//
// Consumes: WorldEvents in time order (world.h / events.h) and, for the height halfway, the
// truth samples after each racket hit (TruthSample, optional: without them the height and the
// reward are not reported).
// Produces: one StrokeRecord per robot stroke and a RefereeSummary with the keys of the rally
// summary: strokes, hits, returns, hit_rate, return_rate, error_to_target_mean_mm,
// error_to_target_median_mm, longest_rally.
//
// Rules (ITTF Handbook 2.5-2.10, applied to the robot):
//  - A ball counts as a robot stroke when it reached the robot legally: a serve after one
//    bounce on the server's half and then one on the robot's half; a rally stroke or a ball
//    machine ball after its first bounce, on the robot's half. Balls that do not (into the
//    net, long, wide, a serve missing the server's half) are the opponent's errors and no
//    robot stroke. A racket contact before the ball bounced on the robot's half is a volley:
//    a robot stroke, hit, not returned.
//  - Hit: the racket touched the ball. Returned: after the hit, the ball's first table
//    contact is on the opponent's half (touching the net cord on the way is allowed). First
//    contact on the robot's own half, no table contact (long, wide, net mesh), a second
//    racket contact, or no hit at all: not returned.
//  - Landing point: the first table contact after the hit (wherever it is). Error to target:
//    distance of the landing point from the goal (the drill's goal for this stroke; goals
//    cycle per robot stroke within a rally, e.g. X-play's two); the summary's error
//    statistics are over returns only. Height halfway: the
//    ball centre's height above the table surface where its horizontal distance from the hit
//    point is half that of the landing point; reward r = -|g_t - g_a| - alpha h (Appendix C,
//    section III-B; alpha is not printed there, our default is 0.1).
//  - Rally: from a new ball (serve, machine ball, dataset launch) until the ball is dead; its
//    length is the number of robot returns in it; longest_rally is the longest.
// Totals with no stroke give rates of 0 and no error statistics (std::nullopt), never NaN.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "topspin/domain/table.h"
#include "topspin/sim/events.h"

namespace topspin::sim {

struct RefereeOptions {
  // The robot's goal points on the opponent's half [m], cycled per robot stroke in a rally.
  // Default {(2.4, 0)} (I-play).
  std::vector<Eigen::Vector2d> goals{Eigen::Vector2d(2.4, 0.0)};
  // alpha of the reward r = -|g_t - g_a| - alpha h [-]. Default 0.1.
  double height_weight = 0.1;
  domain::TableGeometry table;
};

enum class StrokeResult {
  kReturned,     // legal return onto the opponent's half
  kMissed,       // no racket contact
  kOwnHalf,      // first table contact after the hit on the robot's half
  kOut,          // no table contact after the hit (long, wide, or stopped by the net mesh)
  kNet,          // stopped by the net (mesh contact) without reaching the opponent's half
  kVolley,       // hit before the ball bounced on the robot's half
  kDoubleHit,    // a second racket contact
};
const char* to_string(StrokeResult result);

struct StrokeRecord {
  int rally = 0;
  int index_in_rally = 0;        // 1 for the robot's first stroke of the rally
  std::string incoming_label;    // label of the incoming launch
  double incoming_time = 0.0;    // s, its launch time
  bool hit = false;
  bool returned = false;
  StrokeResult result = StrokeResult::kMissed;
  double hit_time = 0.0;                                     // s
  Eigen::Vector3d hit_position = Eigen::Vector3d::Zero();    // m, ball centre at the contact
  Eigen::Vector3d velocity_after = Eigen::Vector3d::Zero();  // m/s
  Eigen::Vector3d spin_before = Eigen::Vector3d::Zero();     // rad/s, incoming spin at the hit
  std::string face;                                          // "red"/"black"
  std::optional<Eigen::Vector2d> landing;                    // m, first table contact after the hit
  double landing_time = 0.0;                                 // s
  Eigen::Vector2d goal = Eigen::Vector2d::Zero();            // m
  std::optional<double> error_to_goal;                       // m, any landing
  std::optional<double> height_halfway;                      // m, needs samples
  std::optional<double> reward;                              // needs the height
};

struct RefereeSummary {
  int strokes = 0;
  int hits = 0;
  int returns = 0;
  double hit_rate = 0.0;     // hits / strokes (0 without strokes)
  double return_rate = 0.0;  // returns / strokes
  std::optional<double> error_to_target_mean_mm;
  std::optional<double> error_to_target_median_mm;
  int longest_rally = 0;     // most robot returns in one rally
  int rallies = 0;           // new balls seen
};

class Referee {
 public:
  explicit Referee(const RefereeOptions& options = {});

  void on_event(const WorldEvent& event);
  void on_sample(const TruthSample& sample);
  // Closes a stroke still open (e.g. at the end of a run): a hit without a landing yet counts
  // as not returned (kOut), an unplayed legal ball as missed.
  void finish();

  const std::vector<StrokeRecord>& strokes() const { return strokes_; }
  RefereeSummary summary() const;
  const RefereeOptions& options() const { return options_; }

 private:
  enum class Phase {
    kIdle,            // no ball for the robot
    kIncoming,        // launched by the opponent, not yet legal for the robot
    kAwaitingRobot,   // bounced legally on the robot's half: the robot must hit
    kAfterHit,        // the robot hit: waiting for the first table contact
  };
  void open_stroke(const WorldEvent& event);
  void close_stroke(StrokeResult result);
  void land(const WorldEvent& event);

  RefereeOptions options_;
  Phase phase_ = Phase::kIdle;
  LaunchKind incoming_kind_ = LaunchKind::kBallMachine;
  std::string incoming_label_;
  double incoming_time_ = 0.0;
  int server_bounces_ = 0;
  bool saw_net_after_hit_ = false;
  int rally_ = 0;
  int rally_strokes_ = 0;   // robot strokes in the current rally
  int rally_returns_ = 0;
  int longest_rally_ = 0;
  int rallies_ = 0;
  StrokeRecord open_;
  bool has_open_ = false;
  std::vector<Eigen::Vector3d> after_hit_path_;
  std::vector<StrokeRecord> strokes_;
};

}  // namespace topspin::sim
