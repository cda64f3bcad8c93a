// LogoImageProcessing: the image processing logo method (dissertation Appendix B II-B to II-D,
// section 4.2): where the ball's printed logo is, from one spin-camera crop.
//
// Consumes: a crop of the ball (CV_8UC3 BGR or CV_8UC1 grey, as BallCropper makes it or as read
// from a folder of real crops), optionally with the ball's centre and radius as a seed.
// Produces: per crop a LogoResult: visible or not (or no ball / bad crop, with the reason), the
// logo centre on the unit sphere in the crop's view frame (topspin.BallCrop: x image right, y
// image down, z from the camera to the ball; the camera sees z < 0), the fitted ball circle.
// Options that matter: segment_fit (the circular segment correction of II-D), the two logo
// thresholds dark_fraction / difference_fraction, reference_crops, min_logo_pixels.
//
// Pipeline per crop:
//  1. Ball circle. The feature "red minus blue" separates the orange ball from the table (blue),
//     the white lines and the floor (grey), and the dark logo from the ball. From the seed
//     centre, edge_rays rays are searched from outside inward for the first place where the
//     feature rises above half-way between the border's level and the ball's (outside inward:
//     the dark logo inside the ball does not stop the search). A circle is fitted to those edge
//     points (algebraic fit, then geometric Gauss-Newton), edge points off the circle (a logo at
//     the limb, a white line touching the ball) are dropped and the circle refitted; a second
//     round of rays starts from the fitted circle with a threshold per ray (the ball's shading
//     differs around its rim).
//  2. Normalisation. The crop's red channel (grey for mono8) is resampled to a square image in
//     which the ball has the radius reference_radius_px at its centre: every crop lines up pixel
//     for pixel with the others, whatever the ball's size and place in the crop.
//  3. Logo-free reference (Fig. 3 b): the pixel-wise median of the last reference_crops
//     normalised crops. The logo turns with the ball, so in most crops it is elsewhere and the
//     median shows the bare ball with its shading and highlights. Until min_reference_crops
//     crops are in it the difference test is off and only the colour threshold marks the logo
//     (LogoResult::used_reference says which).
//  4. Logo pixels (Fig. 3 c, e, f): colour threshold OR difference threshold, inside the ball's
//     disc less a rim band of rim_band_px (the rim's pixels mix ball and background). Colour:
//     darker than dark_fraction of the ball's median level. Difference: darker than the
//     reference by more than difference_fraction of the reference (a threshold that follows the
//     shading; only darker counts, because the logo is ink: a brighter pixel is a highlight or
//     noise). The marks are closed (fills the logo's light key stripe and speckle holes) and the
//     largest connected region is the logo.
//  5. 3D projection (II-C): a normalised pixel (x, y) (offset from the centre over the radius)
//     is (x, y, -sqrt(1 - x^2 - y^2)) on the unit sphere: the crop is treated as an orthographic
//     view of the half of the ball facing the camera (BallCropper's virtual camera makes the
//     ball round; the perspective makes the visible cap a little smaller than a half sphere, by
//     asin(ball radius / distance), well under a degree at the spin camera's distance).
//  6. Logo centre (II-D), without segment fit: the normalised mean of the 3D points of the
//     logo's contour pixels, as in the paper.
//     With segment fit: a logo near the limb is only partly visible: what the camera sees is the
//     logo disc cut by the edge of the usable disc (the rim band's inner circle), a circular
//     segment, whose centroid lies inside the visible part, short of the logo's real centre.
//     Our reading of II-D on the sphere:
//       - c = the centroid of the visible logo ON THE SPHERE: the mean of its pixels' 3D points,
//         each weighted by the solid angle the pixel covers (1 / |z| per normalised pixel area);
//         this is the centroid the segment formula speaks of (an area centroid);
//       - A = the visible logo's area on the sphere (the same solid angles summed). The paper
//         approximates A from the contour's mean distance to the centroid (pi times its square,
//         exact only for a full circle); the pixels give it directly;
//       - the segment's half angle alpha solves A = r^2 / 2 (2 alpha - sin 2 alpha) with the
//         known logo radius r (logo angular_radius; A taken as the fraction of the full logo's
//         spherical area 2 pi (1 - cos r), times pi r^2, so the planar formula applies to the
//         fraction actually seen);
//       - the real centre lies d = 4 r sin^3(alpha) / (3 (2 alpha - sin 2 alpha)) from c, away
//         from the cut: the cut is a circle around the view axis, so "away" is radially outward
//         in the image, toward the limb. On the unit sphere a distance d is the angle
//         beta = d (the paper's 360 deg d / (2 pi r_ball) with r_ball = 1), so c is rotated by
//         beta about the axis (0, 0, -1) x c, which moves it away from the ball's point nearest
//         the camera. (The paper says "around the axis (0,0,1)"; a rotation about the view axis
//         would only turn c around the image centre, so we take the axis that moves c outward.)
//     The correction applies only when the logo region touches the cut; a logo fully inside
//     keeps the contour mean of the variant without segment fit, so the two variants differ
//     exactly on the logos the paper's correction is for. The corrected centre may lie beyond
//     the limb (z >= 0): then most of the logo is on the far side (step 7).
//  7. Visibility: at least min_logo_pixels logo pixels (counted in the normalised image, so the
//     threshold does not depend on the ball's size) and, with the segment fit, a centre at most
//     max_centre_beyond_limb behind the limb; else kNotVisible.
// Bad input never throws and never gives NaN: an empty crop, another type, a size outside the
// options' limits give kBadCrop (crop_problem says which); a crop without an orange disc of plausible size gives kNoBall;
// both with a message that starts with the caller's name of the crop ("camera overhead, frame 17").
// Not thread-safe (the median reference is state): one instance per camera.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "topspin/domain/ball_logo.h"

namespace topspin::logo {

struct LogoImageProcessingOptions {
  // --- Ball circle (step 1) ---
  // Rays from the centre along which the ball's edge is searched. Default 48.
  int edge_rays = 48;
  // An edge point further than this from the fitted circle is dropped before the refit [px,
  // crop]. Default 0.8.
  double edge_outlier_px = 0.8;
  // The ball's radius must lie in [min_ball_radius_px, max_ball_radius_px] [px, crop]; 0 for
  // the maximum = 0.75 of the crop's shorter side. Default 5 and 0.
  double min_ball_radius_px = 5.0;
  double max_ball_radius_px = 0.0;
  // The ball's red-minus-blue level must exceed the crop border's by this much, else no ball
  // [DN]. Default 40.
  double min_ball_contrast = 40.0;
  // At least this fraction of the rays must give edge points on the final circle. Default 0.4.
  double min_edge_fraction = 0.4;
  // Accepted crop sides [px]: a crop whose width or height is outside [min_crop_px, max_crop_px]
  // is a bad crop. Default 16..512.
  int min_crop_px = 16;
  int max_crop_px = 512;

  // --- Normalisation and reference (steps 2, 3) ---
  // Ball radius in the normalised image [px]. Default 24 (a little above the spin camera's
  // ~22 px, so the resampling never loses detail).
  double reference_radius_px = 24.0;
  // The reference is the median of the last this many crops (the paper's 50). Default 50.
  int reference_crops = 50;
  // The difference test is used once the reference holds this many crops. Default 15.
  int min_reference_crops = 15;

  // --- Logo pixels (step 4) ---
  // Colour threshold: a pixel is ink if its level is below this fraction of the ball's median
  // level. Default 0.5.
  double dark_fraction = 0.5;
  // Difference threshold: a pixel is ink if it is darker than the reference by more than this
  // fraction of the reference. Default 0.25.
  double difference_fraction = 0.25;
  // Band inside the ball's rim that is not searched for ink [px, crop]. Default 0.5.
  double rim_band_px = 0.5;
  // Side of the closing that fills the logo's key stripe and holes [px, normalised]; 0 = none.
  // Default 5.
  int closing_px = 5;

  // --- Logo centre and visibility (steps 6, 7) ---
  // The circular segment correction of II-D for logos cut by the limb. Default true.
  bool segment_fit = true;
  // The logo is visible with at least this many logo pixels (normalised image). Default 6.
  int min_logo_pixels = 6;
  // With segment_fit, a logo whose corrected centre lies more than this beyond the limb
  // (angle past the great circle z = 0) is the far side's: not visible [rad]. Default 0.05
  // (a sliver of a logo just behind the limb still gives a usable centre for the spin fit).
  double max_centre_beyond_limb = 0.05;

  // Empty if usable, else the first problem.
  std::string validate() const;
};

enum class LogoStatus { kVisible, kNotVisible, kNoBall, kBadCrop };
const char* to_string(LogoStatus s);
// Why process() gave kBadCrop (kNone for every other status).
enum class CropProblem { kNone, kNoPixels, kPixelType, kWrongSize };

// The seed of the circle fit: the crop's own idea of the ball (BallCrop's ball_center_px and
// ball_radius_px). Empty centre: the crop's centre; radius 0: unknown.
struct BallSeed {
  std::optional<Eigen::Vector2d> center_px;
  double radius_px = 0;
};

// The ball's circle in a crop.
struct BallCircle {
  bool found = false;
  std::string why_not;                          // when !found
  Eigen::Vector2d center_px = Eigen::Vector2d::Zero();
  double radius_px = 0;
  int edge_points = 0;                          // edge points on the final circle
  double ball_level = 0, border_level = 0;      // red minus blue [DN]
};

struct LogoResult {
  LogoStatus status = LogoStatus::kBadCrop;
  std::string message;                          // the reason for anything but kVisible; notes
  CropProblem crop_problem = CropProblem::kNone;  // which problem made it kBadCrop
  Eigen::Vector3d logo_view = Eigen::Vector3d::Zero();  // unit, view frame; zero unless kVisible
  double visibility = -1;                       // -1 (surely not) .. 1 (surely visible)
  int logo_pixels = 0;                          // normalised image pixels marked as logo
  Eigen::Vector2d ball_center_px = Eigen::Vector2d::Zero();  // fitted, crop pixels
  double ball_radius_px = 0;
  bool used_reference = false;                  // the difference to the median reference was used
  bool segment_corrected = false;               // the segment fit moved the centre
  double visible_fraction = 0;                  // seen logo area / whole logo area (on the sphere)
};

class LogoImageProcessing {
 public:
  // Throws std::invalid_argument if the logo or the options do not validate.
  explicit LogoImageProcessing(domain::BallLogo logo, LogoImageProcessingOptions options = {});

  // One crop. `name` starts every message ("camera overhead, frame 17"). Crops with a ball go
  // into the reference after they are processed.
  LogoResult process(const cv::Mat& crop, const BallSeed& seed = {}, std::string_view name = "crop");

  // Crops in the median reference, and the reference itself (CV_8U, normalised image; empty
  // until min_reference_crops crops are in it).
  int reference_count() const { return reference_count_; }
  const cv::Mat& reference() const { return reference_; }
  void reset_reference();
  // The last crop's normalised image and logo region (CV_8U, 255 = logo), for figures.
  const cv::Mat& last_normalised() const { return normalised_; }
  const cv::Mat& last_logo_mask() const { return region_; }

  const LogoImageProcessingOptions& options() const { return options_; }
  const domain::BallLogo& logo() const { return logo_; }

 private:
  void add_to_reference();

  domain::BallLogo logo_;
  LogoImageProcessingOptions options_;
  int side_ = 0;            // normalised image side
  double c0_ = 0;           // its centre
  // Per normalised pixel: normalised image radius^2 (2 for outside the ball).
  std::vector<float> s2_;
  std::vector<int> disc_;   // indices of the pixels inside the ball
  // Median reference: per disc pixel a sorted window of its last values, and the ring of crops.
  std::vector<std::uint8_t> sorted_, ring_;
  int reference_count_ = 0, ring_next_ = 0;
  cv::Mat reference_, normalised_, marks_, region_, labels_, stats_, centroids_, feature_;
};

// Step 1 alone: the ball's circle in a crop (CV_8UC3 BGR or CV_8UC1).
BallCircle fit_ball_circle(const cv::Mat& crop, const BallSeed& seed, const LogoImageProcessingOptions& options);

// Geometry of the segment fit (II-D), for a circle of radius 1: the half angle alpha in [0, pi]
// of the circular segment that covers `fraction` (0..1) of the circle's area, and the distance
// from the circle's centre to that segment's centroid.
double segment_half_angle(double fraction);
double segment_centroid_distance(double half_angle);

}  // namespace topspin::logo
