// Helpers shared by the vision plugin's nodes (plugins/vision/nodes): camera frames as OpenCV
// images without copying, frame checks with messages that name camera and frame, the typed
// result of a crop check, the rig of a `rig` path parameter, and small parameter conversions.
#pragma once

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include <topspin/messages.h>
#include <topspin/node.h>

#include "topspin/domain/camera_model.h"

namespace topspin::vision::nodes {

// "camera cam1, frame 17" — how every message about one frame starts.
inline std::string frame_name(const msg::CameraFrame& f) {
  return "camera " + (f.camera_id.empty() ? std::string("<no id>") : f.camera_id) + ", frame " +
         std::to_string(f.sequence);
}

inline int channels_of(std::string_view encoding) {
  if (encoding == "bgr8") return 3;
  if (encoding == "bayer_rggb8" || encoding == "mono8") return 1;
  return 0;
}

// Empty string if the frame's header and buffer are consistent, else the problem.
inline std::string check_frame(const msg::CameraFrame& f) {
  const int ch = channels_of(f.encoding);
  if (ch == 0) return "unknown encoding '" + f.encoding + "' (expected bgr8, bayer_rggb8 or mono8)";
  if (!f.data || f.data->empty()) return "empty frame (no pixel data)";
  if (f.width <= 0 || f.height <= 0) {
    return "bad size " + std::to_string(f.width) + "x" + std::to_string(f.height);
  }
  if (f.width > 100000 || f.height > 100000) {
    return "implausible size " + std::to_string(f.width) + "x" + std::to_string(f.height);
  }
  const std::int64_t row = static_cast<std::int64_t>(f.width) * ch;
  if (f.step < row) return "step " + std::to_string(f.step) + " is shorter than a row (" + std::to_string(row) + " bytes)";
  const std::int64_t need = static_cast<std::int64_t>(f.step) * (f.height - 1) + row;
  if (static_cast<std::int64_t>(f.data->size()) < need) {
    return "pixel buffer of " + std::to_string(f.data->size()) + " bytes is too small for " + std::to_string(f.width) +
           "x" + std::to_string(f.height) + " " + f.encoding + " (needs " + std::to_string(need) + ")";
  }
  return {};
}

// Whether a logo method can take a crop: the problem (typed, for code) and why (for people).
struct CropCheck {
  msg::LogoObservation::CropProblem problem = msg::LogoObservation::CropProblem::kNone;
  std::string why;  // empty when problem is kNone
  bool ok() const { return problem == msg::LogoObservation::CropProblem::kNone; }
};

// The frame as 8-bit BGR. A bgr8 frame is wrapped without a copy (the cv::Mat points into the
// message's buffer: keep the buffer alive as long as the Mat is used); Bayer (RGGB, OpenCV's
// COLOR_BayerBG2BGR) and mono frames are converted into a new image. Call check_frame first.
inline cv::Mat frame_to_bgr(const msg::CameraFrame& f) {
  auto* data = const_cast<std::uint8_t*>(f.data->data());
  if (f.encoding == "bgr8") return cv::Mat(f.height, f.width, CV_8UC3, data, static_cast<std::size_t>(f.step));
  const cv::Mat one(f.height, f.width, CV_8UC1, data, static_cast<std::size_t>(f.step));
  cv::Mat bgr;
  cv::cvtColor(one, bgr, f.encoding == "bayer_rggb8" ? cv::COLOR_BayerBG2BGR : cv::COLOR_GRAY2BGR);
  return bgr;
}

// The rig of a `rig` parameter: the calibration file, or the built-in default lab rig for "".
// Throws std::runtime_error "path:line: field ...: problem" for a bad file.
inline domain::CameraRig rig_from_param(const std::string& path) {
  return path.empty() ? domain::default_camera_rig() : domain::load_camera_rig(path);
}

inline cv::Scalar scalar3(const std::vector<double>& v) { return cv::Scalar(v.at(0), v.at(1), v.at(2)); }
inline std::vector<double> reals_of(const cv::Scalar& s) { return {s[0], s[1], s[2]}; }

}  // namespace topspin::vision::nodes
