// Triangulation speed: 4 (and 2, 5) views of the default rig with 0.5 px noise, iterative
// (target <= 20 us for 4 views) against the linear DLT baseline in the same run.
// The full call is measured: undistortion of every pixel, solves, gating, reprojection errors.
#include <benchmark/benchmark.h>

#include <random>

#include "topspin/vision/triangulation.h"

namespace {

using topspin::vision::PixelObservation;
using topspin::vision::TriangulationMethod;
using topspin::vision::TriangulationOptions;
using topspin::vision::Triangulator;

// 256 noisy observation sets of random points in the flight volume, seen by `n_cams` cameras.
std::vector<std::vector<PixelObservation>> make_inputs(const Triangulator& tri, int n_cams) {
  std::mt19937_64 rng(2022);
  std::uniform_real_distribution<double> ux(0.3, 2.4), uy(-0.25, 0.25), uz(0.05, 0.4);
  std::normal_distribution<double> noise(0, 0.5);
  std::vector<std::vector<PixelObservation>> inputs;
  while (inputs.size() < 256) {
    const Eigen::Vector3d p(ux(rng), uy(rng), uz(rng));
    std::vector<PixelObservation> obs;
    for (int c = 0; c < n_cams; ++c) {
      const auto px = tri.rig().cameras[static_cast<std::size_t>(c)].project(p);
      if (!px || !tri.rig().cameras[static_cast<std::size_t>(c)].in_image(*px)) break;
      obs.push_back({static_cast<std::size_t>(c), *px + Eigen::Vector2d(noise(rng), noise(rng))});
    }
    if (static_cast<int>(obs.size()) == n_cams) inputs.push_back(obs);
  }
  return inputs;
}

void BM_Triangulate(benchmark::State& state, TriangulationMethod method) {
  TriangulationOptions opt;
  opt.method = method;
  const Triangulator tri(topspin::domain::default_camera_rig(), opt);
  const auto inputs = make_inputs(tri, static_cast<int>(state.range(0)));
  std::size_t i = 0;
  int ok = 0;
  for (auto _ : state) {
    const auto r = tri.triangulate(inputs[i++ & 255]);
    ok += r.ok();
    benchmark::DoNotOptimize(r.point);
  }
  state.counters["ok_fraction"] = static_cast<double>(ok) / static_cast<double>(state.iterations());
}

BENCHMARK_CAPTURE(BM_Triangulate, linear, TriangulationMethod::kLinear)->Arg(2)->Arg(4)->Arg(5)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Triangulate, iterative, TriangulationMethod::kIterative)->Arg(2)->Arg(4)->Arg(5)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
