// Google Benchmark for the ball physics and the estimators. Targets:
//   BM_PredictToPlane/record:1   a ~1 s flight to the hitting plane, RK4 at 1 ms   <= 50 us
//   BM_Update<ekf>, BM_Update<polynomial>   per observation                      <= 10 us
//   BM_Update<lm> (window full, 30 observations)                                 <= 1 ms
//   BM_SpinFit (one fit on the observations of a whole pre-bounce flight)        <= 100 us
// Baselines in the same run: BM_Baseline_Rk4Integrate (the same 1 s of RK4 steps without
// events or samples) for the prediction, BM_Update<lm_numeric> (the dissertation's
// finite-difference Jacobian) for the LM, BM_Baseline_CubicFit for the spin fit.
// For the BM_Update_* benchmarks one iteration is one update() (the Time/CPU columns).
#include <benchmark/benchmark.h>

#include <memory>

#include "test_support.h"
#include "topspin/estimation/curve_fit_estimator.h"
#include "topspin/estimation/ekf_estimator.h"
#include "topspin/estimation/lm_state_estimator.h"
#include "topspin/estimation/magnus_spin_fit.h"
#include "topspin/estimation/polynomial_state_estimator.h"
#include "topspin/estimation/trajectory_polynomial.h"

namespace tb = topspin::ball_test;
namespace td = topspin::domain;
namespace te = topspin::estimation;

namespace {

// A slow lob from the opponent's end with some topspin: 1.00 s to the hitting plane.
td::BallState lob() { return tb::launch({-3.57, 0.1, 4.5}, {0, -20, 5}); }

void BM_PredictToPlane(benchmark::State& state) {
  const td::BallFlightModel m;
  td::PredictionOptions o;
  o.record_samples = state.range(0) != 0;
  const td::BallState s = lob();
  double flight = 0;
  for (auto _ : state) {
    const auto p = td::predict_to_plane(m, s, o);
    benchmark::DoNotOptimize(p.hit);
    flight = p.hit ? p.hit->t - s.t : -1;
  }
  state.counters["flight_s"] = flight;
}
BENCHMARK(BM_PredictToPlane)->Arg(1)->Arg(0)->ArgName("record")->Unit(benchmark::kMicrosecond);

void BM_Baseline_Rk4Integrate(benchmark::State& state) {
  const td::BallFlightModel m;
  const td::BallState s = lob();
  for (auto _ : state) {
    auto e = m.integrate(s, 1.0, 1e-3, td::Integrator::kRk4);
    benchmark::DoNotOptimize(e.position);
  }
}
BENCHMARK(BM_Baseline_Rk4Integrate)->Unit(benchmark::kMicrosecond);

void BM_PredictToPlane_Euler(benchmark::State& state) {
  const td::BallFlightModel m;
  td::PredictionOptions o;
  o.integrator = td::Integrator::kEuler;
  const td::BallState s = lob();
  for (auto _ : state) {
    const auto p = td::predict_to_plane(m, s, o);
    benchmark::DoNotOptimize(p.hit);
  }
}
BENCHMARK(BM_PredictToPlane_Euler)->Unit(benchmark::kMicrosecond);

// A long observation stream: the topspin flight before its bounce (150 Hz, 2 mm noise).
const std::vector<te::Observation>& stream() {
  static const std::vector<te::Observation> obs = [] {
    const td::BallFlightModel m;
    const auto truth = tb::simulate_truth(m, tb::launch({-5.5, 0.2, 2.25}, {0, -150, 0}), 0.6);
    return tb::observe(truth, 0.002, 42, [](const tb::TruthSample& s) { return !s.post_bounce; });
  }();
  return obs;
}

std::unique_ptr<te::StateEstimator> make(const std::string& kind) {
  const td::BallFlightModel m;
  if (kind == "ekf") return std::make_unique<te::EkfEstimator>(m);
  if (kind == "polynomial") return std::make_unique<te::PolynomialStateEstimator>();
  if (kind == "lm") return std::make_unique<te::LmStateEstimator>(m);
  if (kind == "lm_numeric") {
    te::LmStateOptions o;
    o.differentiation = te::Differentiation::kNumericCentral;
    return std::make_unique<te::LmStateEstimator>(m, o);
  }
  return std::make_unique<te::CurveFitEstimator>(m);
}

// Steady-state update cost: the estimator is pre-filled with `prefill` observations of the
// flight (outside the timing); each iteration feeds the next one; at the end of the flight the
// estimator is reset and pre-filled again (outside the timing).
void update_bench(benchmark::State& state, const std::string& kind, std::size_t prefill) {
  const auto& obs = stream();
  auto est = make(kind);
  est->set_spin({0, -150, 0});
  std::size_t i = 0;
  auto refill = [&] {
    est->reset();
    for (i = 0; i < prefill; ++i) est->update(obs[i]);
  };
  refill();
  for (auto _ : state) {
    if (i == obs.size()) {
      state.PauseTiming();
      refill();
      state.ResumeTiming();
    }
    auto e = est->update(obs[i++]);
    benchmark::DoNotOptimize(e.state.position);
  }
  state.counters["observations"] = static_cast<double>(obs.size());
}

void BM_Update_Ekf(benchmark::State& s) { update_bench(s, "ekf", 3); }
void BM_Update_Polynomial(benchmark::State& s) { update_bench(s, "polynomial", 10); }
void BM_Update_Lm30(benchmark::State& s) { update_bench(s, "lm", 30); }
void BM_Update_Lm30_NumericBaseline(benchmark::State& s) { update_bench(s, "lm_numeric", 30); }
void BM_Update_CurveFit(benchmark::State& s) { update_bench(s, "curve_fit", 10); }
BENCHMARK(BM_Update_Ekf)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Update_Polynomial)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Update_Lm30)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Update_Lm30_NumericBaseline)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Update_CurveFit)->Unit(benchmark::kMicrosecond);

void BM_SpinFit(benchmark::State& state) {
  const td::BallFlightModel m;
  const auto& obs = stream();
  te::SpinEstimate e;
  for (auto _ : state) {
    e = te::fit_spin(obs, m);
    benchmark::DoNotOptimize(e.spin);
  }
  state.counters["observations"] = static_cast<double>(obs.size());
  state.counters["spin_y"] = e.spin.y();
}
BENCHMARK(BM_SpinFit)->Unit(benchmark::kMicrosecond);

void BM_Baseline_CubicFit(benchmark::State& state) {
  const auto& obs = stream();
  for (auto _ : state) {
    auto p = te::TrajectoryPolynomial::fit(obs, 3);
    benchmark::DoNotOptimize(p);
  }
}
BENCHMARK(BM_Baseline_CubicFit)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
