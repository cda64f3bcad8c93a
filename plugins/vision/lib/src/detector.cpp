// Common part of the ball detectors: validation, frame history, ROI search with fall-back.
#include "topspin/vision/detector.h"

#include <cmath>
#include <stdexcept>
#include <utility>

namespace topspin::vision {

const char* to_string(DetectionStatus status) {
  switch (status) {
    case DetectionStatus::kFound: return "found";
    case DetectionStatus::kNotFound: return "not_found";
    case DetectionStatus::kWarmingUp: return "warming_up";
    case DetectionStatus::kBadFrame: return "bad_frame";
  }
  return "unknown";
}

BallDetector::BallDetector(std::string camera_id, DetectorCommonOptions common)
    : camera_id_(std::move(camera_id)), common_(common), tracker_(common.roi) {
  if (common_.frame_gap < 1 || common_.frame_gap > 1000) {
    throw std::invalid_argument("BallDetector(" + camera_id_ + "): frame_gap must be in 1..1000, got " +
                                std::to_string(common_.frame_gap));
  }
  if (common_.expected_width < 0 || common_.expected_height < 0) {
    throw std::invalid_argument("BallDetector(" + camera_id_ +
                                "): expected_width/height must be >= 0 (0: from the first frame)");
  }
  if (common_.expected_width > 0 && common_.expected_height > 0) {
    width_ = common_.expected_width;
    height_ = common_.expected_height;
    tracker_.set_image_size(width_, height_);
  }
}

void BallDetector::reset() {
  history_.clear();
  tracker_.reset();
  last_time_s_.reset();
  next_frame_index_ = 0;
  if (!(common_.expected_width > 0 && common_.expected_height > 0)) width_ = height_ = 0;
  on_history_reset();
}

std::string BallDetector::check_frame(const cv::Mat& frame, double time_s) const {
  if (frame.empty() || frame.data == nullptr) return "empty frame";
  if (frame.dims != 2) return "frame has " + std::to_string(frame.dims) + " dimensions, expected 2";
  if (frame.type() != CV_8UC3) {
    return "frame type " + cv::typeToString(frame.type()) + ", expected 8-bit BGR (CV_8UC3)";
  }
  if (width_ > 0 && (frame.cols != width_ || frame.rows != height_)) {
    const bool from_calibration = common_.expected_width > 0 && common_.expected_height > 0;
    return "frame size " + std::to_string(frame.cols) + "x" + std::to_string(frame.rows) +
           (from_calibration ? " does not match the calibration's " : " differs from the previous frames' ") +
           std::to_string(width_) + "x" + std::to_string(height_);
  }
  if (!std::isfinite(time_s)) return "time stamp is not finite";
  if (last_time_s_ && !(time_s > *last_time_s_)) {
    return "time stamp " + std::to_string(time_s) + " s does not increase (previous " +
           std::to_string(*last_time_s_) + " s)";
  }
  return {};
}

DetectionResult BallDetector::detect(const cv::Mat& frame_bgr, double time_s) {
  DetectionResult result;
  result.frame_index = next_frame_index_++;
  if (std::string problem = check_frame(frame_bgr, time_s); !problem.empty()) {
    result.status = DetectionStatus::kBadFrame;
    result.message = camera_id_ + " frame " + std::to_string(result.frame_index) + ": " + problem;
    result.problem = std::move(problem);
    return result;
  }
  if (width_ == 0) {
    width_ = frame_bgr.cols;
    height_ = frame_bgr.rows;
    tracker_.set_image_size(width_, height_);
  }
  last_time_s_ = time_s;
  history_.push_back(common_.copy_frames ? frame_bgr.clone() : frame_bgr);
  while (static_cast<int>(history_.size()) > common_.frame_gap + 1) history_.pop_front();
  on_history_push(history_.back());

  const cv::Rect full(0, 0, width_, height_);
  if (static_cast<int>(history_.size()) <= common_.frame_gap) {
    result.status = DetectionStatus::kWarmingUp;
    result.search_region = full;
    return result;
  }
  const cv::Mat& current = history_.back();
  const cv::Mat& previous = history_.front();

  std::optional<cv::Rect> roi;
  std::optional<Eigen::Vector2d> reference;
  if (common_.use_roi) roi = tracker_.roi(time_s);
  reference = tracker_.predict(time_s);
  if (!reference) reference = tracker_.last_detection();

  RegionResult found;
  if (roi) {
    result.used_roi = true;
    result.search_region = *roi;
    found = find_in_region(current, previous, *roi, reference);
    result.candidates += found.candidates;
  }
  if (!found.ball && (!roi || common_.retry_full_frame_on_roi_miss)) {
    result.searched_full_frame = true;
    result.search_region = full;
    // Without a track there is no reference: Algorithm 1 ranks the distance as 0 then.
    found = find_in_region(current, previous, full, reference);
    result.candidates += found.candidates;
  }
  if (found.ball) {
    result.status = DetectionStatus::kFound;
    result.ball = found.ball;
    tracker_.add_detection(time_s, found.ball->pixel);
  } else {
    result.status = DetectionStatus::kNotFound;
    tracker_.add_miss(time_s);
  }
  return result;
}

}  // namespace topspin::vision
