// Speed of the stroke policies. Targets (issue 7): one suggestion <= 1 ms (APRG with its
// post-optimisation, and PRG), one update between strokes <= 100 ms; each benchmark reports
// its target as the counter "target_ms" (absolute targets: the baseline is the target itself).
// Wall time and CPU time are both printed; on a loaded machine the CPU column is the cost.
//
//   BM_Suggest/aprg        actor + 12 post-optimisation steps (forward-mode autodiff through
//                          the critic), default networks (64, 64), trained for 200 episodes' worth
//   BM_Suggest/prg, /ddpg  actor only
//   BM_UpdateBetweenStrokes/aprg, /td3   one train() call: train_steps (30) minibatch updates of
//                          critic(s) (APRG: an ensemble of 3, batched) and actor (libtorch, 1 thread) on a 200-transition buffer
//   BM_SnapshotExport      copying the networks out of libtorch for the control loop
//   BM_OneStepSimulation   one stroke of the paper's simulation (racket bounce + return flight)
//   BM_IncomingBall        drawing one incoming ball (aiming + prediction to the plane)
#include <random>

#include <benchmark/benchmark.h>

#include "topspin/policy/learner.h"
#include "topspin/policy/paper_simulation.h"

namespace topspin::policy {
namespace {

// A learner with 200 transitions of the simulation and some training.
std::unique_ptr<Learner> make_learner(Algorithm algo) {
  set_torch_threads(1);
  LearnerOptions o = default_options(algo);
  auto l = std::make_unique<Learner>(o);
  PaperSimulation sim;
  std::mt19937_64 rng(1);
  std::normal_distribution<double> g(0, 1);
  for (int i = 0; i < 200; ++i) {
    const Situation s = sim.next(rng);
    ActionVector a = o.safe_action;
    for (int k = 0; k < 3; ++k) a(k) += o.warmup_noise(k) * g(rng);
    a = o.box.clamp(a);
    const StrokeResult r = sim.execute(s, a, rng);
    l->add(Transition{s.state, s.goal, a, r.outcome, !r.landed()});
  }
  l->train(200);
  return l;
}

void BM_Suggest(benchmark::State& state, Algorithm algo) {
  auto l = make_learner(algo);
  const auto snap = l->snapshot();
  PaperSimulation sim;
  std::mt19937_64 rng(2);
  std::vector<Situation> balls;
  for (int i = 0; i < 64; ++i) balls.push_back(sim.next(rng));
  std::size_t k = 0;
  for (auto _ : state) {
    const Situation& s = balls[k++ % balls.size()];
    benchmark::DoNotOptimize(snap->suggest(s.state, s.goal));
  }
  state.counters["target_ms"] = 1.0;
  state.counters["post_opt_steps"] = snap->post_opt_steps;
}
BENCHMARK_CAPTURE(BM_Suggest, aprg, Algorithm::kAprg)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Suggest, prg, Algorithm::kPrg)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Suggest, ddpg, Algorithm::kDdpg)->Unit(benchmark::kMicrosecond);

void BM_UpdateBetweenStrokes(benchmark::State& state, Algorithm algo) {
  auto l = make_learner(algo);
  for (auto _ : state) {
    const TrainStats st = l->train();
    benchmark::DoNotOptimize(st.critic_loss);
    benchmark::DoNotOptimize(l->snapshot());  // the hand-over is part of the update
  }
  state.counters["target_ms"] = 100.0;
  state.counters["train_steps"] = l->options().train_steps;
}
BENCHMARK_CAPTURE(BM_UpdateBetweenStrokes, aprg, Algorithm::kAprg)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_UpdateBetweenStrokes, td3, Algorithm::kTd3)->Unit(benchmark::kMillisecond);

void BM_SnapshotExport(benchmark::State& state) {
  auto l = make_learner(Algorithm::kAprg);
  for (auto _ : state) benchmark::DoNotOptimize(l->snapshot());
}
BENCHMARK(BM_SnapshotExport)->Unit(benchmark::kMicrosecond);

void BM_OneStepSimulation(benchmark::State& state) {
  PaperSimulation sim;
  std::mt19937_64 rng(3);
  std::vector<Situation> balls;
  for (int i = 0; i < 64; ++i) balls.push_back(sim.next(rng));
  std::size_t k = 0;
  const ActionVector a(0.0, 0.0, 1.2);
  for (auto _ : state) benchmark::DoNotOptimize(sim.execute(balls[k++ % balls.size()], a, rng));
}
BENCHMARK(BM_OneStepSimulation)->Unit(benchmark::kMicrosecond);

void BM_IncomingBall(benchmark::State& state) {
  IncomingBallGenerator gen;
  std::mt19937_64 rng(4);
  for (auto _ : state) benchmark::DoNotOptimize(gen.sample(rng));
}
BENCHMARK(BM_IncomingBall)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace topspin::policy

BENCHMARK_MAIN();
