// OnlineLearner: learning the stroke while playing (the core of policy/LearnedStroke).
//
// Consumes: per flight, one or more predictions of the ball state at hitting time (refined as
//           the flight goes on), and later the outcome of the robot's stroke on that flight.
// Produces: a stroke action per prediction; transitions for the replay buffer; training.
//
// Protocol (dissertation Appendix C, IV-B: actions are computed from early predictions and
// refined; training uses the last, most accurate one):
//   suggest(flight, state)   the first call of a flight fixes its goal (the next one of the
//                            goal schedule, cycled per stroke: one goal, or X-play's two) and
//                            its exploration noise (warm-up: safe action + N(0, warmup_noise);
//                            after it N(0, explore_noise) on the actor's output, before
//                            post-optimisation); later calls of the same flight reuse both and
//                            update the state and recompute the action, unless hold_action
//                            (the robot already executes it: the action stays, only the state
//                            is refined). The action is always clamped into the box (with a
//                            base policy: base + residual, clamped into absolute_box).
//   report(flight, result)   the flight's (state, goal, action) and the result become a
//                            transition (a failed result: missed or refused by the robot layer
//                            is stored as a failure, see learner.h); then training. The state is
//                            the one the executed action was computed from: the last one, or,
//                            once the action is held, the one of the last suggestion before the
//                            hold (the policy is trained on what it decides from; with the base
//                            policy of a later, refined state the stored residual would not be
//                            the executed one: drills, docs/learning.md section 11).
// Modes:
//   kSynchronous  report() adds the transition and trains (train_steps updates) before it
//                 returns, and the next suggestion uses the new networks. Deterministic: the
//                 mode for virtual time, where the graph's clock stands still while a callback
//                 runs, so "between strokes" costs no simulated time.
//   kBackground   a worker thread owns the Learner. report() pushes the transition into a
//                 single-producer/single-consumer ring and wakes the worker (never waits for it);
//                 the worker drains the ring, trains, exports a PolicySnapshot and hands it back
//                 through a single-slot mailbox (one atomic pointer exchange on each side);
//                 suggest() picks up the newest snapshot without waiting. Until the first
//                 trained snapshot has arrived, suggestions stay those of the warm-up. The mode
//                 for real time (the control loop is never blocked by training).
//   kFrozen       no exploration and no training: the loaded policy as it is (an untrained one
//                 plays the safe action).
//
// Thread safety: suggest(), report(), stats() and stop() are called from one thread (the node's
// callbacks are serialised); only the worker thread touches the Learner in kBackground mode.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <random>
#include <thread>
#include <vector>

#include "topspin/policy/environment.h"
#include "topspin/policy/learner.h"

namespace topspin::policy {

struct OnlineLearnerOptions {
  enum class Mode { kSynchronous, kBackground, kFrozen };
  Mode mode = Mode::kSynchronous;
  // Goal schedule, cycled per stroke (new flight). Default {(2.4, 0)} (I-play).
  std::vector<GoalVector> goals{GoalVector(2.4, 0.0)};
  // Seed of the exploration noise. Default 1.
  std::uint64_t exploration_seed = 1;
  // Capacity of the transition ring toward the worker (kBackground); a full ring drops the
  // transition and counts it. Default 1024.
  int queue_capacity = 1024;
  // Flights remembered for their outcome. Default 64.
  int pending_flights = 64;
  // Base policy (optional; e.g. the heuristic stroke): when set, the learner's actions are
  // residuals on it: executed action = absolute_box.clamp(base_policy(state) + residual), the
  // learner's box, safe action and noise are in residual units (safe action 0 = the base
  // policy's stroke), and a transition stores residual = executed - base_policy(its state)
  // (so the critic sees (state, executed action) reparametrised, one-to-one for a given state).
  // The base must not depend on the goal (the APRG critic does not see it). Default none.
  std::function<ActionVector(const StateVector&)> base_policy;
  // Where executed actions are clamped when base_policy is set. Default: the default box.
  ActionBox absolute_box;
  // The policy sees the state clipped to mean +- state_clip_sigma * scale of the frozen
  // normalisation (early predictions of a flight can be far outside the warm-up's states,
  // e.g. spin estimates of 800 rad/s, where the networks extrapolate wildly). The transition
  // keeps the unclipped state. 0: no clipping (default).
  double state_clip_sigma = 0.0;
  // Which state components the learner sees (1) and which it does not (0: set to 0 before the
  // policy and in the stored transition; the base policy gets the full state, so a component
  // it uses must stay visible, or the critic could not tell the executed action from the
  // residual). For estimates that are mostly noise (the closed loop's spin x and z: error sd
  // 60-70 rad/s against a true spread of 5-10 rad/s, docs/learning.md). Default: all seen.
  StateVector state_mask = StateVector::Ones();
  // The goal schedule advances per outcome reported (the referee's count: its goals cycle per
  // robot stroke) instead of per new flight (flights that never become a stroke of the referee,
  // e.g. predictions of a ball the robot does not play, would shift X-play's alternation).
  // Default false (per flight).
  bool goal_per_outcome = false;
};

struct Suggestion {
  ActionVector action = ActionVector::Zero();
  GoalVector goal = GoalVector::Zero();
  bool warmup = false;            // safe action + warm-up noise
  bool new_flight = false;        // first suggestion of this flight
  std::int64_t policy_updates = 0;  // updates behind the networks used (0: none)
};

struct OnlineStats {
  std::int64_t strokes = 0;        // flights suggested for
  std::int64_t outcomes = 0;       // outcomes turned into transitions
  std::int64_t failures = 0;       // of which failed (missed / refused)
  std::int64_t unknown_outcomes = 0;  // outcomes for flights without a suggestion
  std::int64_t discarded = 0;      // outcomes not learned from (discard())
  std::int64_t dropped = 0;        // transitions dropped by a full ring
  std::int64_t train_calls = 0;    // train() rounds completed
  std::int64_t updates = 0;        // minibatch updates completed
  double train_seconds_total = 0;
  double train_seconds_max = 0;
};

class OnlineLearner {
 public:
  OnlineLearner(std::unique_ptr<Learner> learner, OnlineLearnerOptions options);
  ~OnlineLearner();
  OnlineLearner(const OnlineLearner&) = delete;
  OnlineLearner& operator=(const OnlineLearner&) = delete;

  // hold_action: keep the flight's action as it is (committed: the robot is already executing
  // it); the transition keeps the state that action was computed from. The first suggestion of
  // a flight always computes an action.
  Suggestion suggest(std::int64_t flight, const StateVector& state, bool hold_action = false);
  // False when no suggestion was made for `flight` (the outcome is counted and ignored).
  // goal: the goal the outcome was scored against (the referee's), stored instead of the
  // flight's scheduled goal when given.
  bool report(std::int64_t flight, const StrokeResult& result, const GoalVector* goal = nullptr);
  // Forgets a flight's suggestion without learning from it (false when unknown).
  bool discard(std::int64_t flight);
  OnlineStats stats() const;
  // kBackground: drains the ring into the buffer (without further training) and joins the
  // worker. Idempotent. After stop(), learner() may be used (e.g. to save).
  void stop();
  // The learner; in kBackground mode only after stop().
  Learner& learner();
  const OnlineLearnerOptions& options() const { return options_; }
  // True while the worker is inside a training round (kBackground; for tests).
  bool training_now() const { return training_.load(std::memory_order_acquire); }

 private:
  struct Pending {
    StateVector state;
    GoalVector goal;
    ActionVector action;   // executed (absolute) action
    ActionVector noise;
    StateVector decision_state = StateVector::Zero();  // the state `action` was computed from
    // base_policy(decision_state), kept so the stored residual is exactly the executed one
    // without calling the base again (it may be costly, and may start from its last answer).
    ActionVector decision_base = ActionVector::Zero();
    bool has_base = false;
    bool warmup = false;
    bool has_action = false;
  };
  StateVector masked(const StateVector& s) const { return s.cwiseProduct(options_.state_mask); }
  // The executed action for a learner action; *base: base_policy(state) when there is a base.
  ActionVector absolute_from(const StateVector& state, const ActionVector& learner_action, ActionVector* base) const;
  ActionVector learner_from(const StateVector& state, const ActionVector& absolute) const;
  void worker_loop();
  void publish_snapshot(std::shared_ptr<const PolicySnapshot> s);
  void take_snapshot();
  void record_train(const TrainStats& st);

  OnlineLearnerOptions options_;
  LearnerOptions learner_options_;
  std::unique_ptr<Learner> learner_;
  std::shared_ptr<const PolicySnapshot> current_;   // control-loop side
  std::mt19937_64 rng_;
  std::int64_t stroke_counter_ = 0;
  std::int64_t reported_ = 0;
  std::int64_t report_calls_ = 0;
  std::map<std::int64_t, Pending> pending_;
  OnlineStats local_;

  // Background hand-over.
  std::vector<Transition> ring_;
  std::atomic<std::size_t> head_{0};   // written by the producer (control loop)
  std::atomic<std::size_t> tail_{0};   // written by the consumer (worker)
  std::atomic<std::uint64_t> wake_{0};
  std::atomic<bool> stop_{false};
  std::atomic<bool> training_{false};
  std::atomic<PolicySnapshot*> mailbox_{nullptr};  // owned while in the slot
  std::atomic<std::int64_t> train_calls_{0}, updates_{0};
  std::atomic<std::int64_t> train_ns_total_{0}, train_ns_max_{0};
  std::thread worker_;
  bool stopped_ = false;
};

}  // namespace topspin::policy
