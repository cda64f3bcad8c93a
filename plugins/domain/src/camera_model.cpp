// Pinhole + OpenCV distortion camera model, the default lab rig and look_at().
// See camera_model.h for the model's equations.
#include "topspin/domain/camera_model.h"

#include <Eigen/LU>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace topspin::domain {
namespace {

// Derivative of the radial mapping r -> r * radial(r^2) with respect to r, as a function of
// s = r^2: 1 + 3 k1 s + 5 k2 s^2 + 7 k3 s^3.
double radial_slope(const CameraIntrinsics& k, double s) {
  return 1 + s * (3 * k.k1() + s * (5 * k.k2() + s * 7 * k.k3()));
}

// True if the radial mapping is strictly increasing on [0, r^2 = s]: a point further out would
// fold back onto the image (the polynomial model is only valid inside its calibrated field).
bool radial_monotonic_up_to(const CameraIntrinsics& k, double s) {
  constexpr int kSamples = 8;
  for (int i = 1; i <= kSamples; ++i) {
    if (!(radial_slope(k, s * i / kSamples) > 0)) return false;
  }
  return true;
}

bool valid_id_char(char c) {
  return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' ||
         c == '-' || c == '.';
}

}  // namespace

Eigen::Vector2d CameraModel::distort_normalized(const Eigen::Vector2d& n) const {
  const auto& k = intrinsics;
  const double x = n.x(), y = n.y();
  const double r2 = x * x + y * y;
  const double radial = 1 + r2 * (k.k1() + r2 * (k.k2() + r2 * k.k3()));
  const double xd = x * radial + 2 * k.p1() * x * y + k.p2() * (r2 + 2 * x * x);
  const double yd = y * radial + k.p1() * (r2 + 2 * y * y) + 2 * k.p2() * x * y;
  return {k.fx * xd + k.cx, k.fy * yd + k.cy};
}

std::optional<Eigen::Vector2d> CameraModel::project(const Eigen::Vector3d& p_table) const {
  const Eigen::Vector3d p = table_from_camera.inverse() * p_table;
  constexpr double kMinDepth = 1e-3;  // m
  if (!(p.z() > kMinDepth)) return std::nullopt;  // also rejects NaN
  const Eigen::Vector2d n(p.x() / p.z(), p.y() / p.z());
  if (!n.allFinite()) return std::nullopt;
  if (!radial_monotonic_up_to(intrinsics, n.squaredNorm())) return std::nullopt;
  return distort_normalized(n);
}

Eigen::Vector2d CameraModel::undistort_to_normalized(const Eigen::Vector2d& pixel) const {
  const auto& k = intrinsics;
  // Distorted normalised target.
  const Eigen::Vector2d target((pixel.x() - k.cx) / k.fx, (pixel.y() - k.cy) / k.fy);
  if (k.distortion == std::array<double, 5>{}) return target;
  Eigen::Vector2d n = target;
  Eigen::Vector2d best = target;
  double best_err = std::numeric_limits<double>::infinity();
  for (int iter = 0; iter < 30; ++iter) {
    const double x = n.x(), y = n.y();
    const double r2 = x * x + y * y;
    const double radial = 1 + r2 * (k.k1() + r2 * (k.k2() + r2 * k.k3()));
    const double dradial = k.k1() + r2 * (2 * k.k2() + r2 * 3 * k.k3());  // d radial / d r2
    const Eigen::Vector2d f(x * radial + 2 * k.p1() * x * y + k.p2() * (r2 + 2 * x * x),
                            y * radial + k.p1() * (r2 + 2 * y * y) + 2 * k.p2() * x * y);
    const Eigen::Vector2d residual = target - f;
    const double err = residual.squaredNorm();
    if (!std::isfinite(err)) break;
    if (err < best_err) {
      best_err = err;
      best = n;
    }
    if (err < 1e-30) break;
    Eigen::Matrix2d jac;
    jac(0, 0) = radial + 2 * x * x * dradial + 2 * k.p1() * y + 6 * k.p2() * x;
    jac(0, 1) = 2 * x * y * dradial + 2 * k.p1() * x + 2 * k.p2() * y;
    jac(1, 0) = 2 * x * y * dradial + 2 * k.p1() * x + 2 * k.p2() * y;
    jac(1, 1) = radial + 2 * y * y * dradial + 6 * k.p1() * y + 2 * k.p2() * x;
    const double det = jac.determinant();
    if (std::abs(det) > 1e-12) {
      n += jac.inverse() * residual;
    } else {
      n += residual;  // fixed-point step where the Jacobian degenerates
    }
  }
  return best;
}

Eigen::Vector2d CameraModel::undistort_pixel(const Eigen::Vector2d& pixel) const {
  const Eigen::Vector2d n = undistort_to_normalized(pixel);
  return {intrinsics.fx * n.x() + intrinsics.cx, intrinsics.fy * n.y() + intrinsics.cy};
}

Eigen::Vector3d CameraModel::ray_in_table(const Eigen::Vector2d& pixel) const {
  const Eigen::Vector2d n = undistort_to_normalized(pixel);
  return (table_from_camera.linear() * Eigen::Vector3d(n.x(), n.y(), 1)).normalized();
}

Eigen::Matrix3d CameraModel::camera_matrix() const {
  Eigen::Matrix3d k = Eigen::Matrix3d::Identity();
  k(0, 0) = intrinsics.fx;
  k(1, 1) = intrinsics.fy;
  k(0, 2) = intrinsics.cx;
  k(1, 2) = intrinsics.cy;
  return k;
}

Eigen::Matrix<double, 3, 4> CameraModel::projection_matrix() const {
  const Eigen::Isometry3d cam_from_table = table_from_camera.inverse();
  Eigen::Matrix<double, 3, 4> rt;
  rt.leftCols<3>() = cam_from_table.linear();
  rt.col(3) = cam_from_table.translation();
  return camera_matrix() * rt;
}

bool CameraModel::in_image(const Eigen::Vector2d& pixel, double margin_px) const {
  return pixel.x() >= -0.5 + margin_px && pixel.x() < width - 0.5 - margin_px &&
         pixel.y() >= -0.5 + margin_px && pixel.y() < height - 0.5 - margin_px;
}

std::string CameraModel::validate() const {
  if (id.empty()) return "id must not be empty";
  for (char c : id) {
    if (!valid_id_char(c)) return "id '" + id + "' may only contain letters, digits, '_', '-', '.'";
  }
  if (width <= 0 || height <= 0 || width > 65535 || height > 65535) {
    return "image size " + std::to_string(width) + "x" + std::to_string(height) +
           " must be within 1..65535 pixels";
  }
  if (!std::isfinite(fps) || fps <= 0) return "fps must be a finite number > 0";
  if (!std::isfinite(exposure_s) || exposure_s < 0) return "exposure_s must be a finite number >= 0";
  if (exposure_s > 1.0 / fps * (1 + 1e-9)) return "exposure_s must not exceed the frame period 1/fps";
  const auto& k = intrinsics;
  if (!std::isfinite(k.fx) || !std::isfinite(k.fy) || k.fx <= 0 || k.fy <= 0) {
    return "camera matrix is singular: fx and fy must be finite and > 0";
  }
  if (!std::isfinite(k.cx) || !std::isfinite(k.cy) || k.cx < -0.5 || k.cx > width - 0.5 ||
      k.cy < -0.5 || k.cy > height - 0.5) {
    return "principal point (cx, cy) must lie inside the image";
  }
  for (double d : k.distortion) {
    if (!std::isfinite(d)) return "distortion coefficients must be finite";
  }
  const Eigen::Matrix3d r = table_from_camera.linear();
  if (!r.allFinite() || !table_from_camera.translation().allFinite()) {
    return "table_from_camera must be finite";
  }
  if ((r.transpose() * r - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-6 ||
      r.determinant() < 0) {
    return "table_from_camera rotation must be orthonormal with determinant +1";
  }
  return {};
}

const CameraModel* CameraRig::find(std::string_view id) const {
  for (const auto& c : cameras) {
    if (c.id == id) return &c;
  }
  return nullptr;
}

CameraModel* CameraRig::find(std::string_view id) {
  for (auto& c : cameras) {
    if (c.id == id) return &c;
  }
  return nullptr;
}

Eigen::Isometry3d look_at(const Eigen::Vector3d& eye, const Eigen::Vector3d& target) {
  const Eigen::Vector3d forward = target - eye;
  if (!eye.allFinite() || !target.allFinite() || forward.norm() < 1e-9) {
    throw std::invalid_argument("look_at: eye and target must be finite and distinct");
  }
  const Eigen::Vector3d z = forward.normalized();
  const Eigen::Vector3d down(0, 0, -1);
  const Eigen::Vector3d x_raw = down.cross(z);
  if (x_raw.norm() < 1e-9) {
    throw std::invalid_argument("look_at: view direction is vertical, image x axis undefined");
  }
  const Eigen::Vector3d x = x_raw.normalized();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear().col(0) = x;
  pose.linear().col(1) = y;
  pose.linear().col(2) = z;
  pose.translation() = eye;
  return pose;
}

CameraRig default_camera_rig() {
  // Lab: floor 0.76 m below the playing surface, cameras 2.75 m above the floor (z = 1.99 m in
  // the table frame), in the corners of a 5.94 m x 4.8 m ceiling rectangle centred on the
  // table (x from -1.6 m behind the robot's end to 4.34 m behind the opponent's end, y = +-2.4
  // m). Each looks at a point 0.2 m above the table centre so the flight volume fills the
  // image. Depths to the table are 3 m to 5.7 m (dissertation Appendix E: 2.6 m
  // to 5.3 m in the real lab).
  constexpr double kCeilingZ = 2.75 - 0.76;
  const Eigen::Vector3d aim(1.37, 0.0, 0.2);
  struct Corner {
    const char* id;
    double x, y;
    double dcx, dcy;  // small principal point offsets, as a real calibration has
    double k1, k2, p1, p2;
  };
  const Corner corners[] = {
      {"cam0", -1.6, 2.4, 1.8, -2.3, -0.112, 0.094, 0.00041, -0.00027},
      {"cam1", -1.6, -2.4, -2.6, 1.4, -0.108, 0.087, -0.00033, 0.00018},
      {"cam2", 4.34, 2.4, 0.9, 3.1, -0.115, 0.101, 0.00022, 0.00035},
      {"cam3", 4.34, -2.4, -1.2, -0.7, -0.105, 0.083, -0.00029, -0.00041},
  };
  CameraRig rig;
  for (const auto& c : corners) {
    CameraModel cam;
    cam.id = c.id;
    cam.description = "Chameleon3-like CM3-U3-13Y3C, 1/2\" 4.8 um pixels, 6 mm lens (simulated)";
    cam.width = 1280;
    cam.height = 1024;
    cam.fps = 150;
    cam.exposure_s = 0.002;
    cam.intrinsics.fx = 1250;
    cam.intrinsics.fy = 1250;
    cam.intrinsics.cx = 639.5 + c.dcx;
    cam.intrinsics.cy = 511.5 + c.dcy;
    cam.intrinsics.distortion = {c.k1, c.k2, c.p1, c.p2, 0.0};
    cam.table_from_camera = look_at(Eigen::Vector3d(c.x, c.y, kCeilingZ), aim);
    rig.cameras.push_back(cam);
  }
  // Overhead spin camera: straight down over the net, image x across the table (+y), image y
  // along it (+x, toward the opponent): the 1920 px span the table's width and the 400 px a band
  // of about 0.35 m that every ball crosses toward the robot in 15-30 frames, with the ball about
  // 45 px wide (Appendix B II: the logo methods' crops). The 400-row region sits on the
  // opponent's side of the sensor's centre (cy = 20), so the pass ends at the net: the logo's
  // spin is known before the ball reaches the robot's half.
  CameraModel top;
  top.id = "overhead";
  top.description = "Grasshopper3-like GS3-U3-23S6C, 1920x400 region, 5.86 um pixels, 12 mm lens (simulated)";
  top.width = 1920;
  top.height = 400;
  top.fps = 380;
  top.exposure_s = 0.00025;
  top.intrinsics.fx = 2048;
  top.intrinsics.fy = 2048;
  top.intrinsics.cx = 959.5;
  top.intrinsics.cy = 20.0;
  top.intrinsics.distortion = {-0.032, 0.011, 0.0, 0.0, 0.0};
  top.table_from_camera = Eigen::Isometry3d::Identity();
  top.table_from_camera.linear().col(0) = Eigen::Vector3d(0, 1, 0);
  top.table_from_camera.linear().col(1) = Eigen::Vector3d(1, 0, 0);
  top.table_from_camera.linear().col(2) = Eigen::Vector3d(0, 0, -1);
  top.table_from_camera.translation() = Eigen::Vector3d(1.37, 0.0, 2.1);
  rig.cameras.push_back(top);
  return rig;
}

}  // namespace topspin::domain
