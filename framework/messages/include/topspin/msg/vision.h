// Camera frames and 2D ball detections.
//
// Stamps: the packet stamp of a frame is the middle of its exposure (the time the image shows);
// a detection carries the stamp of the frame it was found in.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <optional>
#include <string>

#include "topspin/reflect.h"

namespace topspin::msg {

// One camera image. The pixels are shared, never copied between nodes: wrap them without a
// copy as cv::Mat(height, width, CV_8UC3, const_cast<uint8_t*>(data->data()), step).
struct CameraFrame {
  static constexpr std::string_view kTypeName = "topspin.CameraFrame";
  static constexpr std::string_view kDoc = "A camera image; stamp = middle of the exposure.";
  std::string camera_id;
  std::int64_t sequence = 0;        // frame counter of this camera
  int width = 0, height = 0;        // pixels
  int step = 0;                     // bytes per row
  std::string encoding = "bgr8";    // "bgr8", "bayer_rggb8", "mono8"
  Duration exposure{};              // exposure time (motion blur)
  SharedBytes data;
  template <class Self, class V>
  static void fields(Self& s, V& v) {
    v("camera_id", s.camera_id);
    v("sequence", s.sequence);
    v("width", s.width, "px");
    v("height", s.height, "px");
    v("step", s.step, "bytes per row");
    v("encoding", s.encoding);
    v("exposure", s.exposure, "ns");
    v("data", s.data);
  }
};

// The ball in one camera image, or the statement that this frame showed no ball. Detectors
// publish one per processed frame, so a synchroniser never waits for a camera that saw nothing.
struct BallDetection {
  static constexpr std::string_view kTypeName = "topspin.BallDetection";
  static constexpr std::string_view kDoc = "A 2D ball detection (pixels) in one camera frame.";
  std::string camera_id;
  std::int64_t frame_sequence = 0;
  bool found = false;
  Eigen::Vector2d pixel = Eigen::Vector2d::Zero();  // distorted image coordinates, px
  double radius_px = 0;
  double score = 0;                 // detector confidence (e.g. the blob rank)
  bool from_roi = false;            // found inside the tracking window
  template <class Self, class V>
  static void fields(Self& s, V& v) {
    v("camera_id", s.camera_id);
    v("frame_sequence", s.frame_sequence);
    v("found", s.found);
    v("pixel", s.pixel, "px");
    v("radius_px", s.radius_px, "px");
    v("score", s.score);
    v("from_roi", s.from_roi);
  }
};

// The ball cut out of one camera image: the input of the logo methods (docs/spin.md). Stamp: the
// frame's (middle of the exposure).
//
// The view frame of a crop: x along the image's rows (right), y down its columns, z along the
// ray from the camera through the ball centre. The half of the ball the camera sees is z < 0; a
// point on the ball at crop pixel offset (dx, dy) from the centre is, on the unit sphere,
// (dx / r, dy / r, -sqrt(1 - (dx^2 + dy^2) / r^2)).
struct BallCrop {
  static constexpr std::string_view kTypeName = "topspin.BallCrop";
  static constexpr std::string_view kDoc = "The ball cut out of one camera image (the logo methods' input).";
  std::string camera_id;
  std::int64_t frame_sequence = 0;
  std::int64_t flight = -1;                                   // -1 unknown
  int width = 0, height = 0;                                  // pixels
  int step = 0;                                               // bytes per row
  std::string encoding = "bgr8";                              // "bgr8" or "mono8"
  Duration exposure{};
  Eigen::Vector2d origin_px = Eigen::Vector2d::Zero();        // the crop's pixel (0, 0) in the full image
  Eigen::Vector2d ball_center_px = Eigen::Vector2d::Zero();   // ball centre in crop pixels
  double ball_radius_px = 0;                                  // 0: unknown (the logo methods fit it)
  // Rotation from the view frame to the table frame; absent where the camera's pose is unknown
  // (crops from a folder without calibration): the logo and spin then stay in the view frame.
  std::optional<Eigen::Quaterniond> table_from_view;
  SharedBytes data;
  template <class Self, class V>
  static void fields(Self& s, V& v) {
    v("camera_id", s.camera_id);
    v("frame_sequence", s.frame_sequence);
    v("flight", s.flight);
    v("width", s.width, "px");
    v("height", s.height, "px");
    v("step", s.step, "bytes per row");
    v("encoding", s.encoding);
    v("exposure", s.exposure, "ns");
    v("origin_px", s.origin_px, "px, full image");
    v("ball_center_px", s.ball_center_px, "px, crop");
    v("ball_radius_px", s.ball_radius_px, "px");
    v("table_from_view", s.table_from_view);
    v("data", s.data);
  }
};

// The ball's printed logo in one crop, found by a logo method (image processing or CNN).
struct LogoObservation {
  static constexpr std::string_view kTypeName = "topspin.LogoObservation";
  static constexpr std::string_view kDoc = "The ball's logo in one crop: visible or not, its centre on the unit sphere.";
  enum class Status : int {
    kVisible = 0,     // logo_view holds the logo centre
    kNotVisible = 1,  // the ball was found, the logo is on its far side
    kNoBall = 2,      // no ball in the crop (nothing to fit a circle to)
    kBadCrop = 3,     // wrong size, type or encoding, or no pixels (crop_problem says which)
  };
  Status status = Status::kBadCrop;
  std::string camera_id;
  std::int64_t frame_sequence = 0;
  std::int64_t flight = -1;
  // Logo centre on the unit sphere, view frame of the crop (z < 0 faces the camera).
  Eigen::Vector3d logo_view = Eigen::Vector3d::Zero();
  // The ball's whole pose (view_from_ball; the logo is the ball frame's +z), where the method
  // estimates it (CNN).
  std::optional<Eigen::Quaterniond> view_from_ball;
  std::optional<Eigen::Quaterniond> table_from_view;  // copied from the crop
  double visibility = 0;            // the method's score that the logo is visible, -1..1
  int logo_pixels = 0;              // image processing: pixels marked as logo
  Eigen::Vector2d ball_center_px = Eigen::Vector2d::Zero();  // crop pixels, as fitted
  double ball_radius_px = 0;
  std::string note;                 // for people
  // Why the crop is kBadCrop (kNone for every other status); the note says the same for people.
  // Append, never reorder.
  enum class CropProblem : int {
    kNone = 0,
    kUnsupportedEncoding = 1,  // an encoding (or pixel type) the method does not take
    kNoPixels = 2,             // no pixel data
    kBadSize = 3,              // width or height not positive, or implausibly large
    kStepTooShort = 4,         // the row step is shorter than a row of pixels
    kBufferTooSmall = 5,       // the pixel buffer is smaller than width, height and step need
    kWrongSize = 6,            // a size the method does not take (LogoDetector: outside its crop
                               // size limits; LogoCnn: not the model's input size)
    kNonFiniteOutput = 7,      // LogoCnn: the network's output for the crop is not finite
  };
  CropProblem crop_problem = CropProblem::kNone;
  bool visible() const { return status == Status::kVisible; }
  template <class Self, class V>
  static void fields(Self& s, V& v) {
    v("status", s.status, "0 visible, 1 not visible, 2 no ball, 3 bad crop");
    v("camera_id", s.camera_id);
    v("frame_sequence", s.frame_sequence);
    v("flight", s.flight);
    v("logo_view", s.logo_view, "unit vector, view frame");
    v("view_from_ball", s.view_from_ball);
    v("table_from_view", s.table_from_view);
    v("visibility", s.visibility);
    v("logo_pixels", s.logo_pixels);
    v("ball_center_px", s.ball_center_px, "px, crop");
    v("ball_radius_px", s.ball_radius_px, "px");
    v("note", s.note);
    v("crop_problem", s.crop_problem, "0 none, 1 unsupported encoding, 2 no pixels, 3 bad size, 4 step too short, "
                                      "5 buffer too small, 6 wrong size, 7 non-finite output");
  }
};

}  // namespace topspin::msg
