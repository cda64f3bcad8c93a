// The 4x11 asymmetric circle grid calibration target: its geometry, its detection in an image
// (OpenCV findCirclesGrid) and an exact planar renderer that draws it into any camera of a rig.
//
// Geometry (OpenCV's asymmetric grid, dissertation Appendix A section 3.1): `rows` rows of
// `cols` circles; circle (row i, column j) sits at board coordinates
//   ((2 j + i mod 2) * spacing_m, i * spacing_m, 0)
// in metres, in the order findCirclesGrid reports (row-major, pattern size cols x rows). The
// board frame has x along a row, y down the columns, z into the board (away from a camera that
// sees the printed side), origin at the first circle's centre. Nearest neighbours are the
// diagonal ones (spacing * sqrt 2); circles in one row are 2 * spacing apart.
//
// Renderer (for tests and evaluation, independent of the Embree renderer): the board is drawn
// once per view with OpenCV (anti-aliased filled circles, texel no larger than a sub-sample's
// footprint on the board) and mapped into the camera image with cv::remap through the exact
// plane-to-image homography and the camera's lens distortion: every sub-sample of a pixel is
// undistorted with the camera model and mapped through the inverse homography onto the board;
// a pixel is the area average of its supersampling^2 sub-samples (cv::resize INTER_AREA). Only
// the board's bounding region is rendered. Blur and sensor noise are added from a seeded
// generator. Only the printed side is drawn; the back is plain.
#pragma once

#include <Eigen/Geometry>
#include <opencv2/core.hpp>
#include <optional>
#include <random>
#include <vector>

#include "topspin/domain/camera_model.h"

namespace topspin::vision {

struct CircleGridSpec {
  // Circles per row (OpenCV pattern width). Default 4.
  int cols = 4;
  // Rows (OpenCV pattern height). Default 11.
  int rows = 11;
  // Row pitch in metres; circles in a row are 2 * spacing_m apart, diagonal neighbours
  // spacing_m * sqrt(2). Default 0.06 m (a 0.62 m x 0.8 m board with the margin).
  double spacing_m = 0.06;
  // Printed circle diameter in metres (rendering only; detection does not need it). Default
  // 0.045 m.
  double circle_diameter_m = 0.045;
  // White border around the outermost circle centres, metres. Default 0.1 m.
  double margin_m = 0.1;

  int count() const { return cols * rows; }
  // Board coordinates (m, z = 0) of every circle, in detection order.
  std::vector<Eigen::Vector3d> object_points() const;
  // Pairs (a, b) of neighbouring circles with their true distance (m): diagonal neighbours and
  // neighbours within a row. Used by the distance term of the bundle adjustment (eq. 19).
  struct Neighbour {
    int a = 0, b = 0;
    double distance_m = 0;
  };
  std::vector<Neighbour> neighbours() const;
  // Throws std::invalid_argument unless cols, rows >= 2, spacing > 0, diameter in (0, spacing*sqrt2).
  void validate() const;
};

// Circle centres found in a grey or BGR image, in object_points() order; nullopt if the full grid
// is not found. Steps: one blob detection (SimpleBlobDetector, dark blobs >= 8 px area,
// thresholds 40..200 in steps of 20); cv::findCirclesGrid (CALIB_CB_ASYMMETRIC_GRID) on those
// blobs, then its clustering variant, then both on the image upscaled 2x; every returned centre
// snapped to its blob (the clustering finder can return extrapolated corners); the labelling made
// right-handed as seen from the printed side (the grid's mirror symmetry i -> rows-1-i would
// otherwise let two cameras label one board differently); and a consistency check (a homography
// must reproduce every centre within 15 % of the neighbour spacing). Any failure: nullopt.
// An 8-bit single-channel view or copy of a grey, BGR or BGRA image (other depths stretched to
// 0..255): what every board detector works on. Empty for any other channel count.
cv::Mat to_grey_8bit(const cv::Mat& image);

std::optional<std::vector<Eigen::Vector2d>> detect_circle_grid(const cv::Mat& image, const CircleGridSpec& spec);

struct BoardRenderOptions {
  // Grey levels (0..255) of the scene behind the board, the board's white and the circles.
  double background = 70, paper = 215, ink = 25;
  // Gaussian blur (optics, focus) in pixels, 0 = none. Default 0.6 px.
  double blur_sigma_px = 0.6;
  // Additive Gaussian sensor noise, grey levels (standard deviation). Default 2.
  double noise_sigma = 2.0;
  // Most sub-samples per pixel and axis (1..8); the pixel is their area average. Fewer are
  // used where the circles are large (at least 40 sub-samples across a circle). Default 4.
  int supersampling = 4;
  // Output 8-bit BGR (true) or 8-bit grey (false). Default BGR (what cameras deliver).
  bool bgr = true;
};

struct BoardView {
  cv::Mat image;                              // camera-sized 8-bit image
  std::vector<Eigen::Vector2d> true_centres;  // projected circle centres (distorted pixels)
  bool front_visible = false;  // the printed side faces the camera and every circle is in the image
};

// Renders the board posed at table_from_board into `camera`. Never throws for a board outside the
// view (the image is then plain background); throws std::invalid_argument for an invalid camera.
BoardView render_board_view(const domain::CameraModel& camera, const Eigen::Isometry3d& table_from_board,
                            const CircleGridSpec& spec, const BoardRenderOptions& options, std::mt19937_64& rng);

// The same renderer for many views of one camera: the per-pixel undistortion (the costly
// part, independent of the board pose) is computed once at construction (~10 MB per megapixel).
class BoardRenderer {
 public:
  // Throws std::invalid_argument for an invalid camera.
  explicit BoardRenderer(domain::CameraModel camera);
  BoardView render(const Eigen::Isometry3d& table_from_board, const CircleGridSpec& spec,
                   const BoardRenderOptions& options, std::mt19937_64& rng) const;
  const domain::CameraModel& camera() const { return camera_; }

 private:
  domain::CameraModel camera_;
  std::vector<Eigen::Vector2f> grid_;  // normalised coordinates of pixels (-1..width, -1..height)
};

}  // namespace topspin::vision
