// The Table 4.1 analogue on rendered frames: renders the evaluation set (eval_set.h) for some
// cameras of the rig and runs both ball detectors, each on the whole image and with ROI tracking,
// on every frame; scores them against the renderer's ground truth (detection_eval.h).
//
// Consumes: the lab, the camera rig, EvalSetOptions, detector options. Produces: per detector
// configuration ("2018" / "updated" x whole image / ROI) the DetectionScore overall and per frame
// category (normal, racket, robot, white_line, slow), and optionally every frame through a
// callback (for figures). Detectors are reset at the start of every sequence; the first
// frame_gap frames of a sequence (no frame n-7 yet) are excluded by the detectors' warm-up status.
// Time per image is the wall-clock time of BallDetector::detect (steady_clock around the call),
// so it depends on the machine's load; the speed targets are measured in the Google Benchmark
// executable instead (benchmarks/vision_render).
// Cameras are processed on `threads` threads (one camera renderer and its detectors per task).
#pragma once

#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "topspin/domain/camera_model.h"
#include "topspin/vision/detection_eval.h"
#include "topspin/vision/detector.h"
#include "topspin/vision/detector_2018.h"
#include "topspin/vision/detector_red_difference.h"
#include "topspin/vision/render/camera_renderer.h"
#include "topspin/vision/render/eval_set.h"

namespace topspin::vision::render {

struct DetectionBenchmarkOptions {
  EvalSetOptions set;
  // Camera ids of the rig to render. Default: the four Chameleon3-like cameras.
  std::vector<std::string> cameras{"cam0", "cam1", "cam2", "cam3"};
  RenderOptions render;
  vision::DetectionEvalOptions eval;
  vision::UpdatedDetectorOptions updated;
  vision::Detector2018Options paper2018;
  int threads = 2;
  // If not empty, only the configurations with these names run (see DetectorRunResult::name).
  std::vector<std::string> only;
};

// One detector configuration's result.
struct DetectorRunResult {
  // "2018 whole image", "2018 ROI", "updated whole image", "updated ROI",
  // "updated ROI, no colour split"
  std::string name;
  vision::DetectionScore overall;
  std::map<std::string, vision::DetectionScore> by_category;
};

struct DetectionBenchmarkResult {
  std::vector<DetectorRunResult> runs;  // in the order of the name list above
  int sequences = 0;
  int images = 0;                       // rendered images (all cameras)
  std::map<std::string, int> category_frames;  // visible-ball frames per category (camera 0..n)
};

// Everything known about one rendered frame, for figures.
struct BenchmarkFrame {
  const EvalSequence* sequence = nullptr;
  int frame_index = 0;
  const RenderedFrame* frame = nullptr;
  std::string category;
  // Results of the configurations (same order as DetectionBenchmarkResult::runs).
  std::vector<const vision::DetectionResult*> results;
  std::vector<const vision::BallDetector*> detectors;
};

// Runs the benchmark. `on_frame` (optional) is called for every frame, from the worker threads
// (serialised by a mutex); its results/detectors hold nullptr for configurations not run.
// Throws std::invalid_argument if a camera id is not in the rig or a name in `only` is unknown.
DetectionBenchmarkResult run_detection_benchmark(const LabScene& lab, const domain::CameraRig& rig,
                                                 const DetectionBenchmarkOptions& options,
                                                 const std::function<void(const BenchmarkFrame&)>& on_frame = {});

}  // namespace topspin::vision::render
