// Speed of the stroke policies. Targets: one suggestion <= 1 ms (APRG with its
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
// The pieces of one suggestion of policy/LearnedStroke in the drills (graphs/drill_common.yaml),
// for a drill ball at the plane x = 0.3 m:
//   BM_DrillSuggestion     OnlineLearner::suggest with the model base (policy/ModelStroke's
//                          stroke, 1.2 / 1.6 m/s) and the APRG residual (actor + post-optimisation)
//   BM_HitStateCheck/...   MotionPlanner::check_hitting_state of its racket state (the reach
//                          check, per candidate point): a reachable one (centre) and one the
//                          planner refuses (a wide ball, 0.6 m out)
//   BM_FlightStateAfter    the ball 20 ms later by the flight model (per candidate point)
// A prediction costs one suggestion and one check; a stroke moved by the reach check adds one
// more suggestion and a check and a flight step per 20 ms tried (at most 3 suggestions).
#include <random>

#include <benchmark/benchmark.h>

#include "topspin/policy/learner.h"
#include "topspin/policy/model_stroke.h"
#include "topspin/policy/online_learner.h"
#include "topspin/policy/paper_simulation.h"
#include "topspin/policy/stroke_action.h"
#include "topspin/robot/motion_planner.h"
#include "topspin/robot/racket_frames.h"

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

// The drills' model base (graphs/drill_common.yaml's flight constants).
ModelStrokeOptions drill_model() {
  ModelStrokeOptions m;
  m.speeds = {1.2, 1.6};
  m.flight.k_d_override = 0.131837;
  m.flight.k_m_override = 0.00259503;
  m.flight.gravity = 9.56353;
  m.target = GoalVector(2.4, 0.0);
  return m;
}

// A drill ball at the hitting plane: rising after the bounce, topspin.
StateVector drill_ball(double y) {
  return make_state(Eigen::Vector3d(0.3, y, 0.2), Eigen::Vector3d(-4.0, 0.3 * y, 1.0), Eigen::Vector3d(0, -120, 0));
}

void BM_DrillSuggestion(benchmark::State& state) {
  OnlineLearnerOptions o;
  o.mode = OnlineLearnerOptions::Mode::kFrozen;
  const ModelStrokeOptions m = drill_model();
  o.base_policy = [m](const StateVector& s) { return model_stroke(s, m).action; };
  OnlineLearner online(make_learner(Algorithm::kAprg), o);
  const StateVector balls[] = {drill_ball(0.0), drill_ball(0.2), drill_ball(-0.3)};
  std::int64_t flight = 0;
  for (auto _ : state) benchmark::DoNotOptimize(online.suggest(flight++ / 40, balls[flight % 3], false));
  state.counters["target_ms"] = 1.0;
}
BENCHMARK(BM_DrillSuggestion)->Unit(benchmark::kMicrosecond);

void BM_HitStateCheck(benchmark::State& state, double y) {
  domain::RobotModelOptions mo = domain::kr6r900sixx_default_options();
  mo.flange_from_tool.translation() = Eigen::Vector3d(0.15, 0, -0.1);  // sim_rally.yaml's adapter
  const domain::RobotModel model(mo);
  const robot::MotionPlannerOptions po = robot::default_motion_planner_options(model);
  const robot::MotionPlanner planner(model, po);
  const StateVector ball = drill_ball(y);
  const RacketState r = racket_state_for(model_stroke(ball, drill_model()).action, ball.head<3>(), 0.0, 0.02);
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = robot::tool_rotation_from_message(r.orientation);
  pose.translation() = r.position;
  bool ok = false;
  for (auto _ : state) {
    ok = planner.check_hitting_state(pose, r.velocity, po.ready_q).ok;
    benchmark::DoNotOptimize(ok);
  }
  state.counters["passes"] = ok;
}
BENCHMARK_CAPTURE(BM_HitStateCheck, centre, 0.0)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_HitStateCheck, wide, 0.6)->Unit(benchmark::kMicrosecond);

void BM_FlightStateAfter(benchmark::State& state) {
  const ModelStrokeOptions m = drill_model();
  const StateVector ball = drill_ball(0.3);
  for (auto _ : state) benchmark::DoNotOptimize(flight_state_after(ball, 0.02, m));
}
BENCHMARK(BM_FlightStateAfter)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace topspin::policy

BENCHMARK_MAIN();
