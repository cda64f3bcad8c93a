// Shared pieces of the robot plugin's nodes; see robot_nodes.h.
#include "robot_nodes.h"

#include <cmath>
#include <stdexcept>

namespace topspin::robot::nodes {

msg::RacketPose racket_from_joints(const domain::RobotModel& model, const domain::JointVector& q,
                                   const domain::JointVector& qd) {
  msg::RacketPose r;
  const Eigen::Isometry3d pose = model.tool_in_table(q);
  r.position = pose.translation();
  r.orientation = message_orientation_from_tool(pose.linear());
  const Eigen::Matrix<double, 6, 1> twist = model.tool_jacobian_in_table(q) * qd;
  r.linear_velocity = twist.head<3>();
  r.angular_velocity = twist.tail<3>();
  return r;
}

Eigen::Vector3d vector3(const std::vector<double>& v) {
  if (v.size() != 3) throw std::invalid_argument("expected 3 values");
  return Eigen::Vector3d(v[0], v[1], v[2]);
}

domain::JointVector joints6(const std::vector<double>& v) {
  if (v.size() != 6) throw std::invalid_argument("expected 6 values");
  domain::JointVector q;
  for (int i = 0; i < 6; ++i) q[i] = v[static_cast<std::size_t>(i)];
  return q;
}

Json json_vector(const Eigen::Ref<const Eigen::VectorXd>& v, double scale) {
  Json a = Json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) a.push_back(v[i] * scale);
  return a;
}

std::string clip(const std::string& s, std::size_t max) { return s.size() <= max ? s : s.substr(0, max) + "..."; }

}  // namespace topspin::robot::nodes
