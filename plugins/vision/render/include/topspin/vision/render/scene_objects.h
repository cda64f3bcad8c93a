// The moving things in front of the cameras for one frame: the ball, and generic primitives
// (capsules, boxes, rackets) with poses in the table frame for the robot arm, its racket and the
// player's arm and racket.
//
// What it is: the per-frame input of the renderer (camera_renderer.h). The robot kinematics and
// the ball world are computed elsewhere; they hand the renderer a list of shapes, so any robot
// model can be drawn (a link is a capsule or a box). Units: metres, seconds, table frame
// (x along the table from the robot's end, y across, z up from the playing surface).
//
// Colours are linear reflectances (albedo, 0..1) in R, G, B order; the presets below are the
// lab's objects: the orange 40 mm ball, KUKA orange robot links, the red and black rubbers of the
// racket, skin. The ball moves linearly over the exposure (motion blur); the other objects are
// drawn at their pose (no blur).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <optional>
#include <string>
#include <vector>

#include "topspin/domain/ball_logo.h"

namespace topspin::vision::render {

// Which moving thing a primitive belongs to (ground truth for the evaluation categories).
enum class ObjectGroup : unsigned char { kNone = 0, kRobot = 1, kPlayer = 2, kOther = 3 };
const char* to_string(ObjectGroup group);

// Linear RGB reflectances of the lab's objects.
namespace albedo {
inline Eigen::Vector3f ball_orange() { return {0.95f, 0.30f, 0.03f}; }
inline Eigen::Vector3f kuka_orange() { return {0.90f, 0.32f, 0.02f}; }
inline Eigen::Vector3f robot_dark() { return {0.05f, 0.05f, 0.06f}; }
inline Eigen::Vector3f racket_red() { return {0.62f, 0.03f, 0.03f}; }
inline Eigen::Vector3f racket_black() { return {0.02f, 0.02f, 0.02f}; }
inline Eigen::Vector3f wood() { return {0.45f, 0.30f, 0.15f}; }
inline Eigen::Vector3f skin() { return {0.60f, 0.36f, 0.26f}; }
inline Eigen::Vector3f shirt() { return {0.06f, 0.07f, 0.12f}; }
inline Eigen::Vector3f logo_ink() { return {0.04f, 0.03f, 0.03f}; }
}  // namespace albedo

// The ball: a sphere moving with constant velocity during the exposure. The state is given at
// time_s; the renderer evaluates position + velocity * (t - time_s) over the exposure. With a
// logo, the ball also turns at `angular_velocity` over the exposure (the logo is motion-blurred
// by both), from `orientation` at time_s.
struct BallObject {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  // m, centre at time_s
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();  // m/s
  double time_s = 0;                                   // s
  double radius = 0.02;                                // m, 40 mm ball (ITTF)
  Eigen::Vector3f albedo = albedo::ball_orange();
  std::optional<domain::BallLogo> logo;                // none: a plain ball
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();  // table_from_ball at time_s
  Eigen::Vector3d angular_velocity = Eigen::Vector3d::Zero();       // rad/s, table frame
  Eigen::Vector3f logo_albedo = albedo::logo_ink();
  Eigen::Vector3d position_at(double t) const { return position + velocity * (t - time_s); }
  Eigen::Quaterniond orientation_at(double t) const {
    return domain::rotate_by_spin(orientation, angular_velocity, t - time_s);
  }
};

// Cylinder with hemispherical caps between a and b (robot links, arms, fingers).
struct Capsule {
  Eigen::Vector3d a = Eigen::Vector3d::Zero();  // m
  Eigen::Vector3d b = Eigen::Vector3d::Zero();  // m
  double radius = 0.05;                          // m
  Eigen::Vector3f albedo = albedo::kuka_orange();
  ObjectGroup group = ObjectGroup::kRobot;
};

// Box centred at pose.translation(), axes along pose.linear()'s columns.
struct Box {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  Eigen::Vector3d half_extents{0.05, 0.05, 0.05};  // m
  Eigen::Vector3f albedo = albedo::kuka_orange();
  ObjectGroup group = ObjectGroup::kRobot;
};

// Table tennis racket. Frame: origin at the blade centre, +z the normal of the red side (the
// black side faces -z), the handle extends from the blade rim along -y.
struct Racket {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  double blade_radius = 0.076;     // m (blades are about 150-160 mm wide)
  double blade_thickness = 0.010;  // m, blade and both rubbers
  double handle_length = 0.100;    // m
  double handle_width = 0.028;     // m (along x)
  double handle_thickness = 0.024; // m (along z)
  Eigen::Vector3f red = albedo::racket_red();
  Eigen::Vector3f black = albedo::racket_black();
  Eigen::Vector3f handle = albedo::wood();
  ObjectGroup group = ObjectGroup::kRobot;
};

struct SceneObjects {
  std::optional<BallObject> ball;
  std::vector<Capsule> capsules;
  std::vector<Box> boxes;
  std::vector<Racket> rackets;
  // Empty if usable; else the first problem ("capsules[2]: radius must be finite and > 0").
  std::string validate() const;
};

}  // namespace topspin::vision::render
