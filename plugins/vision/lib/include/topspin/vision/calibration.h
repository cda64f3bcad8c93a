// Multi-camera calibration from board views (circle grid, chessboard or ChArUco board,
// calibration_target.h): per-camera intrinsics, stereo initialisation against a master camera,
// joint bundle adjustment with the board's point distances, and the table frame from known
// points. The library behind `topspin calibrate`.
//
// Method (dissertation Appendix A section 3.1, eq. 19; Yapeng Gao's multi-camera calibration):
//  1. Intrinsics and distortion per camera from all of its board views (Zhang's method, OpenCV
//     calibrateCamera; k1 k2 p1 p2 [k3]).
//  2. Extrinsics initialised by stereo calibration (OpenCV stereoCalibrate, intrinsics fixed) of
//     every other ("slave") camera against the master camera on the views both saw; a camera
//     that shares no view with the master is chained through one that does.
//  3. Bundle adjustment (Ceres) over every view seen by >= 2 cameras: free 3D board points X_i
//     (master-camera frame), every camera's pose and, optionally, its intrinsics, minimising
//        sum_ij |P_j(X_i) - x_ij|^2 / sigma_px^2  +  sum_(a,b) (|X_a - X_b| - D_ab)^2 / sigma_D^2
//     over the reprojections (OpenCV distortion model) and the known distances D between
//     neighbouring board points (eq. 19 with lambda = sigma_px^2 / sigma_D^2). The distance term
//     fixes the scale, which free points alone leave open. Huber loss on the reprojections.
//     A board point enters only where >= 2 cameras saw it in that view (a ChArUco view may show
//     each camera a different part of the board).
//  4. Table frame: a rigid transform (Kabsch/Umeyama, no scale) from the master frame to the
//     table frame, fitted to known points: board circles of a view whose board pose in the table
//     frame is known (e.g. the board lying at a marked spot on the table), and/or named points
//     with known table coordinates seen in >= 2 cameras (table corners, net posts).
//
// Consumes: per camera, the detected board points of each view with their ids (a view = one
// board pose, the same name in every camera), the image size; optional known points / board
// poses.
// Produces: CalibrationResult with the rig (table frame if references were given, else the
// master camera's frame) and a report: reprojection RMS per camera and overall before and after
// the adjustment, the average epipolar error of every camera against its stereo reference
// (after the stereo initialisation and after the adjustment), neighbour-distance error (mm),
// table-fit residual (mm), every skipped image.
// Parameters that matter: master_camera, fix_k3, refine_intrinsics, pixel_sigma_px /
// distance_sigma_m (lambda), huber_px.
#pragma once

#include <Eigen/Geometry>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "topspin/domain/camera_model.h"
#include "topspin/vision/calibration_board.h"
#include "topspin/vision/calibration_target.h"

namespace topspin::vision {

// One board pose seen by one camera.
struct ViewDetection {
  std::string view;                       // view name (image file stem), shared across cameras
  std::vector<Eigen::Vector2d> centres;   // board points, distorted px
  // Board point id (BoardSpec::object_points() index) of each entry of centres; empty: every
  // point of the board in id order.
  std::vector<int> ids;
};

struct CameraDetections {
  std::string camera_id;
  int width = 0, height = 0;              // image size in pixels
  std::vector<ViewDetection> views;
};

// An image that was not used, and why ("circle grid not found", "blurred: ...", "too few
// ChArUco corners: ...", "cannot read image", ...).
struct CalibrationSkip {
  std::string camera;
  std::string image;
  std::string reason;
};

struct FolderDetections {
  std::vector<CameraDetections> cameras;  // sorted by camera id
  std::vector<CalibrationSkip> skips;
};

// Where the images of each camera are.
struct ImageLayout {
  // Empty: root/<camera_id>/<view>.<ext>, one folder per camera. Otherwise the camera ids, and
  // every camera's images lie in root itself, named <camera_id><view>.<ext> (left01.jpg,
  // right01.jpg: cameras "left" and "right", view "01"). The longest matching id wins; files
  // of no listed camera are ignored.
  std::vector<std::string> camera_prefixes;
};

// Reads the images of every camera (ImageLayout; extensions png, jpg, jpeg, bmp, tif, tiff,
// sorted by name) and detects the board in every image. Unreadable images, images whose size
// differs from the camera's first image, and images where the board is not found (or is
// blurred, or too little of it is seen) become skips with the reason. Throws
// std::runtime_error if root is not a directory or holds no camera's images.
FolderDetections detect_in_image_folders(const std::filesystem::path& root, const BoardSpec& board,
                                         const ImageLayout& layout = {}, const BoardDetectOptions& detect = {});
FolderDetections detect_in_image_folders(const std::filesystem::path& root, const CircleGridSpec& spec);

// A point with known table-frame coordinates and its pixels in some cameras.
struct KnownPoint {
  std::string name;
  Eigen::Vector3d table = Eigen::Vector3d::Zero();                        // m, table frame
  std::vector<std::pair<std::string, Eigen::Vector2d>> observations;      // camera id, distorted px
};

// The board of view `view` lay at this pose in the table frame.
struct KnownBoardPose {
  std::string view;
  Eigen::Isometry3d table_from_board = Eigen::Isometry3d::Identity();
};

struct CalibrationOptions {
  // The board (default: the 4x11 asymmetric circle grid, 0.06 m).
  BoardSpec board;
  // Fewest board points a view must hold to be used (partial ChArUco views). Default 6.
  int min_points_per_view = 6;
  // Camera whose frame is the adjustment's reference. Empty: the first camera (sorted by id).
  std::string master_camera;
  // Minimum views per camera for its intrinsic calibration. Default 4.
  int min_views_per_camera = 4;
  // Hold k3 at 0 (recommended unless the lens is wide-angle). Default true.
  bool fix_k3 = true;
  // Let the bundle adjustment refine every camera's intrinsics and distortion as well as its
  // pose. Default true.
  bool refine_intrinsics = true;
  // Expected detection noise (px); weights the reprojection residuals. Default 0.2 px.
  double pixel_sigma_px = 0.2;
  // Expected error of the printed circle distances (m); weights the distance term (eq. 19).
  // Default 2e-4 m.
  double distance_sigma_m = 2e-4;
  // Huber loss threshold on reprojection errors (px); <= 0: plain least squares. Default 1 px.
  double huber_px = 1.0;
  // Run step 3. false: stop after the stereo initialisation (the "stereo calibration" column of
  // Appendix A Table 3; the report's final RMS then equals the initial one). Default true.
  bool bundle_adjustment = true;
  // Bundle adjustment iteration limit. Default 100.
  int max_iterations = 100;
  // fps, exposure and description for the written cameras, by id; cameras not in it get
  // default_fps / default_exposure_s.
  std::optional<domain::CameraRig> template_rig;
  double default_fps = 150;
  double default_exposure_s = 0.002;
};

struct CameraCalibrationReport {
  std::string id;
  int views_detected = 0;        // usable board views
  int views_partial = 0;         // of those, views with only part of the board (ChArUco)
  int views_in_adjustment = 0;   // of those, seen by >= 2 cameras
  double intrinsic_rms_px = 0;   // calibrateCamera's RMS reprojection error
  double stereo_rms_px = 0;      // stereoCalibrate against its reference camera (0 for the master)
  std::string stereo_reference;  // the camera it was initialised against
  double initial_rms_px = 0;     // reprojection RMS in the adjustment's views, before
  double final_rms_px = 0;       // ... and after the bundle adjustment
  // Average epipolar error against stereo_reference as OpenCV's stereo_calib sample computes
  // it: over the points both cameras saw, undistorted with each camera's model, the distance of
  // the point to the epipolar line of its partner in the first image plus that in the second
  // (px). After the stereo initialisation and after the adjustment; 0 for the master.
  double stereo_epipolar_px = 0;
  double final_epipolar_px = 0;
  int epipolar_points = 0;
};

struct CalibrationResult {
  bool ok = false;
  std::string message;                       // why it failed, or a summary
  domain::CameraRig rig;                     // the calibrated cameras, same order as the report
  bool table_frame = false;                  // rig is in the table frame (else master frame)
  std::string master_camera;
  std::vector<CameraCalibrationReport> cameras;
  int adjustment_views = 0;
  double initial_rms_px = 0, final_rms_px = 0;  // over all adjustment residuals
  // Point-weighted mean of the cameras' epipolar errors (0 with no stereo pair).
  double stereo_epipolar_px = 0, final_epipolar_px = 0;
  double distance_rms_mm = 0;                // |X_a - X_b| - D over all neighbour pairs, after
  double table_fit_rms_mm = 0;               // residual of the table-frame fit
  int table_fit_points = 0;
  int iterations = 0;                        // bundle adjustment iterations
  std::vector<CalibrationSkip> skips;        // images and references that were not used
};

// Runs steps 1-4. Never throws for bad data: failures come back as ok = false with a message
// ("camera cam3 has 2 views with the full grid, need 4"); bad options throw
// std::invalid_argument.
CalibrationResult calibrate_rig(const std::vector<CameraDetections>& detections, const CalibrationOptions& options,
                                const std::vector<KnownPoint>& known_points = {},
                                const std::vector<KnownBoardPose>& known_boards = {});

// Known points from CSV `point,x,y,z,camera,u,v` (one row per observation; metres and distorted
// pixels; header and '#' comments allowed). Throws std::runtime_error "path:line: problem".
std::vector<KnownPoint> read_known_points_csv(const std::string& path);
std::vector<KnownPoint> parse_known_points_csv(const std::string& text, const std::string& source_name);

// Rigid transform dst = T * src minimising the squared distances (Kabsch/Umeyama, no scale).
// nullopt for fewer than 3 points or (near) collinear points.
std::optional<Eigen::Isometry3d> fit_rigid_transform(const std::vector<Eigen::Vector3d>& src,
                                                      const std::vector<Eigen::Vector3d>& dst);

}  // namespace topspin::vision
