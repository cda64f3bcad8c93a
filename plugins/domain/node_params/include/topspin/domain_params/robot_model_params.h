// The robot model as node parameters: base_position, base_yaw_deg, tool_offset, acceleration_max,
// jerk_max. Every node that needs the robot's kinematics (the motion planner, the KUKA clients,
// the controller simulator, a stroke source that checks reach) declares them through this one
// function, so a graph keeps them consistent with one YAML anchor (graphs/sim_rally.yaml's
// &adapter).
//
// Header-only, like every parameter group of the domain (node_params/): include it from nodes.
#pragma once

#include <cmath>
#include <stdexcept>
#include <vector>

#include <Eigen/Geometry>

#include <topspin/node.h>

#include "topspin/domain/robot_model.h"

namespace topspin::domain_params {

inline void add_robot_model_params(NodeSpec& spec) {
  const domain::RobotModelOptions d = domain::kr6r900sixx_default_options();
  const Eigen::Vector3d b = d.table_from_base.translation();
  const Eigen::Vector3d t = d.flange_from_tool.translation();
  std::vector<double> acc(d.limits.acceleration_max.data(), d.limits.acceleration_max.data() + 6);
  std::vector<double> jerk(d.limits.jerk_max.data(), d.limits.jerk_max.data() + 6);
  spec.param(ParamSpec::reals("base_position", {b.x(), b.y(), b.z()})
                 .size(3)
                 .unit("m")
                 .range(-5, 5)
                 .doc("Robot base origin (KUKA $ROBROOT) in the table frame. Default: 0.55 m behind the robot's "
                      "table end, 0.30 m below the playing surface (domain/robot_model.h)."))
      .param(ParamSpec::real("base_yaw_deg", 0.0)
                 .unit("deg")
                 .range(-180, 180)
                 .doc("Rotation of the robot base about the table's z axis (0: base x along table x)."))
      .param(ParamSpec::reals("tool_offset", {t.x(), t.y(), t.z()})
                 .size(3)
                 .unit("m")
                 .range(-1, 1)
                 .doc("Racket blade centre in the flange frame (the adapter). Default 0.15 m along the flange x axis."))
      .param(ParamSpec::reals("acceleration_max", acc)
                 .size(6)
                 .unit("rad/s^2")
                 .range(0.1, 1000)
                 .doc("Joint acceleration limits A1..A6 (not published by KUKA; domain/robot_model.h)."))
      .param(ParamSpec::reals("jerk_max", jerk)
                 .size(6)
                 .unit("rad/s^3")
                 .range(1, 100000)
                 .doc("Joint jerk limits A1..A6 used by the trajectory generator (not monitored by the controller)."));
}

// The model for those parameters (their sizes and ranges are checked by the ParamSpecs).
inline domain::RobotModel robot_model_from_params(const Params& p) {
  auto at = [&p](const char* name, std::size_t i) { return p.reals(name).at(i); };
  domain::RobotModelOptions o = domain::kr6r900sixx_default_options();
  o.table_from_base = Eigen::Isometry3d::Identity();
  o.table_from_base.linear() =
      Eigen::AngleAxisd(p.real("base_yaw_deg") * M_PI / 180.0, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  o.table_from_base.translation() = Eigen::Vector3d(at("base_position", 0), at("base_position", 1), at("base_position", 2));
  o.flange_from_tool = Eigen::Isometry3d::Identity();
  o.flange_from_tool.translation() = Eigen::Vector3d(at("tool_offset", 0), at("tool_offset", 1), at("tool_offset", 2));
  for (std::size_t i = 0; i < 6; ++i) {
    o.limits.acceleration_max[static_cast<Eigen::Index>(i)] = at("acceleration_max", i);
    o.limits.jerk_max[static_cast<Eigen::Index>(i)] = at("jerk_max", i);
  }
  return domain::RobotModel(o);
}

}  // namespace topspin::domain_params
