#include "topspin/eval/flight_truth.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include <Eigen/Cholesky>

namespace topspin::eval {

MeasuredBounce measure_bounce(std::span<const TrackSample> track, const BounceMeasureOptions& o) {
  MeasuredBounce mb;
  const std::size_t n = track.size();
  if (n < static_cast<std::size_t>(o.min_pre + o.min_post)) return mb;
  std::size_t k = 0;
  for (std::size_t i = 1; i < n; ++i)
    if (track[i].position.z() < track[k].position.z()) k = i;
  double tc = track[k].t;
  for (int pass = 0; pass < 4; ++pass) {
    std::vector<const TrackSample*> pre, post;
    for (const auto& s : track) (s.t < tc ? pre : post).push_back(&s);
    if (static_cast<int>(pre.size()) < o.min_pre || static_cast<int>(post.size()) < o.min_post) return MeasuredBounce{};
    if (static_cast<int>(pre.size()) > o.pre_window) pre.erase(pre.begin(), pre.end() - o.pre_window);
    if (static_cast<int>(post.size()) > o.post_window) post.resize(static_cast<std::size_t>(o.post_window));
    // Before: quadratic per axis in u = t - tc.
    Eigen::Matrix3d ata = Eigen::Matrix3d::Zero(), atb = Eigen::Matrix3d::Zero();
    for (const auto* s : pre) {
      const double u = s->t - tc;
      const Eigen::Vector3d row(1, u, u * u);
      ata += row * row.transpose();
      atb += row * s->position.transpose();
    }
    const Eigen::LDLT<Eigen::Matrix3d> pre_solver(ata);
    if (pre_solver.info() != Eigen::Success || !(pre_solver.rcond() > 1e-14)) return MeasuredBounce{};
    const Eigen::Matrix3d c = pre_solver.solve(atb);  // rows c0, c1, c2; columns x, y, z
    const double curv_z = c(2, 2);
    // After: x, y linear; z = d0 + d1 u + curv_z u^2.
    Eigen::Matrix2d btb = Eigen::Matrix2d::Zero();
    Eigen::Matrix<double, 2, 3> btc = Eigen::Matrix<double, 2, 3>::Zero();
    for (const auto* s : post) {
      const double u = s->t - tc;
      const Eigen::Vector2d row(1, u);
      Eigen::Vector3d y = s->position;
      y.z() -= curv_z * u * u;
      btb += row * row.transpose();
      btc += row * y.transpose();
    }
    const Eigen::LDLT<Eigen::Matrix2d> post_solver(btb);
    if (post_solver.info() != Eigen::Success || !(post_solver.rcond() > 1e-14)) return MeasuredBounce{};
    const Eigen::Matrix<double, 2, 3> d = post_solver.solve(btc);
    // z curves meet where c0 + c1 u = d0 + d1 u (same curvature).
    const double du = (d(0, 2) - c(0, 2)) / (c(1, 2) - d(1, 2));
    if (!std::isfinite(du) || std::abs(du) > 0.05) return MeasuredBounce{};
    tc += du;
    const double u = du;
    mb.t = tc;
    for (int a = 0; a < 3; ++a) {
      mb.point(a) = c(0, a) + c(1, a) * u + c(2, a) * u * u;
      mb.v_before(a) = c(1, a) + 2 * c(2, a) * u;
    }
    mb.v_after = Eigen::Vector3d(d(1, 0), d(1, 1), d(1, 2) + 2 * curv_z * u);
  }
  mb.first_post_index = 0;
  while (mb.first_post_index < n && track[mb.first_post_index].t < mb.t) ++mb.first_post_index;
  const bool over_table = mb.point.x() >= -o.table_margin && mb.point.x() <= o.table.length + o.table_margin &&
                          std::abs(mb.point.y()) <= o.table.half_width() + o.table_margin;
  const double height = mb.point.z() - o.table.surface_z;
  mb.valid = mb.point.allFinite() && mb.v_before.z() < 0 && mb.v_after.z() > 0 && over_table &&
             height < o.max_height && height > -o.max_height;
  return mb;
}

std::optional<double> crossing_time(std::span<const TrackSample> track, double x, std::size_t from) {
  for (std::size_t i = std::max<std::size_t>(from, 1); i < track.size(); ++i) {
    const double x0 = track[i - 1].position.x(), x1 = track[i].position.x();
    if (i - 1 >= from && x0 > x && x1 <= x) {
      const double s = (x0 - x) / (x0 - x1);
      return track[i - 1].t + s * (track[i].t - track[i - 1].t);
    }
  }
  return std::nullopt;
}

std::optional<TrackSample> plane_crossing(std::span<const TrackSample> track, double plane_x, std::size_t from) {
  for (std::size_t i = std::max<std::size_t>(from, 1); i < track.size(); ++i) {
    const auto& a = track[i - 1];
    const auto& b = track[i];
    if (i - 1 < from) continue;
    if (a.position.x() > plane_x && b.position.x() <= plane_x) {
      const double s = (a.position.x() - plane_x) / (a.position.x() - b.position.x());
      TrackSample c;
      c.t = a.t + s * (b.t - a.t);
      c.position = a.position + s * (b.position - a.position);
      return c;
    }
  }
  return std::nullopt;
}

}  // namespace topspin::eval
