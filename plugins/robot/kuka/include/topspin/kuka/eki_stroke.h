// The approximate-PTP stroke strategy for the EKI interface (dissertation ch. 4.5 and Appendix A
// 2.3, Tebbe et al. 2018): with EKI the KR C4 plans every motion itself, so the PC cannot command
// a velocity and cannot correct a motion at will. The strategy therefore
//   1. moves early: at `first_guess_lead_s` (400 ms) before the predicted hit it sends the first
//      guess of the hitting point (its preparation pose), approximated (C_PTP);
//   2. corrects: while the prediction improves it resends the guess when it moved more than
//      `min_correction_m`, at most `max_corrections` times ("reasonable precision with only two
//      to four corrections"; each correction costs time because the robot always completes half
//      of the current motion before it blends into the next target);
//   3. strokes: at `stroke_lead_s` (300 ms) before the hit it sends two positions that make the
//      robot pass the hitting point with roughly the wanted velocity:
//        kPreparationAndHit (Appendix A): a preparation pose behind the hitting point, then the
//          hitting point itself;
//        kBeforeAndAfter (ch. 4.5): one pose before and one after the hitting point along the
//          racket velocity, so the robot moves through it ("a heuristic computes two positions,
//          one before and one after the target position, so that the robot attains the target
//          velocity in between"); the distances scale with the wanted speed.
//      The first of the two is approximated, the second exact.
// As the dissertation reports, velocity control stays inaccurate (Table 4.9: 0.58 m/s reached
// for 1 m/s wanted); the parameters are the knobs.
//
// Consumes: stroke requests (the racket pose and velocity wanted at the hitting time, table frame,
//           SI) as the prediction is updated. Produces: decisions - which racket poses to send,
//           which approximated. Pure logic, no I/O; `to_joint_targets` maps the poses to joint
//           targets with the robot model's inverse kinematics for EkiClient::send().
#pragma once

#include <Eigen/Geometry>

#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "topspin/domain/robot_model.h"
#include "topspin/kuka/eki_client.h"
#include "topspin/kuka/eki_motion_model.h"

namespace topspin::kuka {

enum class VelocityHeuristic { kPreparationAndHit, kBeforeAndAfter };

struct ApproxPtpOptions {
  // Send the first guess this long before the predicted hit (s). Default 0.40 (Appendix A).
  double first_guess_lead_s = 0.40;
  // Send the stroke this long before the predicted hit (s). Default 0.30 (Appendix A).
  double stroke_lead_s = 0.30;
  // Corrections of the guess between the first guess and the stroke. Default 4 (ch. 4.5: 2-4).
  int max_corrections = 4;
  // A correction is sent only when the guessed point moved at least this far (m). Default 0.02.
  double min_correction_m = 0.02;
  VelocityHeuristic heuristic = VelocityHeuristic::kBeforeAndAfter;
  // kPreparationAndHit: the preparation pose lies |v| * preparation_time_s behind the hitting
  // point, at least min_offset_m. Default 0.15 s.
  double preparation_time_s = 0.15;
  // kBeforeAndAfter: the poses lie |v| * before_time_s before and |v| * after_time_s after the
  // hitting point along v, each at least min_offset_m. Defaults 0.10 s, 0.10 s.
  double before_time_s = 0.10;
  double after_time_s = 0.10;
  double min_offset_m = 0.05;
  // Table geometry for the "target inside the table" check: racket positions with x in
  // [0, table_length], |y| <= table_half_width and z below table_clearance_m are refused (m).
  double table_length = 2.74;
  double table_half_width = 0.7625;
  double table_clearance_m = 0.03;

  void validate() const;  // throws std::invalid_argument
};

struct StrokeRequest {
  double time_s = 0;      // now
  double hit_time_s = 0;  // predicted hitting time
  Eigen::Isometry3d racket_pose = Eigen::Isometry3d::Identity();  // tool in the table frame at the hit
  Eigen::Vector3d racket_velocity = Eigen::Vector3d::Zero();      // m/s, table frame
  // m/s, table frame: the ball's predicted velocity at the hit (zero when unknown, e.g. a motion
  // experiment). With it a prediction tells a racket early or late along the ball's path (it
  // still meets the ball, a little earlier or later) from one beside the path (it misses).
  Eigen::Vector3d ball_velocity = Eigen::Vector3d::Zero();
};

// The same stroke dt later along the ball's path: the hitting point and time move with the ball
// (ballistic: over a few hundredths of a second drag and the Magnus force move the ball far less
// than the racket's size), the racket's pose and velocity stay. `request` must carry the ball's
// velocity.
StrokeRequest later_along_ball_path(const StrokeRequest& request, double dt_s, const Eigen::Vector3d& gravity);

enum class StrokePhase { kIdle, kApproaching, kStrokeSent };

// Why the strategy refused a request (robot.InterfaceEvent carries it: append, never reorder).
enum class StrokeRefusal : int {
  kNone = 0,
  kNotFinite = 1,       // a time, the pose or the velocity is NaN or infinite
  kHitTimePassed = 2,   // the hitting time is not after the request's time
  kInsideTable = 3,     // a stroke pose lies inside the table (below table_clearance_m over it)
};

struct StrokeDecision {
  bool send = false;
  bool refused = false;   // the request was invalid (refusal says why, reason in words)
  StrokeRefusal refusal = StrokeRefusal::kNone;
  std::vector<Eigen::Isometry3d> poses;  // racket poses (tool in table), 1 or 2
  std::vector<bool> approximate;
  std::string reason;
};

class ApproxPtpStrategy {
 public:
  explicit ApproxPtpStrategy(ApproxPtpOptions options = {});

  // Call on every new prediction of the current ball.
  StrokeDecision update(const StrokeRequest& request);
  // Forget the ball (after the hit or a miss).
  void reset();

  StrokePhase phase() const { return phase_; }
  int corrections() const { return corrections_; }
  const ApproxPtpOptions& options() const { return options_; }

  // Why `request` cannot be served (kNone when it can; *why in words).
  StrokeRefusal refusal_for(const StrokeRequest& request, std::string* why) const { return check(request, why); }
  // The poses a stroke for `request` consists of (exposed for tests and experiments).
  std::vector<Eigen::Isometry3d> stroke_poses(const StrokeRequest& request) const;
  // The guess sent before the stroke: the first stroke pose.
  Eigen::Isometry3d guess_pose(const StrokeRequest& request) const;

 private:
  StrokeRefusal check(const StrokeRequest& request, std::string* why) const;

  ApproxPtpOptions options_;
  StrokePhase phase_ = StrokePhase::kIdle;
  int corrections_ = 0;
  Eigen::Vector3d last_sent_ = Eigen::Vector3d::Zero();
};

// The stroke found with the controller model instead of the two-pose heuristic: the joint
// targets of the stroke command (the first approximated, the second exact, each with its PTP
// velocity) are optimised so that the model's racket passes the hitting point at the hitting time
// with the wanted velocity and orientation (Levenberg-Marquardt on the model's prediction, from
// the heuristic's poses). The dissertation's further work: "identify better position sequences to
// achieve the specified velocity".
struct EkiStrokeOptimizerOptions {
  // Residual scales: an error of this size counts 1 (position m, velocity m/s, face normal rad,
  // rotation about the normal rad, joint change from the heuristic's targets rad).
  double position_scale_m = 0.002;
  double velocity_scale_mps = 0.02;
  double normal_scale_rad = 0.02;
  double roll_scale_rad = 0.3;
  double regularization_scale_rad = 1.0;
  // Iterations of Levenberg-Marquardt. Default 25.
  int max_iterations = 25;
  // Lowest PTP velocity (percent of the axis limits) the optimiser may choose per target.
  double min_velocity_percent = 5.0;
  // Targets stay this far inside the position limits (rad).
  double position_margin_rad = 0.02;
  // The solution is used only when the predicted racket passes within these of the target
  // (otherwise the heuristic's poses are sent).
  double accept_position_m = 0.02;
  double accept_velocity_mps = 0.3;
  double accept_normal_rad = 0.05;
  // Further starts when the heuristic's targets do not lead to an acceptable optimum: the two
  // poses |v| * before and |v| * after from the hitting point along the wanted velocity (s).
  std::vector<std::pair<double, double>> start_offsets_s = {{0.05, 0.05}, {0.15, 0.15}, {0.2, 0.05}, {0.05, 0.2}};

  void validate() const;  // throws std::invalid_argument
};

struct EkiStrokePrediction {
  double position_error_m = 0;    // racket centre to the target at the hitting time
  // The component of that error across the ball's path relative to the racket (the direction of
  // the ball's velocity minus the wanted racket velocity): how far from the face's centre the ball
  // meets it, whether a little early or late. The whole error without the ball's velocity.
  double across_path_error_m = 0;
  double velocity_error_mps = 0;  // racket velocity to the wanted one
  double normal_error_rad = 0;    // face normal to the wanted one
  bool collides = false;          // a predicted cycle up to the hit, or a target, comes closer than the margin to an obstacle
  std::string collision;          // which, when it does
};

struct EkiStrokePlan {
  std::vector<EkiJointTarget> targets;  // the stroke command (velocity percent rounded as on the wire)
  EkiStrokePrediction predicted;        // what the model predicts for them
  EkiStrokePrediction initial;          // ... and for the heuristic's targets it started from
  int iterations = 0;                   // Levenberg-Marquardt iterations, all starts together
  int starts = 0;                       // starts tried
  bool accepted = false;                // within the accept_* thresholds, no collision
};

// A strike from a preparation pose: the racket at the hitting point with the wanted velocity on
// the joint-space line through it (q_hit + s * J^-1 (v, 0)), a PTP from `preparation` at rest to
// `through` at the velocity percent that cruises at ds/dt = 1 (Appendix A's preparation pose and
// hit, with the distances and the velocity from the axis limits instead of fixed times).
struct EkiStrike {
  EkiJointTarget preparation;  // approximated
  EkiJointTarget through;      // exact, beyond the hitting point
  JointVector hit_q = JointVector::Zero();
};

class EkiStrokeOptimizer {
 public:
  EkiStrokeOptimizer(const domain::RobotModel& robot, EkiStrokeOptimizerOptions options, CollisionPredicate collides = {});

  // The stroke for `request` if it is sent at request.time_s to a controller in the state
  // `model` holds (advanced to request.time_s), optimised from `initial` (1 or 2 targets).
  EkiStrokePlan plan(const EkiMotionModel& model, const StrokeRequest& request,
                     const std::vector<EkiJointTarget>& initial) const;
  // The strike for a request (joints nearest q_near), `margin_s` of cruising before and after
  // the hitting point; nullopt when the point is unreachable, singular, or a pose breaks a
  // position limit or collides.
  std::optional<EkiStrike> strike(const StrokeRequest& request, const JointVector& q_near, double margin_s) const;
  // When the model's racket comes closest to the hitting point if `targets` are sent at
  // request.time_s (within horizon_s); infinity when the model has no cycle in that time.
  double pass_time(const EkiMotionModel& model, const StrokeRequest& request, const std::vector<EkiJointTarget>& targets,
                   double horizon_s) const;
  // Within every accept_* threshold and free of collisions.
  bool acceptable(const EkiStrokePrediction& prediction) const;
  // How far a prediction is from the wanted stroke, in units of the accept_* thresholds (a
  // collision adds 100): for choosing between two predictions.
  double score(const EkiStrokePrediction& prediction) const;
  // The model's prediction for `targets` sent at request.time_s.
  EkiStrokePrediction predict(const EkiMotionModel& model, const StrokeRequest& request,
                              const std::vector<EkiJointTarget>& targets) const;

 private:
  const domain::RobotModel& robot_;
  EkiStrokeOptimizerOptions options_;
  CollisionPredicate collides_;
};

// The targets of a command as the controller's program executes them (the percentages rounded
// as the wire encodes them), for EkiMotionModel::command.
std::vector<PtpProgramTarget> to_program_targets(const std::vector<EkiJointTarget>& targets);

// Joint targets for EkiClient::send() from racket poses, solving the inverse kinematics nearest
// `q_near` (each target seeds the next). nullopt and *why when a pose is unreachable.
std::optional<std::vector<EkiJointTarget>> to_joint_targets(const domain::RobotModel& model,
                                                            const std::vector<Eigen::Isometry3d>& racket_poses,
                                                            const std::vector<bool>& approximate,
                                                            const JointVector& q_near, std::string* why);

}  // namespace topspin::kuka
