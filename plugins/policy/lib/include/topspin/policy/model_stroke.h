// ModelStroke: the racket orientation that sends the ball to a target point, found by inverting a
// physical model of the return (racket rebound + flight), instead of a hand-made rule.
//
// Consumes: the predicted ball state at hitting time (position, velocity, spin: a StateVector),
//           a target point on the opponent's half, ModelStrokeOptions.
// Produces: a stroke action (stroke_action.h: yaw, pitch, speed) and the roll, as HeuristicStroke
//           does, plus the model's predicted landing point, its error to the target and whether the
//           predicted return clears the net.
//
// Why: the heuristic of Appendix B VI sets the pitch from the ball's y spin alone. In the
// closed-loop rally a backspin ball that rises fast off the table needs a different face angle
// than one that falls on the racket, and the heuristic cannot tell them apart (docs/rally.md).
// The incoming velocity and the spin both enter the rebound (domain/racket_rebound.h), so the
// model chooses the angle for the ball actually coming.
//
// Method. The racket moves with velocity speed * (1, 0, 0) at the hit (as the heuristic's, so the
// robot side's checks are the same); its face normal n(yaw, pitch) is stroke_action.h's. The
// return is predicted by the rebound model and the flight model of eq. 3.1 (RK4, step `step`) to
// the table plane; a return that does not clear the net by `net_clearance` counts as landing at
// the net. Search: a scan of the pitch range at the mirror-law yaw (0.5 * the direction to the
// target, as the heuristic) picks the start that clears the net with the best score, landing
// error + height_weight * height halfway (the flat return rather than the lob), then damped Gauss-Newton iterations on (yaw, pitch) with a finite-difference Jacobian
// bring the landing point to the target. Each candidate speed of `speeds` is solved; the result
// with the smallest landing error wins (ties: the earlier speed). Cost: ~40-60 predicted
// flights per call (benchmarks/policy: model_stroke).
//
// Parameters that matter: the rubber (restitution, friction, tangential restitution) and the flight
// constants (k_d, k_m, gravity): the model is only as good as their calibration; `speeds`.
// Bad input: a non-finite state gives ok = false with a reason; angles stay inside the ranges.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "topspin/domain/ball_flight_model.h"
#include "topspin/domain/racket_rebound.h"
#include "topspin/domain/table.h"
#include "topspin/policy/stroke_action.h"

namespace topspin::policy {

struct ModelStrokeOptions {
  // Target point (x, y) on the opponent's half [m]. Default (2.4, 0).
  GoalVector target = GoalVector(2.4, 0.0);
  // Racket speeds toward the opponent (+x) to try [m/s]. Default {1.2}.
  std::vector<double> speeds = {1.2};
  // How one of several speeds is chosen. kNearest: the speed whose return lands nearest the
  // target. kFirstOnTarget: `speeds` is an order of preference, the first whose return lands
  // within `tolerance` of the target wins (the nearest when none does). Why the second: when two
  // speeds both reach the target their residual errors differ by a millimetre or less, and
  // kNearest then flips between them from one prediction to the next; every flip moves the stroke
  // the robot is preparing (with EKI, each one a new preparation pose). Default kNearest.
  enum class SpeedChoice { kNearest, kFirstOnTarget };
  SpeedChoice speed_choice = SpeedChoice::kNearest;
  // Rubber model of the racket's hitting face. Defaults: domain/racket_rebound.h.
  domain::RacketReboundOptions rubber;
  // Flight model of the return (eq. 3.1). Set k_d / k_m / gravity to the calibrated values the
  // estimator uses. Default: domain defaults.
  domain::BallPhysicsOptions flight;
  // Table geometry (net, halves).
  domain::TableGeometry table;
  // Required distance of the ball's bottom above the net's top edge [m]. Default 0.02.
  double net_clearance = 0.02;
  // Ranges of the face angles [rad]. Defaults: yaw +-40 deg, pitch -60 .. +45 deg.
  double yaw_min = -0.6981317007977318, yaw_max = 0.6981317007977318;
  double pitch_min = -1.0471975511965976, pitch_max = 0.7853981633974483;
  // Weight of the return's height halfway in the start's score, error + weight * height [-]
  // (the reward's alpha, Appendix C): of the two angles that reach the target, the flat return
  // is chosen over the lob. Default 0.3.
  double height_weight = 0.3;
  // Pitch scan step for the start [rad]. Default 3 deg.
  double scan_step = 0.05235987755982988;
  // Gauss-Newton iterations and the landing tolerance [m]. Defaults 8 and 0.005.
  int max_iterations = 8;
  double tolerance = 0.005;
  // RK4 step of the predicted return [s]. Default 0.004.
  double step = 0.004;
  // Roll (x angle) as a linear function of the hitting point's y. Default 0.
  RollFromY roll;
  // A ball that crosses the hitting plane lower than min_hit_height [m] above the table while
  // still rising is met later along its flight (nearer the robot), at the first point where it
  // is that high, at most max_hit_delay [s] after the plane (then the latest point): the racket
  // and forearm would meet the table for a ball that low (docs/rally.md). Defaults 0 (off) and
  // 0.06 s.
  double min_hit_height = 0.0;
  double max_hit_delay = 0.06;
  // Hysteresis of that choice within one flight [m], in [0, 0.2]: a stroke met later stays that
  // much later until the ball's height at the plane reaches min_hit_height + band; one met at the
  // plane moves later only below min_hit_height - band (later_hit's previous_delay). Why: a ball
  // near its apex at the plane flips between the plane and a point 0.1-0.2 m nearer the robot as
  // the prediction's height wavers around min_hit_height, and each flip gives the robot a new
  // trajectory (serve drill: the strokes that ended late and in the net). Default 0 (off).
  double min_hit_height_band = 0.0;
  // Throws std::invalid_argument naming the field.
  void validate() const;
};

// The model's prediction of one return.
struct ReturnPrediction {
  bool ok = false;                     // the rebound happened and the ball came down
  bool clears_net = false;
  Eigen::Vector2d landing = Eigen::Vector2d::Zero();  // m, where the ball centre reaches one radius above the table plane
  double height_halfway = 0;           // m, as the referee defines it
};

// Predicted return of the ball `state` hit with `action`.
ReturnPrediction predict_return(const StateVector& state, const ActionVector& action, const ModelStrokeOptions& options);

struct ModelStrokeResult {
  bool ok = false;                  // false: see reason; action then holds the heuristic start
  ActionVector action = ActionVector::Zero();
  double roll = 0;
  ReturnPrediction predicted;       // of the chosen action
  double error = 0;                 // m, |landing - target| (the net counts as landing at the net)
  int iterations = 0;
  std::string reason;
};

ModelStrokeResult model_stroke(const StateVector& state, const ModelStrokeOptions& options);

// The hitting state by the min_hit_height rule: `state` itself (delay 0) if the ball is high
// enough, falling, or the rule is off; else the ball `delay` seconds later by the flight model.
// previous_delay: the delay of the same flight's stroke at its previous prediction, if any; with
// min_hit_height_band > 0 the choice between the plane and a later point is kept inside the band
// (a kept later point keeps its previous delay).
struct LaterHit {
  StateVector state = StateVector::Zero();
  double delay = 0;  // s after the plane crossing
};
LaterHit later_hit(const StateVector& state, const ModelStrokeOptions& options,
                   std::optional<double> previous_delay = std::nullopt);

// The ball `delay` seconds after `state` by the options' flight model (RK4 steps of
// options.step, no bounce); not finite if the integration is not.
StateVector flight_state_after(const StateVector& state, double delay, const ModelStrokeOptions& options);

}  // namespace topspin::policy
