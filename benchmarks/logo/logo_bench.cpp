// Speed of the spin camera's logo pipeline on this machine, with the baselines in the same run.
//
// Logo method (dissertation Table 4.3: image processing 0.3 ms per image on an i7-8700K): the
// image processing method (logo_image_processing.h) with and without the segment fit, on the
// same rendered crops (RenderedLogoSet, seed fixed, 64 x 64, noise on), the median reference
// filled beforehand so every timed crop runs the full pipeline. Baseline: the least any logo
// method does per crop, a dark threshold on the crop and the moments of the result
// (cv::threshold + cv::moments): what the full pipeline costs above reading the pixels once.
// Cropper (ball_cropper.h): the spin camera's 1920 x 400 frames of a rendered pass, background
// difference + virtual-camera crop per frame. Baseline: the frame difference alone (absdiff +
// threshold of the frame against the previous one), the part every motion-based detector pays.
// Single-threaded OpenCV (cv::setNumThreads(1)): each camera's pipeline runs on its own thread.
// The summary at the end prints the per-crop and per-frame times and whether the 0.3 ms target
// is met.
#include <benchmark/benchmark.h>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <cstdio>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "topspin/logo/ball_cropper.h"
#include "topspin/logo/logo_image_processing.h"
#include "topspin/logo/rendered_logo_set.h"
#include "topspin/vision/render/camera_renderer.h"
#include "topspin/vision/render/lab_scene.h"
#include "topspin/vision/render/scene_objects.h"

namespace {

using namespace topspin;
using namespace topspin::logo;
namespace vr = topspin::vision::render;

const std::vector<LogoSample>& crops() {
  static const std::vector<LogoSample> s = [] {
    RenderedLogoSetOptions o;
    o.seed = 5;
    RenderedLogoSet set(o);
    return set.random_samples(200);
  }();
  return s;
}

BallSeed seed_of(const LogoSample& s) {
  BallSeed b;
  b.center_px = s.crop.crop_center_px;
  b.radius_px = s.crop.crop_radius_px;
  return b;
}

void BM_LogoImageProcessing(benchmark::State& state, bool segment_fit) {
  LogoImageProcessingOptions o;
  o.segment_fit = segment_fit;
  LogoImageProcessing ip(domain::BallLogo{}, o);
  const auto& c = crops();
  for (const auto& s : c) ip.process(s.crop.image, seed_of(s));  // the reference is full
  std::size_t i = 0;
  int visible = 0;
  for (auto _ : state) {
    const LogoSample& s = c[i++ % c.size()];
    const LogoResult r = ip.process(s.crop.image, seed_of(s));
    visible += r.status == LogoStatus::kVisible;
    benchmark::DoNotOptimize(r.logo_view);
  }
  state.counters["s_per_crop"] = benchmark::Counter(1.0, benchmark::Counter::kIsIterationInvariantRate |
                                                               benchmark::Counter::kInvert);
  state.counters["visible_fraction"] = static_cast<double>(visible) / static_cast<double>(state.iterations());
}
void BM_LogoImageProcessing_SegmentFit(benchmark::State& s) { BM_LogoImageProcessing(s, true); }
void BM_LogoImageProcessing_NoSegmentFit(benchmark::State& s) { BM_LogoImageProcessing(s, false); }

void BM_LogoBaseline_DarkThresholdMoments(benchmark::State& state) {
  const auto& c = crops();
  std::size_t i = 0;
  cv::Mat red, mask;
  for (auto _ : state) {
    const LogoSample& s = c[i++ % c.size()];
    cv::extractChannel(s.crop.image, red, 2);
    cv::threshold(red, mask, 100, 255, cv::THRESH_BINARY_INV);
    const cv::Moments m = cv::moments(mask, true);
    benchmark::DoNotOptimize(m.m10);
  }
  state.counters["s_per_crop"] = benchmark::Counter(1.0, benchmark::Counter::kIsIterationInvariantRate |
                                                               benchmark::Counter::kInvert);
}

BENCHMARK(BM_LogoBaseline_DarkThresholdMoments)->Unit(benchmark::kMicrosecond)->MinTime(0.5);
BENCHMARK(BM_LogoImageProcessing_NoSegmentFit)->Unit(benchmark::kMicrosecond)->MinTime(0.5);
BENCHMARK(BM_LogoImageProcessing_SegmentFit)->Unit(benchmark::kMicrosecond)->MinTime(0.5);

// Frames of the overhead camera: the empty lab, then a ball crossing the view.
struct Frames {
  domain::CameraModel camera;
  cv::Mat empty;
  std::vector<cv::Mat> pass;
};

const Frames& frames() {
  static const Frames f = [] {
    Frames out;
    out.camera = *domain::default_camera_rig().find("overhead");
    vr::LabOptions lab_options;
    lab_options.robot_pedestal = false;
    lab_options.player_body = false;
    const vr::LabScene lab(lab_options);
    vr::RenderOptions ro;
    ro.noise.seed = 9;
    vr::CameraRenderer renderer(lab, out.camera, ro);
    auto shoot = [&](const std::optional<vr::BallObject>& ball, std::int64_t k) {
      vr::SceneObjects objects;
      objects.ball = ball;
      vr::DynamicScene dynamic(lab, objects);
      return renderer.render(dynamic, k, k / out.camera.fps).image;
    };
    out.empty = shoot(std::nullopt, 0);
    // Across the band toward the robot (-x), 0.3 m above the table, with backspin; every frame
    // shows the whole ball.
    for (int k = 1; k <= 7; ++k) {
      const double t = k / out.camera.fps + out.camera.exposure_s / 2;
      vr::BallObject ball;
      ball.velocity = Eigen::Vector3d(-7.0, 0.4, 0.0);
      ball.position = Eigen::Vector3d(1.50, -0.1, 0.3) + ball.velocity * (t - 1 / out.camera.fps);
      ball.time_s = t;
      ball.logo = domain::BallLogo{};
      ball.angular_velocity = Eigen::Vector3d(0, 150, 0);
      ball.orientation = domain::rotate_by_spin(Eigen::Quaterniond::Identity(), ball.angular_velocity, t);
      out.pass.push_back(shoot(ball, k));
    }
    return out;
  }();
  return f;
}

void BM_BallCropper(benchmark::State& state) {
  const Frames& f = frames();
  BallCropper cropper(f.camera);
  cropper.process(f.empty, 0);
  std::size_t i = 0;
  int cropped = 0;
  for (auto _ : state) {
    const CropResult r = cropper.process(f.pass[i % f.pass.size()], static_cast<std::int64_t>(i + 1));
    ++i;
    cropped += r.status == CropStatus::kCropped;
    benchmark::DoNotOptimize(r.image.data);
  }
  state.counters["s_per_frame"] = benchmark::Counter(1.0, benchmark::Counter::kIsIterationInvariantRate |
                                                                benchmark::Counter::kInvert);
  state.counters["cropped_fraction"] = static_cast<double>(cropped) / static_cast<double>(state.iterations());
}

void BM_CropperBaseline_FrameDifference(benchmark::State& state) {
  const Frames& f = frames();
  std::size_t i = 0;
  cv::Mat diff, grey, mask;
  for (auto _ : state) {
    const cv::Mat& a = f.pass[i % f.pass.size()];
    const cv::Mat& b = i == 0 ? f.empty : f.pass[(i - 1) % f.pass.size()];
    ++i;
    cv::absdiff(a, b, diff);
    cv::cvtColor(diff, grey, cv::COLOR_BGR2GRAY);
    cv::threshold(grey, mask, 40, 255, cv::THRESH_BINARY);
    benchmark::DoNotOptimize(mask.data);
  }
  state.counters["s_per_frame"] = benchmark::Counter(1.0, benchmark::Counter::kIsIterationInvariantRate |
                                                                benchmark::Counter::kInvert);
}

BENCHMARK(BM_CropperBaseline_FrameDifference)->Unit(benchmark::kMillisecond)->MinTime(0.5);
BENCHMARK(BM_BallCropper)->Unit(benchmark::kMillisecond)->MinTime(0.5);

class SummaryReporter : public benchmark::ConsoleReporter {
 public:
  void ReportRuns(const std::vector<Run>& runs) override {
    ConsoleReporter::ReportRuns(runs);
    for (const auto& r : runs)
      for (const auto& [name, c] : r.counters) values[r.benchmark_name()][name] = c.value;
  }
  std::map<std::string, std::map<std::string, double>> values;
};

}  // namespace

int main(int argc, char** argv) {
  cv::setNumThreads(1);
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  SummaryReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  auto get = [&](const std::string& prefix, const std::string& counter) {
    for (const auto& [name, counters] : reporter.values) {
      if (name.rfind(prefix, 0) != 0) continue;
      auto jt = counters.find(counter);
      if (jt != counters.end()) return jt->second;
    }
    return -1.0;
  };
  const double base = get("BM_LogoBaseline", "s_per_crop");
  const double seg = get("BM_LogoImageProcessing_SegmentFit", "s_per_crop");
  const double noseg = get("BM_LogoImageProcessing_NoSegmentFit", "s_per_crop");
  const double crop = get("BM_BallCropper", "s_per_frame");
  const double diff = get("BM_CropperBaseline", "s_per_frame");
  std::printf("\nSummary (this machine, one thread; baselines from the same run):\n");
  if (seg > 0 && noseg > 0 && base > 0) {
    std::printf("  logo method per 64x64 crop: segment fit %.4f ms, no segment fit %.4f ms, baseline (dark threshold + "
                "moments) %.4f ms  [target <= 0.3 ms: %s]\n",
                1e3 * seg, 1e3 * noseg, 1e3 * base, seg <= 0.3e-3 && noseg <= 0.3e-3 ? "met" : "MISSED");
  }
  if (crop > 0 && diff > 0) {
    std::printf("  ball cropper per 1920x400 frame: %.3f ms (%.1fx the frame difference baseline, %.3f ms; the spin "
                "camera's 380 fps leaves %.3f ms per frame)\n",
                1e3 * crop, crop / diff, 1e3 * diff, 1e3 / 380.0);
  }
  return 0;
}
