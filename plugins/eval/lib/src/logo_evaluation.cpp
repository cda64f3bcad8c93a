#include "topspin/eval/logo_evaluation.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "topspin/domain/ball_logo.h"

namespace topspin::eval {

void LogoEvaluation::add_truth(double t, const Eigen::Quaterniond& q, const Eigen::Vector3d& w) {
  if (!std::isfinite(t) || !q.coeffs().allFinite() || !w.allFinite() || q.norm() < 0.5) return;
  if (!truth_.empty() && t < truth_.back().t) return;
  truth_.push_back({t, q.normalized(), w});
  // The cameras see a ball a few milliseconds after the world has moved it: a second is plenty.
  while (truth_.size() > 2 && truth_.front().t < t - 1.0) truth_.pop_front();
}

std::optional<Eigen::Quaterniond> LogoEvaluation::truth_at(double t) const {
  auto it = std::upper_bound(truth_.begin(), truth_.end(), t, [](double v, const Sample& s) { return v < s.t; });
  if (it == truth_.begin()) return std::nullopt;
  const Sample& a = *std::prev(it);
  if (t - a.t > max_truth_gap) return std::nullopt;
  return domain::rotate_by_spin(a.q, a.w, t - a.t);
}

void LogoEvaluation::add(const std::string& source, const LogoRecord& r) {
  LogoSourceStats& s = stats_[source];
  ++s.records;
  if (!r.scorable) {
    ++s.not_scorable;
    return;
  }
  const auto q = truth_at(r.stamp);
  if (!q || !r.table_from_view) {
    ++s.unscored;
    return;
  }
  const Eigen::Quaterniond view_from_ball = (r.table_from_view->conjugate() * *q).normalized();
  const Eigen::Vector3d logo = view_from_ball * Eigen::Vector3d::UnitZ();
  const bool truth_visible = logo.z() < 0;
  ++s.scored;
  s.truth_visible += truth_visible;
  s.found += r.visible;
  s.visibility_correct += truth_visible == r.visible;
  if (!(truth_visible && r.visible) || !r.logo_view.allFinite() || r.logo_view.norm() < 0.5) return;
  ++s.both_visible;
  constexpr double kDeg = 180.0 / std::numbers::pi;
  s.vector_angle_deg.values.push_back(kDeg * domain::vector_angle(r.logo_view, logo));
  if (r.view_from_ball && r.view_from_ball->coeffs().allFinite() && r.view_from_ball->norm() > 0.5)
    s.geodesic_deg.values.push_back(kDeg * domain::geodesic_distance(*r.view_from_ball, view_from_ball));
}

}  // namespace topspin::eval
