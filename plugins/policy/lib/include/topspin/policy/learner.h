// Learner: APRG (and PRG, DDPG, TD3 in the same framework) for the one-step stroke problem.
//
// Consumes: transitions (state, goal, action, outcome or failure) and training requests.
// Produces: PolicySnapshots (policy_snapshot.h) to suggest strokes with; saved policy files.
//
// Algorithms (dissertation Appendix C, section V and Algorithm 1; Lillicrap et al. 2016 for
// DDPG; Fujimoto et al. 2018 for TD3), all one-step (gamma plays no role, so there are no
// bootstrapped targets and no target networks):
//   APRG  critic Q(s, a) -> reward parameters q = (landing x, y, height h), L2 loss on the
//         observed parameters; actor mu(s, g) trained by gradient ascent on
//         R(Q(s, mu(s, g)), g) = -|g - q_xy| - alpha h with the critic fixed; each executed
//         action post-optimised by gradient steps on R(Q(s, a), g) (policy_snapshot.h).
//         Because Q does not depend on the goal, the actor is trained on the stored goals and,
//         with probability goal_resample, on goals drawn afresh from the goal region (the
//         critic answers for any goal; the paper's "parameters independent of the target").
//   PRG   APRG without post-optimisation.
//   DDPG  critic Q(s, g, a) -> reward r (L2 loss), actor maximises Q(s, g, mu(s, g)).
//   TD3   DDPG with two critics (each trained on r) and the actor updated every
//         policy_delay critic steps on the first critic; target policy smoothing and the
//         clipped double-Q target need a bootstrapped target and have no one-step meaning.
// Warm-up (Algorithm 1, section V-C): the first warmup_episodes actions are the safe action
// plus Gaussian noise (warmup_noise); no training before the warm-up is complete. After it,
// each episode's action is mu(s, g) + N(0, explore_noise) (then post-optimised for APRG), and
// train() runs train_steps minibatch updates (critic, then actor) on the replay buffer.
// A failed stroke (missed, refused by the robot layer, no landing) is stored with the
// pseudo-outcome failure_outcome(state): landing point = the hitting point's (x, y), height 0,
// i.e. "the ball stayed at the robot": the critic learns that the action's region is bad, so
// the actor moves away from it.
//
// Inputs of the networks: the state standardised with the warm-up's statistics, the goal
// relative to the goal region, the critics' action input standardised with the warm-up
// actions' statistics (normalize_actions); the critics' targets standardised too. APRG and
// PRG average an ensemble of critic_ensemble critics (one batched network).
//
// Automatic differentiation: libtorch (double precision, CPU). Weight initialisation, minibatch
// sampling and goal resampling use the learner's own std::mt19937_64 (seeded from `seed`), not
// torch's global generator, so two learners with one seed train bit-identically on one thread.
// Call torch's set_num_threads(1) (set_torch_threads below) for reproducible results.
//
// Thread safety: a Learner is used by one thread at a time; its snapshots may be read by any
// thread.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "topspin/policy/policy_file.h"
#include "topspin/policy/policy_snapshot.h"
#include "topspin/policy/stroke_action.h"

namespace topspin::policy {

struct LearnerOptions {
  // Which algorithm. Default APRG.
  Algorithm algorithm = Algorithm::kAprg;
  // Hidden layer widths of the critic(s) and of the actor. Default {64, 64} each.
  std::vector<int> critic_hidden{64, 64};
  std::vector<int> actor_hidden{64, 64};
  // APRG, PRG: number of critics in the ensemble [-], 1-16. Default 3. Each member is
  // initialised from its own seed and trained on the same minibatches (one batched network,
  // so 3 members cost about 1.5 single critics); the actor, the post-optimisation and
  // predicted_outcome use the members' mean prediction. Why: after 200 episodes the goal
  // error is the critic's error in the predicted landing point (post-optimisation drives the
  // prediction onto the goal; a true-simulator search from the same action reaches 4 mm), and
  // averaging independently initialised regressors lowers its variance (docs/learning.md
  // section 6: 40.4 -> 36.9 mm on seeds 1-5, 38.4 -> 33.0 mm on seeds 6-10).
  // DDPG has one critic, TD3 two (their own rule); the option is ignored for them.
  int critic_ensemble = 3;
  // Hidden activation. Default ELU (smooth enough for the actor and post-optimisation, which
  // follow the critic's gradient with respect to the action; it generalised best from 200
  // episodes, docs/learning.md).
  Activation activation = Activation::kElu;
  // Adam learning rates of critic(s) and actor [-]. Defaults 6e-3 and 1e-3.
  double critic_lr = 6e-3;
  double actor_lr = 1e-3;
  // Learning-rate schedule of critic(s) and actor: after the warm-up both rates are multiplied
  // by max(lr_min_fraction, 0.5^(e / lr_half_life)), e = episodes since the warm-up ended.
  // lr_half_life [episodes], 0 = constant rates (the default); lr_min_fraction [-] in (0, 1],
  // default 0.1 (online learning never stops adapting).
  double lr_half_life = 0;
  double lr_min_fraction = 0.1;
  // APRG, PRG: weights of the critic's squared errors of the standardised landing x, landing
  // y and height [-]. Default (1, 1, 1).
  Eigen::Vector3d outcome_loss_weights = Eigen::Vector3d(1.0, 1.0, 1.0);
  // L2 weight decay of the critic(s) [-]. Default 0.
  double critic_weight_decay = 0.0;
  // Standardise the critics' action input with the mean and standard deviation (box units,
  // floor 0.01) of the warm-up's actions, frozen with the state's normalisation. Default true.
  // false: the critic sees box units u in [-1, 1], where the warm-up's actions have a standard
  // deviation of only 0.11-0.22 while the standardised state has 1: the input the outcome
  // depends on most is the smallest one (docs/learning.md section 6: 43.5 -> 40.4 mm on
  // seeds 1-5, 41.1 -> 38.4 mm on seeds 6-10). The post-optimisation still steps in box units.
  bool normalize_actions = true;
  // Minibatch size (capped at the buffer size). Default 64.
  int batch_size = 64;
  // Minibatch updates per train() call (one call per episode after the warm-up). Default 30:
  // more steps learn faster but make an update slower than the time between two balls allows
  // (the trade-off is measured in docs/learning.md sections 6 and 8).
  int train_steps = 30;
  // Episodes of the warm-up phase (safe action + noise, no training). Default 30 (the paper).
  int warmup_episodes = 30;
  // The safe box every action is clamped into.
  ActionBox box;
  // The safe action of the warm-up (yaw [rad], pitch [rad], speed [m/s]). Default
  // (0, 0, 1.2 m/s): a vertical racket moving toward the opponent at about the heuristic's
  // speed (Appendix B VI), the fixed action with the most returns in the default simulation
  // (about 40 %: no fixed action returns most of its balls, docs/learning.md).
  ActionVector safe_action = ActionVector(0.0, 0.0, 1.2);
  // Standard deviations of the warm-up noise and of the exploration noise after it
  // (yaw [rad], pitch [rad], speed [m/s]). Defaults (6 deg, 6 deg, 0.3 m/s) and
  // (0.5 deg, 0.5 deg, 0.03 m/s).
  ActionVector warmup_noise = ActionVector(0.10471975511965977, 0.10471975511965977, 0.3);
  ActionVector explore_noise = ActionVector(0.008726646259971648, 0.008726646259971648, 0.03);
  // Post-optimisation (APRG): gradient steps K and the first step size eta [box units per
  // metre of reward gradient]. Defaults 12 and 0.05.
  int post_opt_steps = 12;
  double post_opt_step = 0.05;
  // alpha of the reward r = -|g - q_xy| - alpha h [-]. Default 0.1 (the referee's default).
  double height_weight = 0.1;
  // Goals of the task (normalisation, and the actor's resampled training goals).
  GoalRegion goal_region;
  // Probability that an actor training sample gets a goal drawn from goal_region instead of its
  // stored goal (APRG, PRG). Default 0.5.
  double goal_resample = 0.5;
  // TD3: critic updates per actor update. Default 2.
  int policy_delay = 2;
  // Replay buffer capacity (oldest transitions are overwritten). Default 100000.
  int buffer_capacity = 100000;
  // Seed of weight initialisation, minibatches and goal resampling. Default 1.
  std::uint64_t seed = 1;

  // Throws std::invalid_argument naming the field.
  void validate() const;
};

// Defaults for each algorithm: one shared configuration (APRG's; the baselines use it too),
// with post-optimisation only for APRG and goal resampling only for APRG/PRG. Section 6 of
// docs/learning.md gives the measurements behind them (the standardised action input and the
// 3-critic ensemble: 43.5 -> 39.8 mm after 200 episodes on seeds 1-5, 41.1 -> 34.0 on 6-10).
LearnerOptions default_options(Algorithm algorithm);

// Options as JSON text and back (the policy file stores them; the commands read overrides).
std::string options_to_json(const LearnerOptions& options);
LearnerOptions options_from_json(const std::string& text);  // throws std::invalid_argument
// Sets one option from text: "critic_lr=1e-3", "critic_hidden=64,64", "safe_action=0,-0.2,1.2",
// "algorithm=td3". Throws std::invalid_argument for an unknown key or a bad value.
void set_option(LearnerOptions& options, const std::string& key, const std::string& value);
// The keys set_option knows, for usage texts.
std::vector<std::string> option_keys();

struct Transition {
  StateVector state = StateVector::Zero();
  GoalVector goal = GoalVector::Zero();
  ActionVector action = ActionVector::Zero();
  OutcomeVector outcome = OutcomeVector::Zero();  // ignored when failed
  bool failed = false;
};

// The pseudo-outcome of a failed stroke (see the header comment).
OutcomeVector failure_outcome(const StateVector& state);

struct TrainStats {
  int steps = 0;
  double critic_loss = 0;  // mean over the steps, normalised units
  double actor_loss = 0;   // mean over the actor steps (APRG/PRG: -R in m; DDPG/TD3: -Q normalised)
  double seconds = 0;      // wall time of the call
};

// Sets torch's intra-op threads (process-wide). Tests and commands use 1.
void set_torch_threads(int threads);

class Learner {
 public:
  explicit Learner(const LearnerOptions& options);
  ~Learner();
  Learner(const Learner&) = delete;
  Learner& operator=(const Learner&) = delete;

  const LearnerOptions& options() const;
  // Stores a transition (non-finite numbers are refused with std::invalid_argument).
  void add(const Transition& t);
  std::int64_t episodes() const;            // transitions added so far
  std::size_t buffer_size() const;
  bool warmed_up() const;                   // episodes() >= warmup_episodes
  bool in_warmup() const { return !warmed_up(); }
  std::int64_t updates() const;             // minibatch updates so far

  // train_steps updates (or `steps`); nothing before the warm-up is complete.
  TrainStats train();
  TrainStats train(int steps);

  // A copy of the current networks (cheap: ~10^4 numbers).
  std::shared_ptr<const PolicySnapshot> snapshot() const;

  // Saving and loading: networks, optimiser states, buffer, normalisation, options, counters
  // and the generator state, in the PolicyArchive format. load refuses a file whose options
  // are incompatible with `expected` (algorithm, layer sizes, activation) when it is given,
  // and any record whose shape does not fit, with a message naming the file and the field.
  PolicyArchive to_archive() const;
  void save(const std::string& path) const;
  static std::unique_ptr<Learner> from_archive(const PolicyArchive& archive, const LearnerOptions* expected,
                                               const std::string& source);
  static std::unique_ptr<Learner> load(const std::string& path, const LearnerOptions* expected = nullptr);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace topspin::policy
