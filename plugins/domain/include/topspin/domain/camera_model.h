// Pinhole camera with OpenCV's distortion model, posed in the table frame, and the camera rig
// (all cameras of the lab) with its calibration YAML file.
//
// What it is: the one camera description every part of topspin shares (Embree renderer, ball
// detectors, triangulation, calibration tool). A CameraModel maps a point in the table frame to
// a distorted pixel and a pixel back to a viewing ray.
//
// Model (OpenCV's `calib3d` model, the one the dissertation's cameras were calibrated with,
// Appendix A section 3.1):
//   p_cam = camera_from_table * p_table             (camera axes: x right, y down, z forward)
//   x = X/Z, y = Y/Z, r^2 = x^2 + y^2
//   radial = 1 + k1 r^2 + k2 r^4 + k3 r^6
//   x_d = x radial + 2 p1 x y + p2 (r^2 + 2 x^2)
//   y_d = y radial + p1 (r^2 + 2 y^2) + 2 p2 x y
//   u = fx x_d + cx,  v = fy y_d + cy               (pixel centres at integer coordinates)
// Units: metres in the table frame, pixels in the image, seconds for time.
//
// Consumes: intrinsics (fx, fy, cx, cy, k1 k2 p1 p2 k3), pose table_from_camera, image size,
// frame rate, exposure. Produces: projections, undistorted normalised coordinates, rays,
// the 3x4 projection matrix K [R|t] used by linear triangulation.
//
// The calibration file format is documented in docs/calibration-format.md; load_camera_rig()
// validates every field and throws std::runtime_error naming "file:line: field: problem".
// default_camera_rig() is the simulated lab: four Chameleon3-like 1280x1024 cameras at 150 fps in
// the ceiling corners (dissertation chapter 2, Appendix A Fig. 1) and one Grasshopper3-like
// overhead camera with a 1920x400 region at 380 fps, 0.25 ms exposure (Appendix B section II).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace topspin::domain {

struct CameraIntrinsics {
  // Focal lengths in pixels (> 0). Default 0: an unset camera is invalid (see validate()).
  double fx = 0, fy = 0;
  // Principal point in pixels (inside the image).
  double cx = 0, cy = 0;
  // Distortion coefficients in OpenCV order k1, k2, p1, p2, k3 (dimensionless). Default: none.
  std::array<double, 5> distortion{};

  double k1() const { return distortion[0]; }
  double k2() const { return distortion[1]; }
  double p1() const { return distortion[2]; }
  double p2() const { return distortion[3]; }
  double k3() const { return distortion[4]; }
};

struct CameraModel {
  // Unique name within a rig, e.g. "cam0". Used in logs and in detection files.
  std::string id;
  // Optional free text: sensor, lens, serial number ("Chameleon3 CM3-U3-13Y3C, 6 mm").
  std::string description;
  // Image size in pixels (> 0).
  int width = 0, height = 0;
  // Frame rate in frames per second (> 0). Default 150 (the Chameleon3s of the dissertation).
  double fps = 150;
  // Exposure time in seconds, 0 <= exposure_s <= 1/fps (motion blur in the renderer).
  double exposure_s = 0.002;
  CameraIntrinsics intrinsics;
  // Camera pose in the table frame: p_table = table_from_camera * p_cam. Camera axes are
  // OpenCV's (x right, y down, z forward, along the optical axis).
  Eigen::Isometry3d table_from_camera = Eigen::Isometry3d::Identity();

  // Distorted pixel of a point in the table frame; nullopt if the point is behind the camera
  // (Z <= 1 mm) or beyond the field of view where the distortion polynomial stops being
  // monotonic (a point there would fold back into the image). The pixel may lie outside the
  // image; see in_image().
  std::optional<Eigen::Vector2d> project(const Eigen::Vector3d& p_table) const;
  // Inverse of the distortion: normalised coordinates (x, y) with (x, y, 1) the ray in the camera
  // frame. Gauss-Newton on the distortion function, started at the distorted point (converges
  // to < 1e-12 in a few iterations inside the image; at most 30 iterations). A non-finite pixel
  // gives a non-finite result: callers (triangulation) reject non-finite detections first.
  Eigen::Vector2d undistort_to_normalized(const Eigen::Vector2d& pixel) const;
  // Undistorted pixel (ideal pinhole image): K * (x, y, 1) of undistort_to_normalized().
  Eigen::Vector2d undistort_pixel(const Eigen::Vector2d& pixel) const;
  // Distorted pixel of normalised coordinates (x, y) in the camera frame (no visibility check).
  Eigen::Vector2d distort_normalized(const Eigen::Vector2d& normalized) const;
  // Unit viewing direction through a pixel, in the table frame (starts at camera_center()).
  Eigen::Vector3d ray_in_table(const Eigen::Vector2d& pixel) const;
  // Optical centre in the table frame (m).
  Eigen::Vector3d camera_center() const { return table_from_camera.translation(); }
  // K [R|t] with [R|t] = camera_from_table: maps homogeneous table points to homogeneous
  // undistorted pixels.
  Eigen::Matrix<double, 3, 4> projection_matrix() const;
  // K = [fx 0 cx; 0 fy cy; 0 0 1].
  Eigen::Matrix3d camera_matrix() const;
  Eigen::Isometry3d camera_from_table() const { return table_from_camera.inverse(); }
  // True if the pixel lies on the sensor: -0.5 <= u < width - 0.5, same for v.
  bool in_image(const Eigen::Vector2d& pixel, double margin_px = 0) const;
  // Empty string if the model is usable; otherwise the first problem found ("fx must be > 0").
  std::string validate() const;
};

struct CameraRig {
  std::vector<CameraModel> cameras;
  // The camera with this id, or nullptr.
  const CameraModel* find(std::string_view id) const;
  CameraModel* find(std::string_view id);
};

// Reads a rig from a calibration YAML file (docs/calibration-format.md). Throws
// std::runtime_error "path:line: field 'cameras[1].intrinsics.fx': must be > 0" on any problem:
// unreadable file, YAML syntax, missing or unknown field, wrong type, singular camera matrix,
// bad image size, duplicate id, non-orthonormal rotation.
CameraRig load_camera_rig(const std::string& yaml_path);
// Same from YAML text; source_name is used in messages in place of the path.
CameraRig parse_camera_rig(const std::string& yaml_text, const std::string& source_name);
// Writes the rig (full double precision, round-trips exactly). Throws std::runtime_error if the
// file cannot be written or a camera does not validate.
void save_camera_rig(const CameraRig& rig, const std::string& yaml_path);
std::string camera_rig_to_yaml(const CameraRig& rig);

// The simulated lab: cam0..cam3 Chameleon3-like (1280x1024, 150 fps, 2 ms, fx = fy = 1250 px,
// mild barrel distortion) in the four ceiling corners, 2.75 m above the floor, each aimed at the
// table centre; "overhead" Grasshopper3-like (1920x400 region, 380 fps, 0.25 ms, fx = fy = 2048
// px) 2.1 m above the table centre, its long image side across the table (the spin camera).
CameraRig default_camera_rig();

// Rotation (as table_from_camera) of a camera at `eye` looking at `target`, image x axis
// horizontal (camera y points as far down as possible). Throws std::invalid_argument if eye and
// target coincide or the view is exactly vertical (use an explicit rotation then).
Eigen::Isometry3d look_at(const Eigen::Vector3d& eye, const Eigen::Vector3d& target);

}  // namespace topspin::domain
