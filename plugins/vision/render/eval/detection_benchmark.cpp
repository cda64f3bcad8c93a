// Rendered detection benchmark: both detectors, whole image and ROI (detection_benchmark.h).
#include "topspin/vision/render/detection_benchmark.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <mutex>
#include <stdexcept>
#include <thread>

namespace topspin::vision::render {

DetectionBenchmarkResult run_detection_benchmark(const LabScene& lab, const domain::CameraRig& rig,
                                                 const DetectionBenchmarkOptions& options,
                                                 const std::function<void(const BenchmarkFrame&)>& on_frame) {
  std::vector<const domain::CameraModel*> cameras;
  for (const auto& id : options.cameras) {
    const domain::CameraModel* cam = rig.find(id);
    if (!cam) throw std::invalid_argument("run_detection_benchmark: camera '" + id + "' is not in the rig");
    cameras.push_back(cam);
  }
  const std::vector<EvalSequence> set = make_eval_set(options.set);
  const std::vector<std::string> names{"2018 whole image", "2018 ROI", "updated whole image", "updated ROI",
                                       "updated ROI, no colour split"};
  const int frame_gap = options.updated.common.frame_gap;
  std::vector<bool> enabled(names.size(), options.only.empty());
  for (const auto& n : options.only) {
    const auto it = std::find(names.begin(), names.end(), n);
    if (it == names.end()) throw std::invalid_argument("run_detection_benchmark: unknown configuration '" + n + "'");
    enabled[it - names.begin()] = true;
  }

  struct CameraResult {
    std::vector<vision::DetectionEvaluator> evaluators;
    std::map<std::string, int> category_frames;
    int images = 0;
  };
  std::vector<CameraResult> per_camera(cameras.size());
  std::mutex callback_mutex;
  std::atomic<std::size_t> next{0};
  std::exception_ptr failure;
  std::mutex failure_mutex;

  auto work = [&]() {
    try {
      for (std::size_t ci = next++; ci < cameras.size(); ci = next++) {
        const domain::CameraModel& cam = *cameras[ci];
        CameraResult& out = per_camera[ci];
        for (std::size_t k = 0; k < names.size(); ++k) out.evaluators.emplace_back(options.eval);
        CameraRenderer renderer(lab, cam, options.render);
        for (const EvalSequence& seq : set) {
          // Fresh detectors per sequence (a cut between recordings).
          auto common_for = [&](vision::DetectorCommonOptions c, bool roi) {
            c.expected_width = cam.width;
            c.expected_height = cam.height;
            c.use_roi = roi;
            return c;
          };
          vision::Detector2018Options o2018_full = options.paper2018, o2018_roi = options.paper2018;
          o2018_full.common = common_for(options.paper2018.common, false);
          o2018_roi.common = common_for(options.paper2018.common, true);
          vision::UpdatedDetectorOptions oup_full = options.updated, oup_roi = options.updated;
          oup_full.common = common_for(options.updated.common, false);
          oup_roi.common = common_for(options.updated.common, true);
          std::vector<std::unique_ptr<vision::BallDetector>> detectors;
          detectors.push_back(std::make_unique<vision::BallDetector2018>(cam.id, o2018_full));
          detectors.push_back(std::make_unique<vision::BallDetector2018>(cam.id, o2018_roi));
          detectors.push_back(std::make_unique<vision::RedDifferenceBallDetector>(cam.id, oup_full));
          detectors.push_back(std::make_unique<vision::RedDifferenceBallDetector>(cam.id, oup_roi));
          vision::UpdatedDetectorOptions oup_plain = oup_roi;
          oup_plain.split.enabled = false;  // the dissertation's pipeline exactly
          detectors.push_back(std::make_unique<vision::RedDifferenceBallDetector>(cam.id, oup_plain));
          for (int f = 0; f < static_cast<int>(seq.frames.size()); ++f) {
            const double t = seq.t0 + f / seq.fps;
            DynamicScene dynamic(lab, seq.frames[f]);
            const RenderedFrame frame = renderer.render(dynamic, f, t);
            ++out.images;
            vision::FrameTruth truth;
            truth.category = "none";
            if (frame.ball) {
              truth.pixel = frame.ball->pixel;
              truth.visible_fraction = frame.ball->in_front ? frame.ball->visible_fraction : 0.0;
              truth.category = classify_frame(*frame.ball, seq.fps, frame_gap);
            }
            std::vector<vision::DetectionResult> results(detectors.size());
            for (std::size_t k = 0; k < detectors.size(); ++k) {
              if (!enabled[k]) continue;
              const auto t0 = std::chrono::steady_clock::now();
              results[k] = detectors[k]->detect(frame.image, frame.mid_exposure_s());
              const double dt = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
              const bool excluded = results[k].status == vision::DetectionStatus::kWarmingUp ||
                                    results[k].status == vision::DetectionStatus::kBadFrame;
              std::optional<Eigen::Vector2d> det;
              if (results[k].ball) det = results[k].ball->pixel;
              out.evaluators[k].add(truth, det, dt, excluded);
            }
            if (frame.ball && truth.visible_fraction >= options.eval.min_visible_fraction && f >= frame_gap) {
              ++out.category_frames[truth.category];
            }
            if (on_frame) {
              BenchmarkFrame bf;
              bf.sequence = &seq;
              bf.frame_index = f;
              bf.frame = &frame;
              bf.category = truth.category;
              for (std::size_t k = 0; k < detectors.size(); ++k) {
                bf.results.push_back(enabled[k] ? &results[k] : nullptr);
                bf.detectors.push_back(enabled[k] ? detectors[k].get() : nullptr);
              }
              std::lock_guard<std::mutex> lock(callback_mutex);
              on_frame(bf);
            }
          }
        }
      }
    } catch (...) {
      std::lock_guard<std::mutex> lock(failure_mutex);
      if (!failure) failure = std::current_exception();
    }
  };
  const int threads = std::max(1, std::min<int>(options.threads, static_cast<int>(cameras.size())));
  std::vector<std::thread> pool;
  for (int i = 1; i < threads; ++i) pool.emplace_back(work);
  work();
  for (auto& th : pool) th.join();
  if (failure) std::rethrow_exception(failure);

  // Merge the cameras.
  DetectionBenchmarkResult result;
  result.sequences = static_cast<int>(set.size());
  for (const auto& c : per_camera) {
    result.images += c.images;
    for (const auto& [cat, n] : c.category_frames) result.category_frames[cat] += n;
  }
  for (std::size_t k = 0; k < names.size(); ++k) {
    if (!enabled[k]) continue;
    vision::DetectionEvaluator all(options.eval);
    for (const auto& c : per_camera) all.merge(c.evaluators[k]);
    result.runs.push_back(DetectorRunResult{names[k], all.overall(), all.by_category()});
  }
  return result;
}

}  // namespace topspin::vision::render
