// The two racket frames of the project, and the fixed rotation between them:
//   message frame  topspin.StrokeTarget / topspin.RacketPose orientations (policy/stroke_action.h):
//                  z = face normal; at zero angles x up, y toward -y of the table, z toward the
//                  opponent;
//   tool frame     the robot model's (domain/robot_model.h): x = face normal; in the ready pose
//                  x toward the opponent, y = table y, z up.
// Every node that turns a message orientation into a robot pose (or back) goes through these,
// once, at its boundary.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace topspin::robot {

// The tool rotation (in the table frame) of a message orientation. A zero or non-finite
// quaternion gives a non-finite matrix (the caller's finiteness check refuses it).
Eigen::Matrix3d tool_rotation_from_message(const Eigen::Quaterniond& message_orientation);
Eigen::Quaterniond message_orientation_from_tool(const Eigen::Matrix3d& tool_rotation);

}  // namespace topspin::robot
