#include "topspin/robot/racket_frames.h"

#include <cmath>

namespace topspin::robot {
namespace {
// Columns: the tool axes expressed in the message frame (x_tool = z_msg, y_tool = -y_msg,
// z_tool = x_msg); a proper rotation.
Eigen::Matrix3d message_from_tool() {
  Eigen::Matrix3d m;
  m.col(0) = Eigen::Vector3d::UnitZ();
  m.col(1) = -Eigen::Vector3d::UnitY();
  m.col(2) = Eigen::Vector3d::UnitX();
  return m;
}
}  // namespace

Eigen::Matrix3d tool_rotation_from_message(const Eigen::Quaterniond& q) {
  // Eigen's normalized() of a zero quaternion is not finite either, but say so explicitly.
  const double n = q.norm();
  const Eigen::Quaterniond u = n > 0 && std::isfinite(n) ? Eigen::Quaterniond(q.coeffs() / n) : Eigen::Quaterniond(q.coeffs() * NAN);
  return u.toRotationMatrix() * message_from_tool();
}

Eigen::Quaterniond message_orientation_from_tool(const Eigen::Matrix3d& r) {
  return Eigen::Quaterniond(r * message_from_tool().transpose()).normalized();
}

}  // namespace topspin::robot
