// Rendered spin-camera crops with exact truth: the training set of the CNN (`topspin
// spin-train`) and the ground truth of the logo methods' tests and benchmarks.
//
// What it is: the lab (vision/render lab_scene.h) seen by one camera of the rig (the spin camera
// "overhead" by default), a ball with the printed logo (domain/ball_logo.h) rendered with the
// exposure's motion blur and sensor noise, found and cut out by the same BallCropper the graphs
// use. Two ways to make samples:
//   random_samples(n)  balls at random places in the camera's view, random orientation, spin and
//                      velocity: independent crops for training and per-crop metrics;
//   pass(...)          one ball flying through the view at the camera's frame rate, turning at
//                      its spin: a sequence for the spin-from-logo fit.
// Truth of a sample (LogoTruth), in the crop's view frame (topspin.BallCrop): the logo centre on
// the unit sphere, whether it faces the camera (logo_view.z < 0), view_from_ball, and the spin.
// Deterministic: the same options and seed give the same samples bit for bit.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "topspin/domain/ball_logo.h"
#include "topspin/domain/camera_model.h"
#include "topspin/logo/ball_cropper.h"

namespace topspin::logo {

struct LogoTruth {
  Eigen::Vector3d logo_view = Eigen::Vector3d::UnitZ();  // unit, crop view frame
  bool visible = false;                                   // logo_view.z() < 0
  Eigen::Quaterniond view_from_ball = Eigen::Quaterniond::Identity();
  Eigen::Quaterniond table_from_ball = Eigen::Quaterniond::Identity();
  Eigen::Vector3d spin = Eigen::Vector3d::Zero();         // rad/s, table frame
  Eigen::Vector3d position = Eigen::Vector3d::Zero();     // m, ball centre at mid-exposure
  double time_s = 0;                                      // mid-exposure
};

struct LogoSample {
  CropResult crop;  // status kCropped for every sample returned
  LogoTruth truth;
  std::int64_t frame = 0;
};

struct RenderedLogoSetOptions {
  std::string camera_id = "overhead";
  std::optional<domain::CameraRig> rig;  // default: domain::default_camera_rig()
  domain::BallLogo logo;
  BallCropperOptions cropper;
  // Random samples: ball heights above the table, speeds and spin magnitudes.
  double min_height = 0.12, max_height = 0.45;   // m
  double min_speed = 3.0, max_speed = 9.0;       // m/s, mostly along -x
  double max_spin = 250.0;                       // rad/s
  // Renderer: sub-pixel rays per pixel of the ball, noise.
  int ball_samples_per_axis = 4;
  bool noise = true;
  std::uint64_t seed = 1;
  int threads = 1;                               // background precomputation
};

class RenderedLogoSet {
 public:
  // Renders the camera's static background (seconds). Throws std::invalid_argument for a camera
  // id not in the rig or bad options.
  explicit RenderedLogoSet(RenderedLogoSetOptions options);
  ~RenderedLogoSet();

  // n crops of balls at random places, orientations and spins (the ball fully inside the image).
  std::vector<LogoSample> random_samples(int n);
  // A ball entering the view at `start` (position at t = 0, m; velocity m/s; spin rad/s) at
  // orientation table_from_ball, rendered for `frames` frames at the camera's rate (the ball flies
  // straight at constant velocity and spin: the pass lasts a few hundredths of a second). Frames
  // in which the cropper finds no ball are left out.
  std::vector<LogoSample> pass(const Eigen::Vector3d& start, const Eigen::Vector3d& velocity,
                               const Eigen::Vector3d& spin, const Eigen::Quaterniond& table_from_ball, int frames);

  const domain::CameraModel& camera() const;
  const RenderedLogoSetOptions& options() const { return options_; }

 private:
  struct Impl;
  RenderedLogoSetOptions options_;
  std::unique_ptr<Impl> impl_;
};

// Truth of a ball with orientation `table_from_ball` in the view frame `table_from_view`.
LogoTruth logo_truth_in_view(const Eigen::Quaterniond& table_from_view, const Eigen::Quaterniond& table_from_ball);

}  // namespace topspin::logo
