// policy/ModelStroke is called for every prediction (150 Hz per camera rate in the rally), and
// policy inference should stay <= 1 ms per suggestion; the heuristic is the baseline.
#include <benchmark/benchmark.h>

#include "topspin/policy/heuristic_stroke.h"
#include "topspin/policy/model_stroke.h"

namespace {

using namespace topspin::policy;

// A rally ball at the hitting plane: topspin after the bounce, and a backspin ball turned toward rolling.
StateVector ball(int k) {
  StateVector s;
  if (k % 2 == 0) s << 0.3, 0.05, 0.19, -3.5, 0.1, 1.2, 0.0, -160.0, 10.0;
  else s << 0.3, -0.1, 0.23, -2.9, 0.0, 0.8, 0.0, -15.0, 0.0;
  return s;
}

void BM_ModelStroke(benchmark::State& st) {
  ModelStrokeOptions o;
  int k = 0;
  for (auto _ : st) benchmark::DoNotOptimize(model_stroke(ball(k++), o));
}
BENCHMARK(BM_ModelStroke)->Unit(benchmark::kMicrosecond);

void BM_PredictReturn(benchmark::State& st) {
  ModelStrokeOptions o;
  int k = 0;
  for (auto _ : st) benchmark::DoNotOptimize(predict_return(ball(k++), ActionVector(0.0, -0.1, 1.2), o));
}
BENCHMARK(BM_PredictReturn)->Unit(benchmark::kMicrosecond);

void BM_HeuristicStroke(benchmark::State& st) {
  HeuristicOptions o;
  int k = 0;
  for (auto _ : st) benchmark::DoNotOptimize(heuristic_stroke(ball(k++), o));
}
BENCHMARK(BM_HeuristicStroke)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
