// PaperSimulation: the one-step simulation of the ICRA 2021 paper (dissertation Appendix C,
// section IV-A), with a distribution of human-like incoming balls.
//
// Consumes: an action (stroke_action.h) for each Situation it produced.
// Produces: Situations (ball state at hitting time + goal) and StrokeResults (landing point on
//           the table plane, height halfway, net and half-of-table flags).
//
// Physics (section IV-A):
//   flight        eq. (1) of the paper = dissertation eq. 3.1, integrated with RK4 (the domain
//                 BallFlightModel, step 1 ms), spin constant in flight;
//   table bounce  elastic: v_z' = -v_z, everything else kept (the paper's model; set
//                 IncomingBallOptions::table_bounce to the default BounceOptions for eq. 3.8);
//   racket bounce elastic along the face normal n, the racket much heavier than the ball:
//                 (T v_b)'_z = 2 (T v_r)_z - (T v_b)_z, i.e. v_b' = v_b - 2 ((v_b - v_r).n) n
//                 (racket_restitution e generalises the 2 to 1 + e); tangential velocity and
//                 spin are kept (no rubber friction: "the bounce models are oversimplified").
//   landing       the first time the ball centre comes down to one radius above the table
//                 plane (extended beyond the table's edges, so that every return has a
//                 landing point); the net is checked on the way (over_net).
//   height        the ball centre's height above the table where its horizontal distance from
//                 the hitting point is half that of the landing point (the referee's
//                 definition, plugins/sim/lib referee.h).
//
// Incoming balls (IncomingBallGenerator): human-like strokes from the opponent's side toward
// the robot's half. Each ball draws a stroke kind (topspin drive, backspin push, sidespin), a
// launch point behind the opponent's end line, a first-bounce point on the robot's half, a
// horizontal speed and a spin from the kind's ranges; the launch velocity is aimed at the
// bounce point by shooting (bisection on v_z, one heading correction for the Magnus drift),
// then the flight is predicted to the hitting plane x = 0.1 m with the domain predictor
// (ball_prediction.h). Balls that hit the net, miss the table or arrive outside the reachable
// height band are drawn again. Spin ranges follow the trajectory-fit medians of dissertation
// Table 4.5 (rev/s converted to rad/s; topspin w_y < 0 for a ball flying toward -x); speeds
// are those of cooperative human play (3-7 m/s horizontal).
//
// Noise (defaults zero, as in the paper's simulation): Gaussian noise on the state the policy
// sees (prediction error) and on the executed action (robot tracking error).
#pragma once

#include <random>
#include <string>
#include <vector>

#include "topspin/domain/ball_physics.h"
#include "topspin/policy/environment.h"

namespace topspin::policy {

// One kind of human stroke.
struct StrokeKind {
  std::string label;
  double weight = 1.0;                                      // relative probability, >= 0
  double speed_min = 4.0, speed_max = 6.0;                  // horizontal launch speed, m/s
  Eigen::Vector3d spin_min = Eigen::Vector3d::Zero();       // rad/s, per component (uniform)
  Eigen::Vector3d spin_max = Eigen::Vector3d::Zero();
  bool mirror_spin_z = false;  // draw the sign of w_z (and w_x) at random (both sidespin sides)
};

// The rally strokes of the default distribution: topspin drives and backspin pushes mixed
// (the human opponent of the rally), spins from dissertation Table 4.5 (their
// sidespin components included).
std::vector<StrokeKind> default_human_strokes();
// A sidespin stroke (Table 4.5's sidespin rows, both sides), for harder distributions
// (`--env strokes=topspin,backspin,sidespin`).
StrokeKind sidespin_stroke();
// Stroke kinds by name: "topspin", "backspin", "sidespin". Throws std::invalid_argument.
StrokeKind stroke_kind(const std::string& name);

struct IncomingBallOptions {
  // Stroke kinds to draw from. Default default_human_strokes().
  std::vector<StrokeKind> kinds = default_human_strokes();
  // Launch point (the opponent's racket at contact) box [m]. Default x 2.9-3.3 (behind the
  // opponent's end line), y -0.5-0.5, z 0.10-0.40 above the table.
  Eigen::Vector3d launch_min = Eigen::Vector3d(2.9, -0.5, 0.10);
  Eigen::Vector3d launch_max = Eigen::Vector3d(3.3, 0.5, 0.40);
  // First bounce on the robot's half [m]. Default x 0.35-1.05, y -0.55-0.55.
  Eigen::Vector2d bounce_min = Eigen::Vector2d(0.35, -0.55);
  Eigen::Vector2d bounce_max = Eigen::Vector2d(1.05, 0.55);
  // Table bounce of the incoming ball. Default elastic (the paper): v_z' = -v_z.
  domain::BounceOptions table_bounce = elastic_bounce();
  // Hitting plane [m]. Default 0.1 (dissertation ch. 3.2).
  double plane_x = domain::kDefaultHittingPlaneX;
  // Accepted ball centre height above the table at the hitting plane [m]. Default 0.08-0.70.
  double min_hit_height = 0.08;
  double max_hit_height = 0.70;
  // Accepted |y| at the hitting plane [m]. Default 0.75.
  double max_abs_hit_y = 0.75;
  // Draws per ball before giving up with std::runtime_error. Default 500.
  int max_attempts = 500;

  static domain::BounceOptions elastic_bounce();
  void validate() const;  // throws std::invalid_argument naming the field
};

struct IncomingBall {
  std::string label;
  domain::BallState launch;   // at the opponent's racket, t = 0
  domain::BallState bounce;   // just after the bounce on the robot's half
  domain::BallState hit;      // at the hitting plane (t = flight time)
};

class IncomingBallGenerator {
 public:
  explicit IncomingBallGenerator(IncomingBallOptions options = {},
                                 domain::BallPhysicsOptions physics = {});
  IncomingBall sample(std::mt19937_64& rng) const;
  const IncomingBallOptions& options() const { return options_; }

 private:
  double first_contact_x(const domain::BallState& s) const;
  IncomingBallOptions options_;
  domain::BallFlightModel model_;
  double total_weight_ = 0;
};

struct ReturnFlightOptions {
  // Integration step [s]. Default 1 ms.
  double step = 1e-3;
  // Longest return flight [s]; beyond it the stroke fails. Default 3.
  double max_duration = 3.0;
  // Racket coefficient of restitution e along the normal. Default 1 (elastic, the paper).
  double racket_restitution = 1.0;
  domain::TableGeometry table;
};

// The racket bounce and the return flight of section IV-A, for a racket of face normal
// `normal` (unit) moving with `racket_velocity` at the hit. Never throws on bad numbers: a
// non-finite input, a ball not moving into the face, or no landing within max_duration give
// StrokeStatus::kFailed with a note.
StrokeResult simulate_return(const domain::BallFlightModel& model, const domain::BallState& at_hit,
                             const Eigen::Vector3d& normal, const Eigen::Vector3d& racket_velocity,
                             const ReturnFlightOptions& options = {});

struct PaperSimulationOptions {
  domain::BallPhysicsOptions physics;
  IncomingBallOptions incoming;
  ReturnFlightOptions flight;
  // Goals are drawn uniformly from this region (a single point gives a fixed goal).
  GoalRegion goals;
  // Standard deviation of the noise on the state the policy sees: position [m], velocity
  // [m/s], spin [rad/s]. Default 0 (the paper's simulation is noise-free).
  double state_noise_position = 0;
  double state_noise_velocity = 0;
  double state_noise_spin = 0;
  // Standard deviation of the execution noise on (yaw [rad], pitch [rad], speed [m/s]).
  // Default 0.
  ActionVector action_noise = ActionVector::Zero();
};

class PaperSimulation final : public OneStepEnvironment {
 public:
  explicit PaperSimulation(PaperSimulationOptions options = {});
  Situation next(std::mt19937_64& rng) override;
  StrokeResult execute(const Situation& situation, const ActionVector& action, std::mt19937_64& rng) override;
  std::string name() const override { return "paper-simulation"; }
  const PaperSimulationOptions& options() const { return options_; }
  const domain::BallFlightModel& model() const { return model_; }
  const IncomingBallGenerator& incoming_sampler() const { return incoming_; }

 private:
  PaperSimulationOptions options_;
  domain::BallFlightModel model_;
  IncomingBallGenerator incoming_;
};

}  // namespace topspin::policy
