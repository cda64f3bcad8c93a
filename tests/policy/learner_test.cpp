// The learners (learner.h, policy_snapshot.h): determinism, the two automatic differentiations
// agreeing, post-optimisation, save/load and the refusal of mismatched or corrupt policies,
// options, and a bounded learning run per algorithm that must clearly beat its warm-up.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <map>
#include <random>

#include "topspin/policy/learner.h"
#include "topspin/policy/paper_simulation.h"
#include "topspin/policy/search.h"
#include "topspin/policy/training.h"

using namespace topspin::policy;

namespace {

class LearnerTest : public ::testing::Test {
 protected:
  void SetUp() override { set_torch_threads(1); }
  void TearDown() override { std::filesystem::remove_all(dir()); }
  // Unique per process: ctest runs the cases as parallel processes.
  static std::filesystem::path dir() {
    return std::filesystem::temp_directory_path() / ("topspin_learner_test_" + std::to_string(::getpid()));
  }
  static std::string tmp(const std::string& name) {
    std::filesystem::create_directories(dir());
    return (dir() / name).string();
  }
};

// A learner trained for a few steps on transitions of the simulation.
std::unique_ptr<Learner> trained_learner(LearnerOptions o, int episodes, std::uint64_t env_seed = 4) {
  PaperSimulation sim;
  std::mt19937_64 rng(env_seed), noise(env_seed + 1);
  auto l = std::make_unique<Learner>(o);
  std::normal_distribution<double> g(0, 1);
  for (int e = 0; e < episodes; ++e) {
    const Situation s = sim.next(rng);
    ActionVector a = o.safe_action;
    for (int i = 0; i < 3; ++i) a(i) += o.warmup_noise(i) * g(noise);
    a = o.box.clamp(a);
    const StrokeResult r = sim.execute(s, a, rng);
    l->add(Transition{s.state, s.goal, a, r.outcome, !r.landed()});
    l->train();
  }
  return l;
}

LearnerOptions small(Algorithm a) {
  LearnerOptions o = default_options(a);
  o.critic_hidden = {16, 16};
  o.actor_hidden = {16};
  o.train_steps = 3;
  o.warmup_episodes = 10;
  o.batch_size = 16;
  return o;
}

void expect_same_snapshot(const PolicySnapshot& a, const PolicySnapshot& b) {
  ASSERT_EQ(a.critics.size(), b.critics.size());
  for (std::size_t l = 0; l < a.actor.layers.size(); ++l) {
    EXPECT_EQ(a.actor.layers[l].weight, b.actor.layers[l].weight);
    EXPECT_EQ(a.actor.layers[l].bias, b.actor.layers[l].bias);
  }
  for (std::size_t c = 0; c < a.critics.size(); ++c)
    for (std::size_t l = 0; l < a.critics[c].layers.size(); ++l) EXPECT_EQ(a.critics[c].layers[l].weight, b.critics[c].layers[l].weight);
  EXPECT_EQ(a.state_norm.mean, b.state_norm.mean);
  EXPECT_EQ(a.target_norm.scale, b.target_norm.scale);
  EXPECT_EQ(a.updates, b.updates);
}

}  // namespace

TEST_F(LearnerTest, SameSeedSameWeightsDifferentSeedDifferentWeights) {
  LearnerOptions o = small(Algorithm::kAprg);
  auto a = trained_learner(o, 20), b = trained_learner(o, 20);
  expect_same_snapshot(*a->snapshot(), *b->snapshot());
  EXPECT_EQ(a->updates(), 11 * 3);  // after episodes 10 (the warm-up is complete) .. 20
  o.seed = 2;
  auto c = trained_learner(o, 20);
  EXPECT_NE(a->snapshot()->critics[0].layers[0].weight, c->snapshot()->critics[0].layers[0].weight);
}

TEST_F(LearnerTest, NoTrainingDuringTheWarmupAndUntrainedActorPlaysTheSafeAction) {
  LearnerOptions o = small(Algorithm::kAprg);
  Learner l(o);
  EXPECT_EQ(l.train().steps, 0);
  const auto s = l.snapshot();
  EXPECT_FALSE(s->trained());
  s->validate();
  // The actor's output offset makes an untrained actor start near the safe action.
  StateVector st;
  st << 0.1, 0.0, 0.25, -4.5, 0.0, 1.0, 0, -120, 0;
  const ActionVector a = s->actor_action(st, GoalVector(2.3, 0.0));
  EXPECT_LT((a - o.safe_action).cwiseAbs().maxCoeff(), 0.05);
}

TEST_F(LearnerTest, JetGradientAgreesWithFiniteDifferencesAndPostOptimisationNeverLowersTheReward) {
  auto l = trained_learner(small(Algorithm::kAprg), 30);
  const auto snap = l->snapshot();
  ASSERT_TRUE(snap->trained());
  PaperSimulation sim;
  std::mt19937_64 rng(77);
  for (int k = 0; k < 10; ++k) {
    const Situation s = sim.next(rng);
    const ActionVector a(0.05 * k - 0.2, -0.2 + 0.02 * k, 1.0 + 0.05 * k);
    double r0 = 0;
    const Eigen::Vector3d g = snap->reward_gradient_unit(s.state, s.goal, a, &r0);
    EXPECT_NEAR(r0, snap->predicted_reward(s.state, s.goal, a), 1e-12);
    // Central differences in box units.
    for (int i = 0; i < 3; ++i) {
      ActionVector u = snap->box.to_unit(a), up = u, dn = u;
      const double h = 1e-6;
      up(i) += h;
      dn(i) -= h;
      const double fd = (snap->predicted_reward(s.state, s.goal, snap->box.from_unit(up)) -
                         snap->predicted_reward(s.state, s.goal, snap->box.from_unit(dn))) / (2 * h);
      EXPECT_NEAR(g(i), fd, 1e-5 * std::max(1.0, std::abs(fd)));
    }
    const ActionVector b = snap->post_optimize(s.state, s.goal, a);
    EXPECT_TRUE(snap->box.contains(b));
    EXPECT_GE(snap->predicted_reward(s.state, s.goal, b), snap->predicted_reward(s.state, s.goal, a) - 1e-12);
  }
}

TEST_F(LearnerTest, SnapshotMatchesTheTorchNetworksThroughSaveAndLoad) {
  // Save, load, continue training: bit-identical to never having saved.
  LearnerOptions o = small(Algorithm::kTd3);
  auto a = trained_learner(o, 25);
  const std::string path = tmp("td3.policy");
  a->save(path);
  auto b = Learner::load(path, &o);
  expect_same_snapshot(*a->snapshot(), *b->snapshot());
  EXPECT_EQ(b->episodes(), a->episodes());
  EXPECT_EQ(b->buffer_size(), a->buffer_size());
  a->train(5);
  b->train(5);
  expect_same_snapshot(*a->snapshot(), *b->snapshot());
}

TEST_F(LearnerTest, RefusesMismatchedAndCorruptPolicies) {
  LearnerOptions o = small(Algorithm::kAprg);
  auto a = trained_learner(o, 15);
  const std::string path = tmp("aprg.policy");
  a->save(path);
  // Wrong network sizes.
  LearnerOptions wide = o;
  wide.critic_hidden = {32, 32};
  try {
    Learner::load(path, &wide);
    FAIL() << "accepted a critic of other sizes";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("critic has hidden layers [16, 16], expected [32, 32]"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos);
  }
  LearnerOptions other = o;
  other.algorithm = Algorithm::kDdpg;
  EXPECT_THROW(Learner::load(path, &other), std::runtime_error);
  LearnerOptions box = o;
  box.box.upper(2) = 2.5;
  EXPECT_THROW(Learner::load(path, &box), std::runtime_error);
  // Truncated file.
  auto bytes = read_file_bytes(path);
  const std::string cut = tmp("cut.policy");
  write_file_bytes_atomic(cut, std::vector<std::uint8_t>(bytes.begin(), bytes.begin() + static_cast<long>(bytes.size() / 2)));
  try {
    Learner::load(cut, &o);
    FAIL() << "accepted a truncated file";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("truncated"), std::string::npos) << e.what();
  }
  // Wrong version (with a valid checksum).
  auto v = bytes;
  v[8] = 7;
  const std::uint64_t h = fnv1a64(v.data(), v.size() - 8);
  for (int i = 0; i < 8; ++i) v[v.size() - 8 + static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(h >> (8 * i));
  const std::string ver = tmp("version.policy");
  write_file_bytes_atomic(ver, v);
  try {
    Learner::load(ver, &o);
    FAIL() << "accepted another format version";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("format version 7"), std::string::npos) << e.what();
  }
  // A record with another shape behind a valid checksum (a file written by a different build).
  PolicyArchive ar = a->to_archive();
  ar.add_reals("net/actor/w0", {3, 3}, std::vector<double>(9, 0.0));
  try {
    Learner::from_archive(ar, &o, "patched.policy");
    FAIL() << "accepted a tensor of the wrong shape";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("net/actor/w0 has shape [3, 3]"), std::string::npos) << e.what();
  }
  // Missing file.
  EXPECT_THROW(Learner::load(tmp("nothing.policy"), &o), std::runtime_error);
}

namespace {

double max_abs_diff(const Mlp& a, const Mlp& b) {
  double d = 0;
  for (std::size_t l = 0; l < a.layers.size(); ++l) {
    d = std::max(d, (a.layers[l].weight - b.layers[l].weight).cwiseAbs().maxCoeff());
    d = std::max(d, (a.layers[l].bias - b.layers[l].bias).cwiseAbs().maxCoeff());
  }
  return d;
}

}  // namespace

TEST_F(LearnerTest, CriticEnsembleAveragesItsMembersAndSurvivesSaveAndLoad) {
  LearnerOptions o = small(Algorithm::kAprg);
  o.critic_ensemble = 3;
  o.normalize_actions = true;
  auto a = trained_learner(o, 25);
  const auto snap = a->snapshot();
  ASSERT_EQ(snap->critics.size(), 3u);
  snap->validate();
  // Independently initialised members.
  EXPECT_GT(max_abs_diff(snap->critics[0], snap->critics[1]), 1e-3);
  EXPECT_GT(max_abs_diff(snap->critics[1], snap->critics[2]), 1e-3);
  PaperSimulation sim;
  std::mt19937_64 rng(91);
  for (int k = 0; k < 5; ++k) {
    const Situation s = sim.next(rng);
    const ActionVector act(0.1 * k - 0.2, 0.05 * k - 0.1, 1.0 + 0.1 * k);
    // The ensemble's prediction is the mean of its members' (denormalised) outputs.
    Eigen::VectorXd in(kStateDim + kActionDim);
    in << snap->state_norm.normalize(s.state), snap->action_norm.normalize(snap->box.to_unit(act));
    Eigen::VectorXd mean = Eigen::VectorXd::Zero(kOutcomeDim);
    for (const auto& c : snap->critics) mean += snap->target_norm.denormalize(c.forward(in));
    mean /= 3.0;
    EXPECT_LT((snap->predicted_outcome(s.state, act) - mean).cwiseAbs().maxCoeff(), 1e-12);
    // The Jet gradient through the ensemble and the action normalisation = central differences.
    double r0 = 0;
    const Eigen::Vector3d g = snap->reward_gradient_unit(s.state, s.goal, act, &r0);
    EXPECT_NEAR(r0, snap->predicted_reward(s.state, s.goal, act), 1e-12);
    for (int i = 0; i < 3; ++i) {
      ActionVector up = snap->box.to_unit(act), dn = up;
      up(i) += 1e-6;
      dn(i) -= 1e-6;
      const double fd = (snap->predicted_reward(s.state, s.goal, snap->box.from_unit(up)) -
                         snap->predicted_reward(s.state, s.goal, snap->box.from_unit(dn))) / 2e-6;
      EXPECT_NEAR(g(i), fd, 1e-5 * std::max(1.0, std::abs(fd)));
    }
  }
  // Save, load, continue: bit-identical.
  const std::string path = tmp("ensemble.policy");
  a->save(path);
  auto b = Learner::load(path, &o);
  expect_same_snapshot(*a->snapshot(), *b->snapshot());
  EXPECT_EQ(b->snapshot()->action_norm.mean, snap->action_norm.mean);
  EXPECT_EQ(b->snapshot()->action_norm.scale, snap->action_norm.scale);
  a->train(4);
  b->train(4);
  expect_same_snapshot(*a->snapshot(), *b->snapshot());
  // Another ensemble size is refused, naming both.
  LearnerOptions one = o;
  one.critic_ensemble = 1;
  try {
    Learner::load(path, &one);
    FAIL() << "accepted an ensemble of another size";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("critic ensemble has 3 members, expected 1"), std::string::npos) << e.what();
  }
  // DDPG keeps its single critic, TD3 its two.
  LearnerOptions d = small(Algorithm::kDdpg);
  d.critic_ensemble = 3;
  EXPECT_EQ(Learner(d).snapshot()->critics.size(), 1u);
  d.algorithm = Algorithm::kTd3;
  EXPECT_EQ(Learner(d).snapshot()->critics.size(), 2u);
}

TEST_F(LearnerTest, ActionNormalisationIsTheWarmupActionsMeanAndStandardDeviation) {
  for (const bool on : {false, true}) {
    LearnerOptions o = small(Algorithm::kAprg);
    o.normalize_actions = on;
    Learner l(o);
    PaperSimulation sim;
    std::mt19937_64 rng(5), noise(6);
    std::normal_distribution<double> g(0, 1);
    std::vector<ActionVector> landed;
    for (int e = 0; e < o.warmup_episodes; ++e) {
      const Situation s = sim.next(rng);
      ActionVector act = o.safe_action;
      for (int i = 0; i < 3; ++i) act(i) += o.warmup_noise(i) * g(noise);
      act = o.box.clamp(act);
      const StrokeResult r = sim.execute(s, act, rng);
      if (r.landed()) landed.push_back(o.box.to_unit(act));
      l.add(Transition{s.state, s.goal, act, r.outcome, !r.landed()});
    }
    ASSERT_GE(landed.size(), 5u);
    EXPECT_EQ(l.train(1).steps, 1);  // freezes the normalisation
    const auto snap = l.snapshot();
    if (!on) {
      EXPECT_EQ(snap->action_norm.mean, Eigen::VectorXd::Zero(3));
      EXPECT_EQ(snap->action_norm.scale, Eigen::VectorXd::Ones(3));
      continue;
    }
    Eigen::Vector3d m = Eigen::Vector3d::Zero(), v = Eigen::Vector3d::Zero();
    for (const auto& u : landed) m += u;
    m /= static_cast<double>(landed.size());
    for (const auto& u : landed) v += (u - m).cwiseAbs2();
    v /= static_cast<double>(landed.size());
    for (int i = 0; i < 3; ++i) {
      EXPECT_NEAR(snap->action_norm.mean(i), m(i), 1e-12);
      EXPECT_NEAR(snap->action_norm.scale(i), std::sqrt(v(i)), 1e-12);
    }
    // The warm-up noise (6 deg, 6 deg, 0.3 m/s) is 0.11-0.22 box units: the standardised
    // critic input is about 5-9 times larger than the box units it replaces.
    EXPECT_LT(snap->action_norm.scale.maxCoeff(), 0.3);
    EXPECT_GT(snap->action_norm.scale.minCoeff(), 0.05);
  }
}

TEST_F(LearnerTest, ZeroLossWeightLeavesTheHeightOutputRowUntrained) {
  LearnerOptions o = small(Algorithm::kAprg);
  o.outcome_loss_weights = Eigen::Vector3d(1.0, 1.0, 0.0);
  const Mlp init = Learner(o).snapshot()->critics[0];
  auto l = trained_learner(o, 20);
  const auto snap = l->snapshot();
  const Mlp& trained = snap->critics[0];
  const auto& w0 = init.layers.back().weight;
  const auto& w1 = trained.layers.back().weight;
  // Rows 0, 1 (landing x, y) trained; row 2 (height) has a zero gradient: Adam leaves it as it was.
  EXPECT_GT((w1.row(0) - w0.row(0)).cwiseAbs().maxCoeff(), 1e-4);
  EXPECT_GT((w1.row(1) - w0.row(1)).cwiseAbs().maxCoeff(), 1e-4);
  EXPECT_EQ(w1.row(2), w0.row(2));
  EXPECT_EQ(trained.layers.back().bias(2), init.layers.back().bias(2));
  EXPECT_NE(trained.layers.back().bias(0), init.layers.back().bias(0));
}

TEST_F(LearnerTest, LearningRateScheduleScalesTheUpdatesAfterTheWarmup) {
  // The same data and seed; one learner keeps its rates, the other's decay to 1e-6 of them
  // after its first post-warm-up call. Over the later calls its weights move ~1e-6 as far.
  auto moved_after_first_call = [](LearnerOptions o) {
    PaperSimulation sim;
    std::mt19937_64 rng(4);
    Learner l(o);
    Mlp first;
    for (int e = 0; e < 20; ++e) {
      const Situation s = sim.next(rng);
      const ActionVector act = o.box.clamp(o.safe_action + ActionVector(0.02 * (e % 5 - 2), 0.03 * (e % 3 - 1), 0.1 * (e % 4)));
      const StrokeResult r = sim.execute(s, act, rng);
      l.add(Transition{s.state, s.goal, act, r.outcome, !r.landed()});
      l.train();
      if (e + 1 == o.warmup_episodes) first = l.snapshot()->critics[0];
    }
    return max_abs_diff(l.snapshot()->critics[0], first);
  };
  LearnerOptions o = small(Algorithm::kAprg);
  const double constant = moved_after_first_call(o);
  o.lr_half_life = 1e-3;
  o.lr_min_fraction = 1e-6;
  const double decayed = moved_after_first_call(o);
  EXPECT_GT(constant, 1e-3);
  EXPECT_LT(decayed, 1e-4 * constant);
  EXPECT_GT(decayed, 0.0);
}

TEST_F(LearnerTest, FailuresAreStoredWithThePseudoOutcomeAndBadTransitionsRefused) {
  Learner l(small(Algorithm::kPrg));
  StateVector s;
  s << 0.1, -0.3, 0.2, -4, 0, 1, 0, 100, 0;
  l.add(Transition{s, GoalVector(2.4, 0), ActionVector(0, 0, 1), OutcomeVector(9, 9, 9), true});
  const PolicyArchive a = l.to_archive();
  const auto& q = a.reals("buffer/outcome").reals;
  EXPECT_DOUBLE_EQ(q[0], 0.1);
  EXPECT_DOUBLE_EQ(q[1], -0.3);
  EXPECT_DOUBLE_EQ(q[2], 0.0);
  StateVector bad = s;
  bad(4) = std::nan("");
  EXPECT_THROW(l.add(Transition{bad, GoalVector(2.4, 0), ActionVector(0, 0, 1), OutcomeVector::Zero(), false}),
               std::invalid_argument);
}

TEST_F(LearnerTest, OptionsRoundTripAndRefuseBadValues) {
  LearnerOptions o = default_options(Algorithm::kTd3);
  o.critic_hidden = {32, 16, 8};
  o.critic_lr = 0.00123;
  o.seed = 99;
  const LearnerOptions back = options_from_json(options_to_json(o));
  EXPECT_EQ(back.algorithm, Algorithm::kTd3);
  EXPECT_EQ(back.critic_hidden, o.critic_hidden);
  EXPECT_DOUBLE_EQ(back.critic_lr, 0.00123);
  EXPECT_EQ(back.seed, 99u);
  LearnerOptions e = default_options(Algorithm::kAprg);
  e.critic_ensemble = 4;
  e.normalize_actions = !e.normalize_actions;
  e.lr_half_life = 80;
  e.lr_min_fraction = 0.25;
  e.outcome_loss_weights = Eigen::Vector3d(1.0, 0.5, 0.1);
  const LearnerOptions eb = options_from_json(options_to_json(e));
  EXPECT_EQ(eb.critic_ensemble, 4);
  EXPECT_EQ(eb.normalize_actions, e.normalize_actions);
  EXPECT_DOUBLE_EQ(eb.lr_half_life, 80);
  EXPECT_DOUBLE_EQ(eb.lr_min_fraction, 0.25);
  EXPECT_EQ(eb.outcome_loss_weights, e.outcome_loss_weights);
  LearnerOptions z;
  EXPECT_THROW(set_option(z, "critic_ensemble", "0"); z.validate(), std::invalid_argument);
  EXPECT_THROW(set_option(z, "normalize_actions", "2"), std::invalid_argument);
  EXPECT_THROW(set_option(z, "outcome_loss_weights", "1,1"), std::invalid_argument);
  LearnerOptions zw;
  zw.outcome_loss_weights = Eigen::Vector3d::Zero();
  EXPECT_THROW(zw.validate(), std::invalid_argument);
  LearnerOptions x;
  set_option(x, "safe_action", "0.1,-0.2,1.5");
  EXPECT_DOUBLE_EQ(x.safe_action(2), 1.5);
  EXPECT_THROW(set_option(x, "critic_lr", "fast"), std::invalid_argument);
  EXPECT_THROW(set_option(x, "no_such_key", "1"), std::invalid_argument);
  EXPECT_THROW(set_option(x, "critic_hidden", "64,0"), std::invalid_argument);
  LearnerOptions y;
  y.safe_action(2) = 10;  // outside the box
  EXPECT_THROW(y.validate(), std::invalid_argument);
  EXPECT_THROW(options_from_json("[1,2]"), std::invalid_argument);
  EXPECT_THROW(options_from_json("{\"batch_size\": 0}"), std::invalid_argument);
}

namespace {

// The bounded learning runs of the suite: one seed, 70 episodes, the default hyperparameters
// with 15 training steps (about 2 s per run). APRG and PRG must clearly beat their warm-up
// (safe action + noise), and APRG must beat DDPG and TD3 on the same seed (the paper's Fig. 6
// ordering). The full comparison (5 seeds, 200 episodes) is `topspin learn-compare`
// (docs/learning.md) and, with TOPSPIN_LONG_TESTS=1, the test LearnerLong below.
TrainingRunResult bounded_run(Algorithm algo) {
  TrainingRunOptions run;
  run.episodes = 70;
  run.eval_every = 35;
  run.eval_balls = 30;
  LearnerOptions o = default_options(algo);
  o.train_steps = 15;
  o.seed = 3;
  PaperSimulation sim;
  TrainingRunResult x = run_training(sim, o, run);
  EXPECT_EQ(x.episodes.size(), 70u);
  EXPECT_EQ(x.evaluations.size(), 2u);
  if (!x.evaluations.empty()) EXPECT_EQ(x.evaluations.front().episode, 35);
  std::cout << to_string(algo) << ": warm-up " << 1000 * x.warmup_goal_error << " mm, last 50 "
            << 1000 * x.last50_goal_error << " mm, held-out after 70: " << 1000 * x.final_goal_error << " mm\n";
  return x;
}

void expect_clear_improvement(const TrainingRunResult& r) {
  EXPECT_GT(r.warmup_goal_error, 0.4);  // the safe action is far from the goals
  EXPECT_LT(r.final_goal_error, 0.3 * r.warmup_goal_error);
  std::vector<double> learned;
  for (const auto& e : r.episodes)
    if (!e.warmup) learned.push_back(e.goal_error);
  EXPECT_EQ(learned.size(), 40u);
  EXPECT_LT(mean_of(learned), 0.7 * r.warmup_goal_error);  // while still learning
}

}  // namespace

TEST_F(LearnerTest, BoundedRunAprgImprovesClearlyOverTheWarmup) {
  const TrainingRunResult r = bounded_run(Algorithm::kAprg);
  expect_clear_improvement(r);
  EXPECT_LT(r.final_goal_error, 0.2);
}

TEST_F(LearnerTest, BoundedRunPrgImprovesClearlyOverTheWarmup) {
  expect_clear_improvement(bounded_run(Algorithm::kPrg));
}

TEST_F(LearnerTest, BoundedRunAprgBeatsDdpgAndTd3OnTheSameSeed) {
  const TrainingRunResult aprg = bounded_run(Algorithm::kAprg);
  const TrainingRunResult ddpg = bounded_run(Algorithm::kDdpg);
  const TrainingRunResult td3 = bounded_run(Algorithm::kTd3);
  EXPECT_EQ(aprg.warmup_goal_error, ddpg.warmup_goal_error);  // same seed, same balls
  EXPECT_EQ(aprg.warmup_goal_error, td3.warmup_goal_error);
  EXPECT_LT(aprg.final_goal_error, ddpg.final_goal_error);
  EXPECT_LT(aprg.final_goal_error, td3.final_goal_error);
}

// The learning targets on the one-step simulation, measured exactly as `topspin learn-compare
// --seeds 5 --episodes 200` does (same seeds 1-5, same held-out test set of 100 balls): APRG's
// mean goal error after 200 episodes <= 40 mm (the paper: 40.6 mm) and below DDPG's and TD3's.
// Several minutes on one core; run with TOPSPIN_LONG_TESTS=1.
TEST(LearnerLong, AprgReachesFortyMillimetresAfter200EpisodesAndBeatsDdpgAndTd3OnFiveSeeds) {
  const char* env = std::getenv("TOPSPIN_LONG_TESTS");
  if (env == nullptr || std::string(env) != "1") GTEST_SKIP() << "set TOPSPIN_LONG_TESTS=1 (about 6 minutes)";
  set_torch_threads(1);
  const EnvironmentFactory make_env = [] { return std::make_unique<PaperSimulation>(); };
  const TrainingRunOptions run;  // 200 episodes, evaluation of 100 balls every 25
  std::map<Algorithm, double> at200;
  for (Algorithm algo : {Algorithm::kAprg, Algorithm::kDdpg, Algorithm::kTd3}) {
    LearnerOptions o = default_options(algo);
    o.goal_region = PaperSimulationOptions{}.goals;
    const SeedSummary s = run_seeds(make_env, o, run, 5, 1, false);
    ASSERT_EQ(s.final_errors.size(), 5u);
    at200[algo] = mean_of(s.final_errors);
    std::cout << to_string(algo) << ": mean goal error after 200 episodes " << 1000 * at200[algo] << " mm, last 50 "
              << 1000 * mean_of(s.last50_errors) << " mm\n";
  }
  EXPECT_LE(at200[Algorithm::kAprg], 0.040);
  EXPECT_LT(at200[Algorithm::kAprg], at200[Algorithm::kDdpg]);
  EXPECT_LT(at200[Algorithm::kAprg], at200[Algorithm::kTd3]);
}
