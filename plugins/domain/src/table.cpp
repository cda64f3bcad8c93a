#include "topspin/domain/table.h"

#include <algorithm>
#include <cmath>

namespace topspin::domain {

std::string TableGeometry::validate() const {
  auto finite = [](double v) { return std::isfinite(v); };
  if (!(finite(length) && length > 0)) return "table length must be > 0";
  if (!(finite(width) && width > 0)) return "table width must be > 0";
  if (!(finite(net_x) && net_x > 0 && net_x < length)) return "net_x must lie inside the table (0 < net_x < length)";
  if (!(finite(net_height) && net_height >= 0)) return "net_height must be >= 0 (0: no net)";
  if (!(finite(net_overhang) && net_overhang >= 0)) return "net_overhang must be >= 0";
  if (!finite(surface_height) || !finite(surface_z)) return "surface_height and surface_z must be finite";
  return {};
}

bool TableGeometry::segment_hits_net(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                     double ball_radius) const {
  if (!has_net()) return false;
  const double da = a.x() - net_x;
  const double db = b.x() - net_x;
  // The ball touches the net when its centre comes within one radius of the net plane.
  const double r = ball_radius;
  if ((da > r && db > r) || (da < -r && db < -r)) return false;
  // Point of the segment closest to the net plane (parameter clamped to the segment).
  double s = 0.5;
  if (std::abs(b.x() - a.x()) > 1e-12) s = std::clamp((net_x - a.x()) / (b.x() - a.x()), 0.0, 1.0);
  const Eigen::Vector3d p = a + s * (b - a);
  const bool within_width = std::abs(p.y()) <= half_width() + net_overhang + r;
  const double z = p.z() - surface_z;
  const bool below_top = z <= net_height + r && z >= -r;
  return within_width && below_top;
}

}  // namespace topspin::domain
