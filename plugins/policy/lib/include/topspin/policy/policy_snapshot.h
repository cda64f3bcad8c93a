// PolicySnapshot: an immutable copy of a learner's networks, used to suggest strokes.
//
// Consumes: a ball state at hitting time and a goal (stroke_action.h).
// Produces: an action (yaw, pitch, speed), the critic's predicted outcome or reward, and the
//           gradient of the reward with respect to the action.
//
// A snapshot is plain C++ on Eigen (no libtorch): the training side (learner.h, libtorch)
// exports one after every update and hands it to the control loop (online_learner.h), which
// only ever reads it, so a suggestion never waits for training and never touches the tensors
// being trained. Suggestion (dissertation Appendix C, Algorithm 1, "select action" and
// "post-optimize"):
//   1. a0 = clamp_box(mu(s, g) + noise)          actor, exploration noise from the caller
//   2. APRG only: K gradient-ascent steps on the reward of the critic's output,
//        u <- clip(u + eta * dR(Q(s, u), g)/du, -1, 1),  u = the action in box units,
//      with step halving when a step does not increase R (so R never decreases).
//      The gradient comes from forward-mode automatic differentiation (ceres::Jet) through the
//      critic network and the reward; the training side's gradients come from libtorch's
//      autograd, and the tests check that both agree.
//   PRG, DDPG and TD3 use step 1 only.
//
// Normalisation (documented in docs/learning.md): networks see the state as (s - mean) / scale
// with the buffer's statistics frozen at the end of the warm-up; goals relative to the goal
// region's centre and half-width; actions in box units u in [-1, 1]^3 (the actor's output is
// tanh(z + atanh(u_safe)), so an untrained actor starts at the safe action); the critic's
// outputs in units of the warm-up outcomes' (or rewards') mean and standard deviation.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "topspin/policy/stroke_action.h"

namespace topspin::policy {

// The networks' smooth goal distance sqrt(|g - q_xy|^2 + eps) [m] (eps in m^2): the reward's
// gradient stays finite at the goal. Used by training and by post-optimisation alike.
inline constexpr double kGoalDistanceEpsilon = 1e-6;

enum class Algorithm { kAprg, kPrg, kDdpg, kTd3 };
std::string to_string(Algorithm a);              // "aprg", "prg", "ddpg", "td3"
Algorithm algorithm_from_string(const std::string& name);  // throws std::invalid_argument
// True when the critic predicts the reward parameters (APRG, PRG), false when it predicts the
// reward itself (DDPG, TD3).
inline bool parametrized_reward(Algorithm a) { return a == Algorithm::kAprg || a == Algorithm::kPrg; }

enum class Activation { kTanh, kRelu, kElu };
std::string to_string(Activation a);
Activation activation_from_string(const std::string& name);  // throws std::invalid_argument

struct DenseLayer {
  Eigen::MatrixXd weight;  // out x in
  Eigen::VectorXd bias;    // out
};

// A multilayer perceptron: hidden layers with `activation`, linear output layer.
struct Mlp {
  std::vector<DenseLayer> layers;
  Activation activation = Activation::kTanh;
  int input_size() const { return layers.empty() ? 0 : static_cast<int>(layers.front().weight.cols()); }
  int output_size() const { return layers.empty() ? 0 : static_cast<int>(layers.back().weight.rows()); }
  Eigen::VectorXd forward(const Eigen::VectorXd& x) const;
};

struct Normalizer {
  Eigen::VectorXd mean;
  Eigen::VectorXd scale;  // > 0
  Eigen::VectorXd normalize(const Eigen::VectorXd& x) const {
    return ((x - mean).array() / scale.array()).matrix();
  }
  Eigen::VectorXd denormalize(const Eigen::VectorXd& z) const {
    return (z.array() * scale.array()).matrix() + mean;
  }
};

struct PolicySnapshot {
  Algorithm algorithm = Algorithm::kAprg;
  ActionBox box;
  double height_weight = 0.1;      // alpha of the reward
  int post_opt_steps = 0;          // K (APRG)
  double post_opt_step = 0.05;     // eta, in box units per metre of reward gradient
  Normalizer state_norm;           // 9
  Normalizer goal_norm;            // 2
  Normalizer target_norm;          // critic outputs: 3 (APRG, PRG) or 1 (DDPG, TD3)
  // The critics' action input: box units u, standardised (u - mean) / scale. Identity (mean 0,
  // scale 1: the critic sees box units) unless LearnerOptions::normalize_actions.
  Normalizer action_norm{Eigen::VectorXd::Zero(kActionDim), Eigen::VectorXd::Ones(kActionDim)};
  ActionVector actor_offset = ActionVector::Zero();  // atanh(u_safe)
  Mlp actor;                       // [state_n, goal_n] -> z (3)
  std::vector<Mlp> critics;        // APRG/PRG: [state_n, u_n] -> outcome_n; DDPG/TD3: [state_n, goal_n, u_n] -> reward_n
                                   // (u_n = action_norm.normalize(u)); APRG/PRG: an ensemble, mean used
  std::int64_t updates = 0;        // training steps behind these weights; 0 = untrained
  std::int64_t episodes = 0;       // episodes in the buffer when exported

  bool trained() const { return updates > 0; }

  // mu(s, g): the actor's action (inside the box).
  ActionVector actor_action(const StateVector& state, const GoalVector& goal) const;
  // The full suggestion: clamp(mu(s, g) + noise), then post-optimisation for APRG.
  ActionVector suggest(const StateVector& state, const GoalVector& goal,
                       const ActionVector& noise = ActionVector::Zero()) const;
  // Post-optimisation from a0 (clamped into the box first); returns a0 unchanged for K = 0 or
  // when the critic does not predict the reward parameters.
  ActionVector post_optimize(const StateVector& state, const GoalVector& goal, const ActionVector& a0) const;

  // The critic's view. predicted_outcome: APRG/PRG only (throws std::logic_error otherwise).
  OutcomeVector predicted_outcome(const StateVector& state, const ActionVector& action) const;
  double predicted_reward(const StateVector& state, const GoalVector& goal, const ActionVector& action) const;
  // dR/du at `action` (u = box units), by forward-mode automatic differentiation.
  Eigen::Vector3d reward_gradient_unit(const StateVector& state, const GoalVector& goal,
                                       const ActionVector& action, double* reward = nullptr) const;

  // Throws std::invalid_argument when sizes do not fit together or a number is not finite.
  void validate() const;
};

}  // namespace topspin::policy
