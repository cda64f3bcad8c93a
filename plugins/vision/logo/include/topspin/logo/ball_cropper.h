// BallCropper: finds the ball in the spin camera's frames by background difference and cuts it
// out as a square crop seen by a virtual camera that looks straight at the ball (Appendix B II-A:
// "The ball is extracted from the image using a frame difference method"; the crop is the input
// of the logo methods, logo_image_processing.h and the CNN).
//
// Consumes: 8-bit BGR frames of one calibrated camera (domain::CameraModel), in time order.
// Produces: per frame a CropResult: the crop (CV_8UC3, crop_size x crop_size), the ball's pixel
// in the frame, and the crop's view frame (topspin.BallCrop: x right, y down, z along the ray
// to the ball) as table_from_view.
//
// Algorithm:
//  1. Background: the first frame, then a running mean of the frames (8-bit, per pixel; a frame
//     is blended in every background_every frames), where the pixels around a found ball are not
//     updated.
//  2. Difference: the largest channel of |frame - background| above difference_threshold marks
//     moving pixels. The search runs on every search_step-th pixel of the whole frame (the
//     ball's blob is tens of pixels wide), then the largest blob is measured at full resolution
//     in a window around it: its centroid is the ball's centre. A ball whose blob touches the
//     image border is not cropped (part of it is outside the image).
//  3. Crop: a virtual pinhole camera at the camera's centre whose optical axis is the ray through
//     that centroid (focal length crop_scale * fx, principal point at the crop's centre) resamples
//     the frame (bilinear, through the real camera's distortion). Off the optical axis the ball's
//     image is stretched along the radius (up to ~10 % at the spin camera's image corners); in the
//     virtual camera it is a circle again, so the logo methods may treat the crop as an
//     orthographic view of the half-sphere facing the camera.
// Bad input (an empty frame, another type, another size than the calibration's) gives kBadFrame
// with a message naming the camera and frame; the frame is not used for the background.
#pragma once

#include <cstdint>
#include <string>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "topspin/domain/camera_model.h"

namespace topspin::logo {

struct BallCropperOptions {
  // Side of the square crop [px]. Default 64 (the ball is about 45 px wide in the spin camera).
  int crop_size = 64;
  // Focal length of the virtual camera over the real camera's fx. Default 1 (same scale).
  double crop_scale = 1.0;
  // A pixel moves when its largest channel differs from the background by more. Default 40 DN.
  double difference_threshold = 40.0;
  // Area of the ball's blob [px^2]. Default 150..20000.
  int min_area = 150;
  int max_area = 20000;
  // Weight of a new frame in the running-mean background. Default 0.25.
  double background_rate = 0.25;
  // A frame is blended into the background every this many frames. Default 4.
  int background_every = 4;
  // The whole-frame search looks at every this-many-th pixel in x and y. Default 4.
  int search_step = 4;
  // Empty if usable, else the first problem.
  std::string validate() const;
};

enum class CropStatus { kCropped, kNoBall, kBadFrame };
const char* to_string(CropStatus s);

struct CropResult {
  CropStatus status = CropStatus::kNoBall;
  std::string message;              // why not cropped
  std::string problem;              // kBadFrame: the problem alone, without camera and frame
  cv::Mat image;                    // CV_8UC3, crop_size x crop_size
  Eigen::Vector2d ball_px = Eigen::Vector2d::Zero();     // blob centroid in the frame (distorted px)
  double blob_radius_px = 0;        // sqrt(area / pi) in the frame
  Eigen::Vector2d origin_px = Eigen::Vector2d::Zero();   // frame pixel at the crop's pixel (0, 0), nominal
  Eigen::Vector2d crop_center_px = Eigen::Vector2d::Zero();  // the ball's centre in the crop
  double crop_radius_px = 0;        // estimated radius in the crop
  Eigen::Quaterniond table_from_view = Eigen::Quaterniond::Identity();
};

class BallCropper {
 public:
  // Throws std::invalid_argument if the camera or the options do not validate.
  BallCropper(domain::CameraModel camera, BallCropperOptions options = {});

  CropResult process(const cv::Mat& frame_bgr, std::int64_t sequence);
  // Cuts the crop around a known frame pixel (no detection; the background is not touched).
  CropResult crop_at(const cv::Mat& frame_bgr, const Eigen::Vector2d& ball_px, double blob_radius_px) const;

  const domain::CameraModel& camera() const { return camera_; }
  const BallCropperOptions& options() const { return options_; }
  bool has_background() const { return !background_.empty(); }

 private:
  // Pixels of `frame` inside `window` that differ from the background (CV_8U mask).
  cv::Mat moving(const cv::Mat& frame, const cv::Rect& window) const;

  domain::CameraModel camera_;
  BallCropperOptions options_;
  cv::Mat background_;        // CV_8UC3
  cv::Mat small_background_;  // every search_step-th pixel of it
  std::int64_t frames_ = 0;
};

// The view frame of a crop whose optical axis is `ray_table` (unit, table frame) for `camera`.
Eigen::Quaterniond view_frame_for_ray(const domain::CameraModel& camera, const Eigen::Vector3d& ray_table);

}  // namespace topspin::logo
