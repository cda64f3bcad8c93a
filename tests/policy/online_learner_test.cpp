// The online learner (online_learner.h): goal schedule, one noise per flight, refinements,
// failures, frozen play, and the background mode's hand-over (suggestions never wait for a
// training round; snapshots arrive; stop drains the ring).
#include <gtest/gtest.h>

#include <chrono>
#include <thread>

#include "topspin/policy/online_learner.h"
#include "topspin/policy/paper_simulation.h"

using namespace topspin::policy;

namespace {

LearnerOptions small() {
  LearnerOptions o = default_options(Algorithm::kAprg);
  o.critic_hidden = {16, 16};
  o.actor_hidden = {16};
  o.warmup_episodes = 5;
  o.train_steps = 4;
  o.batch_size = 8;
  return o;
}

StrokeResult landed_at(double x, double y) {
  StrokeResult r;
  r.status = StrokeStatus::kLanded;
  r.outcome = OutcomeVector(x, y, 0.3);
  return r;
}

}  // namespace

TEST(OnlineLearner, GoalScheduleCyclesPerStrokeAndRefinementsKeepGoalAndNoise) {
  set_torch_threads(1);
  OnlineLearnerOptions ol;
  ol.goals = {GoalVector(2.2, -0.3), GoalVector(2.2, 0.3)};  // X-play
  OnlineLearner on(std::make_unique<Learner>(small()), ol);
  PaperSimulation sim;
  std::mt19937_64 rng(1);
  const Situation s = sim.next(rng);
  const Suggestion a1 = on.suggest(10, s.state);
  StateVector refined = s.state;
  refined(2) += 0.01;
  const Suggestion a2 = on.suggest(10, refined);
  EXPECT_TRUE(a1.new_flight);
  EXPECT_FALSE(a2.new_flight);
  EXPECT_EQ(a1.goal, GoalVector(2.2, -0.3));
  EXPECT_EQ(a2.goal, a1.goal);
  EXPECT_TRUE(a1.warmup);
  EXPECT_EQ(a1.action, a2.action);  // warm-up: safe action + the flight's one noise draw
  const Suggestion b = on.suggest(11, s.state);
  EXPECT_EQ(b.goal, GoalVector(2.2, 0.3));
  EXPECT_NE(b.action, a1.action);
  const Suggestion c = on.suggest(12, s.state);
  EXPECT_EQ(c.goal, GoalVector(2.2, -0.3));
  EXPECT_TRUE(small().box.contains(a1.action));
}

TEST(OnlineLearner, SynchronousModeTrainsAfterTheWarmupAndLearnsFromFailures) {
  set_torch_threads(1);
  OnlineLearner on(std::make_unique<Learner>(small()), OnlineLearnerOptions{});
  PaperSimulation sim;
  std::mt19937_64 rng(3);
  for (int f = 0; f < 8; ++f) {
    const Situation s = sim.next(rng);
    const Suggestion sug = on.suggest(f, s.state);
    EXPECT_EQ(sug.warmup, f < 5) << f;
    StrokeResult r = f == 2 ? StrokeResult{} : sim.execute(s, sug.action, rng);  // flight 2: refused
    EXPECT_TRUE(on.report(f, r));
  }
  EXPECT_FALSE(on.report(99, landed_at(2, 0)));  // no suggestion for that flight
  const OnlineStats st = on.stats();
  EXPECT_EQ(st.strokes, 8);
  EXPECT_EQ(st.outcomes, 8);
  EXPECT_EQ(st.failures, 1);
  EXPECT_EQ(st.unknown_outcomes, 1);
  EXPECT_EQ(st.train_calls, 4);  // after episodes 5, 6, 7, 8
  EXPECT_EQ(st.updates, 16);
  EXPECT_EQ(on.learner().buffer_size(), 8u);
  const auto arch = on.learner().to_archive();
  EXPECT_EQ(arch.ints("buffer/failed").ints[2], 1);
}

TEST(OnlineLearner, FrozenModeNeitherExploresNorTrains) {
  set_torch_threads(1);
  OnlineLearnerOptions ol;
  ol.mode = OnlineLearnerOptions::Mode::kFrozen;
  OnlineLearner on(std::make_unique<Learner>(small()), ol);
  StateVector s;
  s << 0.1, 0, 0.25, -4.5, 0, 1, 0, -100, 0;
  for (int f = 0; f < 10; ++f) {
    const Suggestion sug = on.suggest(f, s);
    EXPECT_EQ(sug.action, small().safe_action);  // untrained: the safe action, no noise
    on.report(f, landed_at(2.3, 0.1));
  }
  EXPECT_EQ(on.stats().train_calls, 0);
  EXPECT_EQ(on.learner().buffer_size(), 0u);
}

TEST(OnlineLearner, NonFiniteStatesGetTheSafeActionAndAreNotLearned) {
  set_torch_threads(1);
  OnlineLearner on(std::make_unique<Learner>(small()), OnlineLearnerOptions{});
  StateVector s = StateVector::Constant(std::nan(""));
  const Suggestion sug = on.suggest(1, s);
  EXPECT_TRUE(sug.action.allFinite());
  EXPECT_EQ(sug.action, small().safe_action);
  EXPECT_FALSE(on.report(1, landed_at(2.3, 0)));
  EXPECT_EQ(on.learner().buffer_size(), 0u);
}

TEST(OnlineLearner, BackgroundSuggestionsNeverWaitForTraining) {
  set_torch_threads(1);
  LearnerOptions o = small();
  o.train_steps = 1500;  // a long training round (about a second)
  OnlineLearnerOptions ol;
  ol.mode = OnlineLearnerOptions::Mode::kBackground;
  OnlineLearner on(std::make_unique<Learner>(o), ol);
  EXPECT_THROW(on.learner(), std::logic_error);  // owned by the worker
  PaperSimulation sim;
  std::mt19937_64 rng(5);
  for (int f = 0; f < 5; ++f) {
    const Situation s = sim.next(rng);
    on.report(f, sim.execute(s, on.suggest(f, s.state).action, rng));
  }
  // The fifth outcome completes the warm-up: the worker starts its long round.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while (!on.training_now() && std::chrono::steady_clock::now() < deadline) std::this_thread::yield();
  ASSERT_TRUE(on.training_now());
  // While it trains, suggestions are answered (from the old, untrained snapshot: warm-up).
  int answered = 0;
  for (int f = 5; f < 25 && on.training_now(); ++f) {
    const Situation s = sim.next(rng);
    const Suggestion sug = on.suggest(f, s.state);
    EXPECT_TRUE(sug.warmup);
    EXPECT_EQ(sug.policy_updates, 0);
    on.report(f, sim.execute(s, sug.action, rng));  // pushed, not waited for
    ++answered;
  }
  EXPECT_TRUE(on.training_now()) << "the round ended before the suggestions were done; cannot tell";
  EXPECT_GE(answered, 10);
  // Eventually a trained snapshot arrives without anyone waiting for it.
  std::int64_t seen = 0;
  const auto deadline2 = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  while (seen == 0 && std::chrono::steady_clock::now() < deadline2) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    StateVector st;
    st << 0.1, 0, 0.25, -4.5, 0, 1, 0, -100, 0;
    seen = on.suggest(1000 + seen, st).policy_updates;
  }
  EXPECT_GE(seen, 1500);
  on.stop();
  // stop() drained the ring: every reported transition is in the buffer.
  EXPECT_EQ(on.learner().buffer_size(), 5u + static_cast<std::size_t>(answered));
  EXPECT_EQ(on.stats().dropped, 0);
}

// The closed-loop drills' bookkeeping (docs/learning.md "Drills"): the stroke learned
// from is the one the robot executed. Once a flight's action is held (the planner refuses late
// changes), later refinements do not change it; the transition stores the held action with the
// state it was computed from (as a residual on that state's base stroke), not a later state:
// with the base policy of a refined state the stored residual is not the executed one (here the
// refined spin moves the base pitch by 0.2 rad: the residual would be clipped at the box).
// A learner of residuals on a base policy whose pitch follows the spin w_y (the heuristic's kind
// of rule), and two predictions of one flight whose spin estimates differ.
struct ResidualLearner {
  LearnerOptions lo = [] {
    LearnerOptions o = small();
    o.safe_action = ActionVector::Zero();  // residual units: the base policy's stroke
    o.box.lower = ActionVector(-0.3, -0.3, -0.5);
    o.box.upper = ActionVector(0.3, 0.3, 0.5);
    return o;
  }();
  OnlineLearnerOptions ol = [] {
    OnlineLearnerOptions o;
    o.goals = {GoalVector(2.0, 0.0)};
    o.base_policy = [](const StateVector& s) { return ActionVector(0.0, 0.002 * s(7), 1.2); };
    return o;
  }();
  StateVector early = (StateVector() << 0.3, 0.0, 0.25, -4.0, 0.0, 1.0, 0.0, -150.0, 0.0).finished();
  StateVector late = (StateVector() << 0.3, 0.0, 0.25, -4.0, 0.0, 1.0, 0.0, -50.0, 0.0).finished();
};

TEST(OnlineLearner, HeldActionIsTheOneLearnedAsResidualOnTheBasePolicy) {
  set_torch_threads(1);
  const ResidualLearner f;
  const LearnerOptions& lo = f.lo;
  const OnlineLearnerOptions& ol = f.ol;
  OnlineLearner on(std::make_unique<Learner>(lo), ol);
  const StateVector &early = f.early, &late = f.late;
  const Suggestion first = on.suggest(7, early);
  // Warm-up: base policy + the flight's noise, inside the residual box.
  const ActionVector residual = first.action - ol.base_policy(early);
  EXPECT_TRUE(lo.box.contains(residual));
  EXPECT_GT(residual.norm(), 0.0);  // the noise
  const Suggestion free_update = on.suggest(7, late);  // not held: follows the base policy
  EXPECT_NEAR((free_update.action - first.action)(1), 0.002 * 100.0, 1e-12);
  const Suggestion committed = on.suggest(7, early);
  const Suggestion held = on.suggest(7, late, /*hold_action=*/true);
  EXPECT_EQ(held.action, committed.action);
  ASSERT_TRUE(on.report(7, landed_at(2.1, 0.05)));
  const auto arch = on.learner().to_archive();
  const auto& a = arch.reals("buffer/action").reals;
  const auto& s = arch.reals("buffer/state").reals;
  ASSERT_EQ(a.size(), 3u);
  // Learned: the state the held action was computed from, and that action as a residual on its
  // base stroke: exactly the flight's warm-up noise.
  EXPECT_DOUBLE_EQ(s[7], -150.0);
  const ActionVector stored(a[0], a[1], a[2]);
  EXPECT_NEAR((stored - residual).norm(), 0.0, 1e-12);
  EXPECT_NEAR((stored - (committed.action - ol.base_policy(early))).norm(), 0.0, 1e-12);
}

// Without a hold every refinement recomputes the action, and the transition is the last one.
TEST(OnlineLearner, UnheldActionIsLearnedWithTheLastState) {
  set_torch_threads(1);
  const ResidualLearner f;
  OnlineLearner on(std::make_unique<Learner>(f.lo), f.ol);
  const StateVector &early = f.early, &late = f.late;
  const auto& ol = f.ol;
  const Suggestion first = on.suggest(8, early);
  const Suggestion last = on.suggest(8, late);
  ASSERT_TRUE(on.report(8, landed_at(2.1, 0.05)));
  const auto arch = on.learner().to_archive();
  EXPECT_DOUBLE_EQ(arch.reals("buffer/state").reals[7], -50.0);
  const auto& a = arch.reals("buffer/action").reals;
  const ActionVector stored(a[0], a[1], a[2]);
  EXPECT_NEAR((stored - (last.action - ol.base_policy(late))).norm(), 0.0, 1e-12);
  EXPECT_NEAR((stored - (first.action - ol.base_policy(early))).norm(), 0.0, 1e-12);  // the same noise
}

TEST(OnlineLearner, RefereeGoalsAdvanceThePerOutcomeScheduleAndAreStored) {
  set_torch_threads(1);
  OnlineLearnerOptions ol;
  ol.goals = {GoalVector(2.2, -0.3), GoalVector(2.2, 0.3)};
  ol.goal_per_outcome = true;
  OnlineLearner on(std::make_unique<Learner>(small()), ol);
  StateVector s;
  s << 0.3, 0, 0.25, -4.5, 0, 1, 0, -100, 0;
  EXPECT_EQ(on.suggest(1, s).goal, GoalVector(2.2, -0.3));
  EXPECT_EQ(on.suggest(2, s).goal, GoalVector(2.2, -0.3));  // a flight the referee never scores
  const GoalVector referee(2.2, -0.3);
  ASSERT_TRUE(on.report(1, landed_at(2.0, 0.0), &referee));
  EXPECT_EQ(on.suggest(3, s).goal, GoalVector(2.2, 0.3));  // the referee's next goal
  const auto arch = on.learner().to_archive();
  EXPECT_DOUBLE_EQ(arch.reals("buffer/goal").reals[1], -0.3);
}

TEST(OnlineLearner, StateMaskHidesComponentsFromThePolicyAndTheBuffer) {
  set_torch_threads(1);
  OnlineLearnerOptions ol;
  ol.state_mask << 1, 1, 1, 1, 1, 1, 0, 1, 0;
  OnlineLearner on(std::make_unique<Learner>(small()), ol);
  StateVector s;
  s << 0.3, 0, 0.25, -4.5, 0, 1, 55, -100, -70;
  on.suggest(1, s);
  ASSERT_TRUE(on.report(1, landed_at(2.0, 0.0)));
  const auto& st = on.learner().to_archive().reals("buffer/state").reals;
  EXPECT_EQ(st[6], 0.0);
  EXPECT_EQ(st[8], 0.0);
  EXPECT_EQ(st[7], -100.0);
  OnlineLearnerOptions bad;
  bad.state_mask(3) = 0.5;
  EXPECT_THROW(OnlineLearner(std::make_unique<Learner>(small()), bad), std::invalid_argument);
}
