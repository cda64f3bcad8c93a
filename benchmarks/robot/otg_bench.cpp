// Compute time of the trajectory generator per call for 6 axes (target: typical <= 10 us,
// p99.9 <= 100 us), with the latency distribution over many seeded random cases:
//   Random:  states and targets anywhere inside the KR6 R900 sixx limits, target velocities up to
//            the limits (a third at exactly +-V);
//   Replan:  the every-4-ms update of a running stroke: from the state 4 ms into the previous
//            trajectory to a target moved by up to 5 mm-equivalent in joint space.
// Each benchmark iteration is one generate_trajectory call; the counters p50_us ... max_us are
// the percentiles of the individually timed calls (wall clock, steady_clock), cpu_p50_us ...
// cpu_max_us the same in thread CPU time (CLOCK_THREAD_CPUTIME_ID: excludes the time the thread
// was preempted, which dominates the wall-clock tail on a shared, loaded machine), and histograms
// of both are printed at the end.
#include "topspin/domain/robot_model.h"
#include "topspin/robot/otg.h"

#include <benchmark/benchmark.h>

#include <time.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>
#include <random>
#include <vector>

namespace {

using topspin::robot::OtgInput;
using topspin::robot::OtgOutput;

OtgInput kr6_input() {
  const auto l = topspin::domain::kr6r900sixx_joint_limits();
  OtgInput in;
  in.resize(6);
  in.max_velocity = l.velocity_max;
  in.max_acceleration = l.acceleration_max;
  in.max_jerk = l.jerk_max;
  return in;
}

std::vector<OtgInput> random_cases(int n) {
  std::mt19937_64 rng(12345);
  std::uniform_real_distribution<double> u(-1, 1), pos(0, 1);
  std::vector<OtgInput> cases;
  for (int c = 0; c < n; ++c) {
    OtgInput in = kr6_input();
    for (int i = 0; i < 6; ++i) {
      const double V = in.max_velocity[i], A = in.max_acceleration[i], J = in.max_jerk[i];
      in.position[i] = 2 * u(rng);
      in.acceleration[i] = A * u(rng);
      const double drift = in.acceleration[i] * std::abs(in.acceleration[i]) / (2 * J);
      const double lo = std::max(-V, -V - drift), hi = std::min(V, V - drift);
      in.velocity[i] = lo + (hi - lo) * pos(rng);
      in.target_position[i] = 2 * u(rng);
      in.target_velocity[i] = (c % 3 == 0) ? std::copysign(V, u(rng)) : V * u(rng);
    }
    cases.push_back(in);
  }
  return cases;
}

std::vector<OtgInput> replan_cases(int n) {
  std::mt19937_64 rng(777);
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<OtgInput> cases;
  OtgOutput out;
  while (static_cast<int>(cases.size()) < n) {
    OtgInput in = kr6_input();
    for (int i = 0; i < 6; ++i) {
      in.position[i] = 1.2 * u(rng);
      in.target_position[i] = in.position[i] + 0.8 * u(rng);
      in.target_velocity[i] = 0.3 * in.max_velocity[i] * u(rng);
    }
    in.minimum_duration = 0.3 + 0.2 * (u(rng) + 1);
    if (topspin::robot::generate_trajectory(in, &out) != topspin::robot::OtgStatus::kOk) continue;
    // Walk along it in 4 ms steps, moving the target a little every step.
    for (double t = 0.004; t < out.trajectory.duration() && static_cast<int>(cases.size()) < n; t += 0.004) {
      OtgInput step = in;
      topspin::robot::OtgVector p, v, a;
      out.trajectory.at(t, &p, &v, &a);
      step.position = p;
      step.velocity = v;
      step.acceleration = a;
      for (int i = 0; i < 6; ++i) step.target_position[i] += 0.005 * u(rng);
      step.minimum_duration = std::max(0.0, in.minimum_duration - t);
      cases.push_back(step);
    }
  }
  return cases;
}

void report(benchmark::State& state, std::vector<double>& us, const char* name, const char* prefix) {
  if (us.empty()) return;
  std::sort(us.begin(), us.end());
  auto pct = [&](double q) { return us[std::min(us.size() - 1, static_cast<std::size_t>(q * us.size()))]; };
  const std::string p(prefix);
  state.counters[p + "p50_us"] = pct(0.5);
  state.counters[p + "p90_us"] = pct(0.9);
  state.counters[p + "p99_us"] = pct(0.99);
  state.counters[p + "p99.9_us"] = pct(0.999);
  state.counters[p + "max_us"] = us.back();
  const double edges[] = {1, 2, 3, 4, 5, 6, 7, 8, 10, 12, 15, 20, 30, 50, 100, 1e9};
  const char* kind = p == "cpu_" ? "thread-CPU-time" : p == "min3_" ? "per-case min-of-3 wall-clock" : "wall-clock";
  std::printf("\n%s: %zu calls, %s latency histogram (us):\n", name, us.size(), kind);
  double lo = 0;
  std::size_t i = 0;
  for (double e : edges) {
    std::size_t c = 0;
    while (i < us.size() && us[i] < e) {
      ++c;
      ++i;
    }
    if (c) std::printf("  [%5.0f, %5.0f): %8zu  %7.3f %%\n", lo, e > 1e8 ? INFINITY : e, c, 100.0 * c / us.size());
    lo = e;
  }
}

double thread_cpu_us() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec * 1e6 + ts.tv_nsec * 1e-3;
}

void run(benchmark::State& state, const std::vector<OtgInput>& cases, const char* name) {
  OtgOutput out;
  std::vector<double> us, cpu;
  us.reserve(1 << 20);
  cpu.reserve(1 << 20);
  std::size_t k = 0, failures = 0;
  for (auto _ : state) {
    const OtgInput& in = cases[k++ % cases.size()];
    const double c0 = thread_cpu_us();
    const auto t0 = std::chrono::steady_clock::now();
    const auto s = topspin::robot::generate_trajectory(in, &out);
    const auto t1 = std::chrono::steady_clock::now();
    const double c1 = thread_cpu_us();
    benchmark::DoNotOptimize(out.trajectory.duration());
    failures += s != topspin::robot::OtgStatus::kOk;
    if (us.size() < us.capacity()) {
      us.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
      cpu.push_back(c1 - c0);
    }
  }
  state.counters["failures"] = static_cast<double>(failures);
  report(state, us, name, "");
  report(state, cpu, name, "cpu_");
}

// The intrinsic cost of each case: the minimum of 3 timed runs of the same case (scheduling noise
// of a shared machine removed; each iteration is 3 calls).
void run_min_of_3(benchmark::State& state, const std::vector<OtgInput>& cases, const char* name) {
  OtgOutput out;
  std::vector<double> us;
  us.reserve(1 << 20);
  std::size_t k = 0;
  for (auto _ : state) {
    const OtgInput& in = cases[k++ % cases.size()];
    double best = 1e300;
    for (int rep = 0; rep < 3; ++rep) {
      const auto t0 = std::chrono::steady_clock::now();
      topspin::robot::generate_trajectory(in, &out);
      const auto t1 = std::chrono::steady_clock::now();
      benchmark::DoNotOptimize(out.trajectory.duration());
      best = std::min(best, std::chrono::duration<double, std::micro>(t1 - t0).count());
    }
    if (us.size() < us.capacity()) us.push_back(best);
  }
  report(state, us, name, "min3_");
}

void BM_Otg6Axes_Random(benchmark::State& state) {
  static const std::vector<OtgInput> cases = random_cases(100000);
  run(state, cases, "Otg6Axes_Random");
}
BENCHMARK(BM_Otg6Axes_Random)->Iterations(200000);

void BM_Otg6Axes_Replan4ms(benchmark::State& state) {
  static const std::vector<OtgInput> cases = replan_cases(100000);
  run(state, cases, "Otg6Axes_Replan4ms");
}
BENCHMARK(BM_Otg6Axes_Replan4ms)->Iterations(200000);

void BM_Otg6Axes_Random_PerCaseMinOf3(benchmark::State& state) {
  static const std::vector<OtgInput> cases = random_cases(100000);
  run_min_of_3(state, cases, "Otg6Axes_Random_PerCaseMinOf3");
}
BENCHMARK(BM_Otg6Axes_Random_PerCaseMinOf3)->Iterations(100000);

void BM_Otg6Axes_Replan4ms_PerCaseMinOf3(benchmark::State& state) {
  static const std::vector<OtgInput> cases = replan_cases(100000);
  run_min_of_3(state, cases, "Otg6Axes_Replan4ms_PerCaseMinOf3");
}
BENCHMARK(BM_Otg6Axes_Replan4ms_PerCaseMinOf3)->Iterations(100000);

void BM_OtgOneAxis(benchmark::State& state) {
  static const std::vector<OtgInput> cases = random_cases(10000);
  std::size_t k = 0;
  for (auto _ : state) {
    const OtgInput& in = cases[k++ % cases.size()];
    topspin::robot::AxisProblem p;
    p.start = {in.position[0], in.velocity[0], in.acceleration[0]};
    p.target_position = in.target_position[0];
    p.target_velocity = in.target_velocity[0];
    p.limits = {in.max_velocity[0], in.max_acceleration[0], in.max_jerk[0]};
    topspin::robot::AxisSolver s;
    benchmark::DoNotOptimize(s.solve(p));
    topspin::robot::AxisTrajectory tr;
    benchmark::DoNotOptimize(s.trajectory(s.feasibility().minimum_duration(), &tr));
  }
}
BENCHMARK(BM_OtgOneAxis);

}  // namespace

BENCHMARK_MAIN();
