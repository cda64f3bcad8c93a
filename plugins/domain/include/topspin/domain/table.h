// Table tennis table, net and hitting plane in the dissertation's table frame.
//
// Frame (used everywhere inside topspin, SI units):
//   x along the long side: 0 at the robot's end, 2.74 m at the opponent's end;
//   y across the table: 0 on the centre line, +-0.7625 m at the side lines;
//   z up: 0 on the playing surface (a frame whose origin lies elsewhere, e.g. at the ball's centre at
//   contact, sets surface_z: the surface is then the plane z = surface_z).
// Sources: ITTF Handbook 2.1 (table 2.74 x 1.525 m, net 15.25 cm high, net posts 15.25 cm
// outside the side lines); the hitting plane x = 0.1 m is dissertation section 3.2.
#pragma once

#include <string>

#include <Eigen/Core>

namespace topspin::domain {

struct TableGeometry {
  double length = 2.74;            // m, along x
  double width = 1.525;            // m, along y
  double net_x = 1.37;             // m, net plane position along x
  double net_height = 0.1525;      // m, above the playing surface
  double net_overhang = 0.1525;    // m, net extends this far beyond each side line
  double surface_height = 0.76;    // m, playing surface above the floor (ITTF)
  double surface_z = 0.0;          // m, the playing surface's z in the frame the positions use

  // A table without a net: net_height 0 (a launcher lab's table, a training board).
  bool has_net() const { return net_height > 0; }
  // Empty when the geometry is usable, else what is wrong (names the fields).
  std::string validate() const;

  double half_width() const { return width / 2; }
  // True if (x, y) lies on the playing surface (edges included).
  bool on_table(double x, double y) const {
    return x >= 0 && x <= length && y >= -half_width() && y <= half_width();
  }
  // True if (x, y) lies on the opponent's half (beyond the net, on the table).
  bool on_opponent_half(double x, double y) const { return on_table(x, y) && x > net_x; }
  // True if (x, y) lies on the robot's half.
  bool on_robot_half(double x, double y) const { return on_table(x, y) && x < net_x; }
  // True if the segment from a to b crosses the net's plane below its top edge, within its width.
  bool segment_hits_net(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double ball_radius) const;
};

// The default hitting plane: the robot hits the ball when it crosses x = 0.1 m.
inline constexpr double kDefaultHittingPlaneX = 0.1;

}  // namespace topspin::domain
