// The brand logo printed on the ball, and the ball's orientation that carries it.
//
// What it is: the one description of the logo that the renderer draws, the logo methods look
// for (docs/spin.md) and the evaluation scores against. The logo is a dark disc centred on the
// ball frame's +z axis, of angular radius `angular_radius` (the print's radius over the ball's),
// with a light key stripe from its centre to its rim along the ball frame's +x axis: without it
// a disc would not show its rotation about its own centre (the dissertation's Table 4.3 geodesic
// error measures exactly that rotation). Orientation: table_from_ball, a unit quaternion; a ball
// spinning at w (rad/s, table frame) turns as R(t + dt) = exp([w]x dt) R(t).
//
// Also the geometry of the logo methods shared by all of them: the logo position seen from the
// camera is the logo direction in the crop's view frame (x image right, y image down, z from the
// camera to the ball; messages topspin.BallCrop / topspin.LogoObservation), the vector angle and
// the geodesic distance of the dissertation's Table 4.3 (Appendix B III-D and III-E).
#pragma once

#include <algorithm>
#include <cmath>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace topspin::domain {

struct BallLogo {
  // Logo disc radius as an angle on the ball [rad]. Default 0.35 (a 14 mm print on a 40 mm
  // ball).
  double angular_radius = 0.35;
  // Half width of the light key stripe [rad, on the ball]. Default 0.045; 0 = a plain disc.
  double key_half_width = 0.045;

  // True if the point `p_ball` (unit vector, ball frame) is printed dark.
  bool inked(const Eigen::Vector3d& p_ball) const {
    if (p_ball.z() < std::cos(angular_radius)) return false;
    // The stripe: the great-circle band |angle to the xz plane| < key_half_width on the +x side.
    const bool in_stripe = p_ball.x() > 0 && std::abs(p_ball.y()) < std::sin(key_half_width);
    return !in_stripe;
  }
  // Empty if usable, else the problem.
  const char* validate() const {
    if (!(std::isfinite(angular_radius) && angular_radius > 0.01 && angular_radius < 1.5))
      return "logo angular_radius must be in (0.01, 1.5) rad";
    if (!(std::isfinite(key_half_width) && key_half_width >= 0 && key_half_width < angular_radius))
      return "logo key_half_width must be in [0, angular_radius)";
    return "";
  }
};

// The logo's direction in the table frame.
inline Eigen::Vector3d logo_direction(const Eigen::Quaterniond& table_from_ball) {
  return table_from_ball * Eigen::Vector3d::UnitZ();
}

// The orientation after turning at angular velocity w [rad/s, same frame as q's target] for dt.
inline Eigen::Quaterniond rotate_by_spin(const Eigen::Quaterniond& q, const Eigen::Vector3d& w, double dt) {
  const double angle = w.norm() * dt;
  if (!(angle > 1e-15)) return q;
  return (Eigen::Quaterniond(Eigen::AngleAxisd(angle, w.normalized())) * q).normalized();
}

// Rotation from a crop's view frame to the table frame, for a ball at `ball` seen by a camera at
// `camera_center` whose image x axis is `camera_x` (table frame): z_view along the ray to the
// ball, x_view the image x axis made orthogonal to it, y_view = z_view x x_view (image down).
inline Eigen::Quaterniond table_from_view(const Eigen::Vector3d& camera_center, const Eigen::Vector3d& camera_x,
                                          const Eigen::Vector3d& ball) {
  const Eigen::Vector3d z = (ball - camera_center).normalized();
  Eigen::Vector3d x = camera_x - camera_x.dot(z) * z;
  x.normalize();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Matrix3d r;
  r.col(0) = x;
  r.col(1) = y;
  r.col(2) = z;
  return Eigen::Quaterniond(r).normalized();
}

// Angle between two directions [rad] (Table 4.3's vector angle).
inline double vector_angle(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b));
}

// Geodesic distance in SO(3) [rad]: 2 acos |<q1, q2>| (Table 4.3, Appendix B III-D).
inline double geodesic_distance(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  const double d = std::abs(a.normalized().dot(b.normalized()));
  return 2.0 * std::acos(std::min(1.0, d));
}

}  // namespace topspin::domain
