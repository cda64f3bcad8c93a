// Speed of the ball detectors and of the renderer, on this machine, with the
// baseline in the same run.
//
// Detectors (dissertation section 3.1 / Table 4.1: updated 0.15 ms per 160x160 ROI and 0.9 ms per
// 1280x1024 frame, >= 2x faster than the 2018 pipeline): both run on the same rendered frames of
// cam0 (a rally, ball in view throughout; noise on). "ROI": the detector is primed on the first
// frames so that every timed frame is searched in the 160x160 window only (no whole-image retry
// after a miss; roi_only_fraction reports the share); "whole image": ROI tracking off. Time per frame = iteration time / timed frames (counter s_per_frame).
// Rendering: the four Chameleon3-like cameras of the default rig at 150 fps rendering a rally
// (robot and player moving) on 2 threads; realtime_factor = (1/150 s) / (time per rig frame).
// Single-threaded OpenCV (cv::setNumThreads(1)): each detector instance runs on its own thread
// in the system, so its own speed is measured.
// At the end a summary prints the per-frame times, the speed-ups against the 2018 baseline and
// whether each target is met.
#include <benchmark/benchmark.h>
#include <opencv2/core.hpp>

#include <cstdio>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "topspin/vision/detector_2018.h"
#include "topspin/vision/detector_red_difference.h"
#include "topspin/vision/render/eval_set.h"
#include "topspin/vision/render/rig_renderer.h"

namespace {

using namespace topspin;
using namespace topspin::vision;
using namespace topspin::vision::render;

constexpr int kPrimeFrames = 12;  // 7 warm-up + a few frames to establish the track

struct Frames {
  std::vector<cv::Mat> images;
  std::vector<double> times;
  domain::CameraModel camera;
};

const LabScene& lab() {
  static const LabScene scene;
  return scene;
}

const EvalSequence& rally() {
  static const EvalSequence seq = [] {
    EvalSetOptions o;
    o.rallies = 1;
    o.white_line_balls = 0;
    o.net_balls = 0;
    o.seed = 11;
    return make_eval_set(o).at(0);
  }();
  return seq;
}

// Rendered frames of cam0 during the first 0.45 s of the rally flight (the ball is in view).
const Frames& frames() {
  static const Frames f = [] {
    Frames out;
    out.camera = domain::default_camera_rig().cameras.at(0);
    CameraRenderer renderer(lab(), out.camera, RenderOptions{});
    const EvalSequence& seq = rally();
    const int first = 0, last = std::min<int>(static_cast<int>(seq.frames.size()), 10 + 68);
    for (int k = first; k < last; ++k) {
      const RenderedFrame r = renderer.render(DynamicScene(lab(), seq.frames[k]), k, k / seq.fps);
      out.images.push_back(r.image);
      out.times.push_back(r.mid_exposure_s());
    }
    return out;
  }();
  return f;
}

template <class Detector, class Options>
std::unique_ptr<BallDetector> make(bool roi) {
  Options o;
  o.common.use_roi = roi;
  if (roi) {
    // Time the 160x160 search itself: no whole-image retry after a miss, keep the track.
    o.common.retry_full_frame_on_roi_miss = false;
    o.common.roi.max_missed_frames = 10;
    o.common.roi.max_track_gap_s = 0.1;
  }
  o.common.expected_width = frames().camera.width;
  o.common.expected_height = frames().camera.height;
  return std::make_unique<Detector>("cam0", o);
}

// One iteration: a fresh detector, the first frames untimed (ball launch + ROI track), the
// rest timed.
template <class Detector, class Options>
void BM_Detect(benchmark::State& state, bool roi) {
  cv::setNumThreads(1);
  const Frames& f = frames();
  // Ball launch is at frame 10: prime until the track is established.
  const int prime = 10 + kPrimeFrames;
  const int timed = static_cast<int>(f.images.size()) - prime;
  int roi_frames = 0, found = 0, total = 0;
  for (auto _ : state) {
    state.PauseTiming();
    auto det = make<Detector, Options>(roi);
    for (int k = 0; k < prime; ++k) det->detect(f.images[k], f.times[k]);
    state.ResumeTiming();
    for (int k = prime; k < prime + timed; ++k) {
      const DetectionResult r = det->detect(f.images[k], f.times[k]);
      benchmark::DoNotOptimize(r.ball);
      roi_frames += r.used_roi && !r.searched_full_frame;
      found += r.status == DetectionStatus::kFound;
      ++total;
    }
  }
  state.counters["s_per_frame"] = benchmark::Counter(static_cast<double>(timed),
                                                     benchmark::Counter::kIsIterationInvariantRate |
                                                         benchmark::Counter::kInvert);
  state.counters["roi_only_fraction"] = total ? static_cast<double>(roi_frames) / total : 0.0;
  state.counters["found_fraction"] = total ? static_cast<double>(found) / total : 0.0;
}

void BM_Detector2018_Roi(benchmark::State& s) { BM_Detect<BallDetector2018, Detector2018Options>(s, true); }
void BM_DetectorUpdated_Roi(benchmark::State& s) { BM_Detect<RedDifferenceBallDetector, UpdatedDetectorOptions>(s, true); }
void BM_Detector2018_WholeImage(benchmark::State& s) { BM_Detect<BallDetector2018, Detector2018Options>(s, false); }
void BM_DetectorUpdated_WholeImage(benchmark::State& s) {
  BM_Detect<RedDifferenceBallDetector, UpdatedDetectorOptions>(s, false);
}
BENCHMARK(BM_Detector2018_Roi)->Unit(benchmark::kMillisecond)->MinTime(1.0);
BENCHMARK(BM_DetectorUpdated_Roi)->Unit(benchmark::kMillisecond)->MinTime(1.0);
BENCHMARK(BM_Detector2018_WholeImage)->Unit(benchmark::kMillisecond)->MinTime(1.0);
BENCHMARK(BM_DetectorUpdated_WholeImage)->Unit(benchmark::kMillisecond)->MinTime(1.0);

// The four ceiling cameras, one rig frame per iteration (cycling through the rally), 2 threads.
void BM_RenderRig4(benchmark::State& state) {
  const int threads = static_cast<int>(state.range(0));
  const domain::CameraRig full_rig = domain::default_camera_rig();
  const std::vector<domain::CameraModel> cams(full_rig.cameras.begin(), full_rig.cameras.begin() + 4);
  RigRenderer rig(lab(), cams, RenderOptions{}, threads);
  const EvalSequence& seq = rally();
  std::int64_t k = 0;
  for (auto _ : state) {
    const std::size_t i = static_cast<std::size_t>(k % static_cast<std::int64_t>(seq.frames.size()));
    auto out = rig.render(seq.frames[i], k, k / seq.fps);
    benchmark::DoNotOptimize(out.data());
    ++k;
  }
  state.counters["s_per_rig_frame"] =
      benchmark::Counter(1.0, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
  state.counters["realtime_factor"] = benchmark::Counter(1.0 / 150.0, benchmark::Counter::kIsIterationInvariantRate);
}
// Whole sequences (145 frames) per measurement, so the moving and the still parts both count.
// Wall-clock time (UseRealTime) and the CPU time of all threads (MeasureProcessCPUTime).
BENCHMARK(BM_RenderRig4)
    ->Arg(2)
    ->Arg(1)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(145 * 2)
    ->UseRealTime()
    ->MeasureProcessCPUTime();

// Collects the per-frame times for the summary.
class SummaryReporter : public benchmark::ConsoleReporter {
 public:
  void ReportRuns(const std::vector<Run>& runs) override {
    ConsoleReporter::ReportRuns(runs);
    for (const auto& r : runs) {
      for (const auto& [name, c] : r.counters) values[r.benchmark_name()][name] = c.value;
      if (r.iterations > 0) {
        values[r.benchmark_name()]["cpu_s_per_iteration"] = r.cpu_accumulated_time / r.iterations;
        values[r.benchmark_name()]["real_s_per_iteration"] = r.real_accumulated_time / r.iterations;
      }
    }
  }
  std::map<std::string, std::map<std::string, double>> values;
};

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  SummaryReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  // First benchmark whose name starts with `prefix` (names carry argument suffixes).
  auto get = [&](const std::string& prefix, const std::string& counter) {
    for (const auto& [name, counters] : reporter.values) {
      if (name.rfind(prefix, 0) != 0) continue;
      auto jt = counters.find(counter);
      if (jt != counters.end()) return jt->second;
    }
    return -1.0;
  };
  const double up_roi = get("BM_DetectorUpdated_Roi", "s_per_frame");
  const double old_roi = get("BM_Detector2018_Roi", "s_per_frame");
  const double up_full = get("BM_DetectorUpdated_WholeImage", "s_per_frame");
  const double old_full = get("BM_Detector2018_WholeImage", "s_per_frame");
  const double rtf2 = get("BM_RenderRig4/2/", "realtime_factor");
  const double cpu2 = get("BM_RenderRig4/2/", "cpu_s_per_iteration");
  const double cpu1 = get("BM_RenderRig4/1/", "cpu_s_per_iteration");
  std::printf("\nSummary (this machine; 2018 pipeline = baseline, same run):\n");
  if (up_roi > 0 && old_roi > 0) {
    std::printf("  ROI 160x160:    updated %.4f ms/frame, 2018 %.4f ms/frame, speed-up %.2fx  [targets <= 0.15 ms: %s, >= 2x: %s]\n",
                1e3 * up_roi, 1e3 * old_roi, old_roi / up_roi, up_roi <= 0.15e-3 ? "met" : "MISSED",
                old_roi / up_roi >= 2 ? "met" : "MISSED");
  }
  if (up_full > 0 && old_full > 0) {
    std::printf("  whole 1280x1024: updated %.4f ms/frame, 2018 %.4f ms/frame, speed-up %.2fx  [targets <= 0.9 ms: %s, >= 2x: %s]\n",
                1e3 * up_full, 1e3 * old_full, old_full / up_full, up_full <= 0.9e-3 ? "met" : "MISSED",
                old_full / up_full >= 2 ? "met" : "MISSED");
  }
  if (rtf2 > 0) {
    std::printf("  rendering 4 cameras @150 fps on 2 threads: %.2fx real time (wall clock, this load)  [target >= 0.5x: %s]\n",
                rtf2, rtf2 >= 0.5 ? "met" : "MISSED");
  }
  if (cpu2 > 0 && cpu1 > 0) {
    // What two otherwise idle cores reach: CPU time per rig frame split over 2 cores.
    const double cpu_factor = (1.0 / 150.0) / (cpu2 / 2.0);
    std::printf("  rendering CPU time per rig frame: %.2f ms on 2 threads, %.2f ms on 1 thread; with 2 idle cores: %.2fx real time  [target >= 0.5x: %s]\n",
                1e3 * cpu2, 1e3 * cpu1, cpu_factor, cpu_factor >= 0.5 ? "met" : "MISSED");
  }
  std::printf("  (load average at start: see the header; other processes share these 2 cores, so wall-clock figures overstate the cost.)\n");
  benchmark::Shutdown();
  return 0;
}
