// Ball detector interface shared by the two published pipelines: frames of one camera in,
// one 2D ball detection (or an explicit status) per frame out.
//
// What it is: the common part of BallDetector2018 (detector_2018.h, Tebbe et al. 2018 =
// dissertation Appendix A section 2.1) and RedDifferenceBallDetector (detector_red_difference.h, dissertation
// section 3.1, Algorithm 1): input validation, the queue of earlier frames (both pipelines compare
// frame n with frame n-7), and the region-of-interest tracking of section 3.1 ("we restrict our
// evaluation to a 160x160 pixel square centred on the expected position", roi_tracker.h) with the
// whole image as fall-back. A derived class implements only find_in_region().
//
// Consumes: 8-bit BGR frames (CV_8UC3, as cv::Mat) of one camera with their time stamps (s,
// strictly increasing), e.g. from the Embree renderer or a video file.
// Produces: DetectionResult per frame: status, the ball centre in distorted image pixels
// (OpenCV convention: pixel centres at integer coordinates), the region that was searched.
//
// Frames are kept by reference (cv::Mat shares its buffer) for frame_gap frames; a caller that
// reuses one buffer for every frame must set DetectorCommonOptions::copy_frames = true.
// Thread safety: one instance per camera; instances share nothing, so cameras run in parallel on
// separate threads. An instance itself is not safe for concurrent calls.
//
// Bad input never throws and never crashes: an empty frame, a frame of another type, a frame
// whose size differs from the calibration (expected_width/height) or from the previous frame,
// and a non-finite or non-increasing time stamp give status kBadFrame with a message naming the
// camera and the frame ("cam2 frame 17: ..."); the frame is not added to the history.
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include <cstdint>
#include <deque>
#include <optional>
#include <string>

#include "topspin/vision/roi_tracker.h"

namespace topspin::vision {

enum class DetectionStatus {
  kFound,      // a ball was detected; DetectionResult::ball is set
  kNotFound,   // the frame was processed and no blob passed the filter
  kWarmingUp,  // fewer than frame_gap earlier frames: no difference image yet
  kBadFrame,   // the frame was rejected (see DetectionResult::message)
};

const char* to_string(DetectionStatus status);

struct BallDetection {
  // Ball centre in distorted image pixels (pixel centres at integer coordinates).
  Eigen::Vector2d pixel = Eigen::Vector2d::Zero();
  // Radius of the blob in pixels: minimal enclosing circle (updated pipeline) or the radius of
  // the circle of equal area (2018 pipeline).
  double radius_px = 0;
  // Contour area of the blob (px^2).
  double area_px = 0;
  // Detector score: the rank sum of Algorithm 1 (0..7) for the updated pipeline, the blob area
  // for the 2018 pipeline (it picks the largest blob).
  double score = 0;
};

struct DetectionResult {
  DetectionStatus status = DetectionStatus::kNotFound;
  std::optional<BallDetection> ball;
  // Index of this frame among the frames given to detect() since construction or reset().
  std::int64_t frame_index = 0;
  // Region of the image that was searched last (the ROI, or the whole image).
  cv::Rect search_region;
  // True if the ROI tracker's window was searched first.
  bool used_roi = false;
  // True if the whole image was searched (no prediction, or retry after a miss in the ROI).
  bool searched_full_frame = false;
  // Number of blobs (contours) examined in the searched region(s).
  int candidates = 0;
  // Empty unless status is kBadFrame: "<camera> frame <n>: <problem>".
  std::string message;
  // The same problem alone (a node names the frame its own way).
  std::string problem;
};

// Options common to both pipelines.
struct DetectorCommonOptions {
  // Frame n is compared with frame n - frame_gap. Default 7 (Appendix A section 2.1: a gap of
  // seven frames avoids the crescent-shaped ball of adjacent-frame differences at 150 fps).
  int frame_gap = 7;
  // Expected image size in pixels (from the camera calibration). 0: take the size of the first
  // frame. A frame of any other size is rejected.
  int expected_width = 0;
  int expected_height = 0;
  // Deep-copy every frame into the history. Default false: the history shares the caller's
  // buffers (cv::Mat reference counting), so the caller must not write into a frame after
  // passing it. Set true when the caller reuses one buffer (costs one frame copy per call).
  bool copy_frames = false;
  // Search a window around the predicted position first (section 3.1). Default true.
  bool use_roi = true;
  // If the ROI holds no ball, search the whole image in the same frame. Default true.
  bool retry_full_frame_on_roi_miss = true;
  RoiTrackerOptions roi;
};

class BallDetector {
 public:
  BallDetector(std::string camera_id, DetectorCommonOptions common);
  virtual ~BallDetector() = default;
  BallDetector(const BallDetector&) = delete;
  BallDetector& operator=(const BallDetector&) = delete;

  // Processes the next frame of this camera. Never throws for bad frames (see the file comment).
  DetectionResult detect(const cv::Mat& frame_bgr, double time_s);
  // Forgets the history and the track (e.g. after the camera was restarted).
  void reset();

  const std::string& camera_id() const { return camera_id_; }
  const RoiTracker& tracker() const { return tracker_; }
  const DetectorCommonOptions& common_options() const { return common_; }
  // Short pipeline name for reports ("2018", "updated").
  virtual const char* name() const = 0;

 protected:
  struct RegionResult {
    std::optional<BallDetection> ball;
    int candidates = 0;
  };
  // Searches `region` (inside both frames) of the current frame `current` against the frame
  // `previous` taken frame_gap frames earlier. `reference` is the position the ball is expected
  // at (ROI prediction or last detection), if any. Called once for the ROI and, on a retry,
  // once more for the whole image of the same frame.
  virtual RegionResult find_in_region(const cv::Mat& current, const cv::Mat& previous,
                                      const cv::Rect& region,
                                      const std::optional<Eigen::Vector2d>& reference) = 0;
  // Called when a frame enters the history (after validation), before find_in_region, and when
  // the history is cleared (with an empty frame). Default: nothing.
  virtual void on_history_push(const cv::Mat& /*frame*/) {}
  virtual void on_history_reset() {}

  std::string camera_id_;
  DetectorCommonOptions common_;

 private:
  std::string check_frame(const cv::Mat& frame, double time_s) const;

  RoiTracker tracker_;
  std::deque<cv::Mat> history_;  // newest at the back, at most frame_gap + 1 frames
  std::int64_t next_frame_index_ = 0;
  std::optional<double> last_time_s_;
  int width_ = 0, height_ = 0;   // size of accepted frames, 0 until the first one
};

}  // namespace topspin::vision
