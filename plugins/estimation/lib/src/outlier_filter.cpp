#include "topspin/estimation/outlier_filter.h"

#include <algorithm>
#include <cmath>
#include <optional>
#include <stdexcept>

#include "topspin/estimation/trajectory_polynomial.h"

namespace topspin::estimation {
namespace {

constexpr std::size_t kMaxRejectedKept = 1000;

// A straight line in gravity-compensated positions: p(t) = a + b (t - tm) - g/2 (t - t0)^2 ez.
struct BallisticLine {
  Eigen::Vector3d a = Eigen::Vector3d::Zero(), b = Eigen::Vector3d::Zero();
  double tm = 0, t0 = 0, g = 0;
  double stt = 0;  // sum of (t - tm)^2 over the fitted points
  int n = 0;       // fitted points
  // Leverage of a fitted point at time t (diagonal of the hat matrix; the same on every axis).
  double leverage(double t) const { return 1.0 / n + (t - tm) * (t - tm) / stt; }
  Eigen::Vector3d position(double t) const {
    Eigen::Vector3d p = a + b * (t - tm);
    p.z() -= 0.5 * g * (t - t0) * (t - t0);
    return p;
  }
};

Eigen::Vector3d compensated(const Observation& o, double t0, double g) {
  Eigen::Vector3d q = o.position;
  q.z() += 0.5 * g * (o.t - t0) * (o.t - t0);
  return q;
}

// Least-squares ballistic line through the flagged observations; nullopt if fewer than 2 or
// their times do not spread.
std::optional<BallisticLine> fit_line(const std::vector<Observation>& pts, const std::vector<char>& use, double t0,
                                      double g) {
  BallisticLine line;
  line.t0 = t0;
  line.g = g;
  int n = 0;
  double st = 0;
  for (std::size_t i = 0; i < pts.size(); ++i)
    if (use[i]) {
      st += pts[i].t;
      ++n;
    }
  if (n < 2) return std::nullopt;
  line.tm = st / n;
  Eigen::Vector3d sq = Eigen::Vector3d::Zero(), sqt = Eigen::Vector3d::Zero();
  double stt = 0;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    if (!use[i]) continue;
    const double dt = pts[i].t - line.tm;
    const Eigen::Vector3d q = compensated(pts[i], t0, g);
    sq += q;
    sqt += q * dt;
    stt += dt * dt;
  }
  if (!(stt > 1e-12)) return std::nullopt;
  line.a = sq / n;
  line.b = sqt / stt;
  line.stt = stt;
  line.n = n;
  return line;
}

}  // namespace

OutlierFilter::OutlierFilter(const OutlierFilterOptions& options) : options_(options) {
  const auto& o = options_;
  if (o.degree < 1 || o.degree > TrajectoryPolynomial::kMaxDegree)
    throw std::invalid_argument("OutlierFilterOptions: degree must be 1..3");
  if (o.queue_size < o.degree + 1)
    throw std::invalid_argument("OutlierFilterOptions: queue_size must be >= degree + 1");
  if (o.startup_count < o.queue_size + 1)
    throw std::invalid_argument("OutlierFilterOptions: startup_count must be >= queue_size + 1");
  if (!(std::isfinite(o.threshold) && o.threshold > 0))
    throw std::invalid_argument("OutlierFilterOptions: threshold must be > 0");
  if (o.confirm_count < 2) throw std::invalid_argument("OutlierFilterOptions: confirm_count must be >= 2");
  if (o.confirm_window < o.confirm_count)
    throw std::invalid_argument("OutlierFilterOptions: confirm_window must be >= confirm_count");
  if (o.old_confirm_count < 1) throw std::invalid_argument("OutlierFilterOptions: old_confirm_count must be >= 1");
  if (!(std::isfinite(o.confirm_threshold) && o.confirm_threshold > 0))
    throw std::invalid_argument("OutlierFilterOptions: confirm_threshold must be > 0");
  if (!(std::isfinite(o.max_speed) && o.max_speed > 0))
    throw std::invalid_argument("OutlierFilterOptions: max_speed must be > 0");
  if (!(std::isfinite(o.gravity) && o.gravity >= 0))
    throw std::invalid_argument("OutlierFilterOptions: gravity must be >= 0");
  if (!(std::isfinite(o.max_gap) && o.max_gap > 0))
    throw std::invalid_argument("OutlierFilterOptions: max_gap must be > 0");
  if (!(std::isfinite(o.ball_radius) && o.ball_radius >= 0) ||
      !(std::isfinite(o.normal_restitution) && o.normal_restitution >= 0))
    throw std::invalid_argument("OutlierFilterOptions: ball_radius and normal_restitution must be >= 0");
}

void OutlierFilter::reset() {
  startup_ = true;
  startup_buffer_.clear();
  queue_.clear();
  held_.clear();
  rejected_.clear();
  rejected_total_ = 0;
  last_t_.reset();
  accepted_ = 0;
}

bool OutlierFilter::predict(const std::deque<Observation>& queue, double t,
                            Eigen::Vector3d* prediction, bool* below_table) const {
  *below_table = false;
  if (queue.empty()) return false;
  if (queue.size() == 1) {
    *prediction = queue.front().position;  // no motion model from one point
    return false;
  }
  // Fit in gravity-compensated positions; a short queue gets a straight line (see the header).
  const double t0 = queue.back().t, g = options_.gravity;
  std::vector<Observation> pts(queue.begin(), queue.end());
  for (auto& o : pts) o.position = compensated(o, t0, g);
  const int n = static_cast<int>(pts.size());
  const int degree = std::min({options_.degree, std::max(1, n - 3), n - 1});
  const auto poly = TrajectoryPolynomial::fit(pts, degree);
  if (!poly) return false;
  Eigen::Vector3d p = poly->position(t);
  p.z() -= 0.5 * g * (t - t0) * (t - t0);
  const double r = options_.ball_radius + options_.surface_z;
  if (p.z() < r) {
    // The extrapolated ball passes through the table: mirror it at the contact height.
    p.z() = r + (t > pts.back().t ? options_.normal_restitution : 1.0) * (r - p.z());
    *below_table = true;
  }
  *prediction = p;
  return true;
}

std::vector<Observation> OutlierFilter::run_startup_check() {
  std::vector<Observation> released;
  const int n = static_cast<int>(startup_buffer_.size());
  if (n == 0) return released;
  std::vector<char> keep(static_cast<std::size_t>(n), 1);
  const int q = std::min(options_.queue_size, n);
  std::deque<Observation> queue(startup_buffer_.end() - q, startup_buffer_.end());
  for (int i = n - q - 1; i >= 0; --i) {
    Eigen::Vector3d pred;
    bool reflected = false;
    if (!predict(queue, startup_buffer_[i].t, &pred, &reflected)) continue;
    if (reflected && options_.startup_bounce_consensus) {
      // Observation i lies before a bounce: the mirrored prediction is too coarse to judge it
      // (the contact changes the velocity by more than the restitution), and a queue restarted
      // from one point could judge nothing. The pre-bounce piece 0..i is decided by the
      // consensus search instead (ballistic line, leave-one-out; as for a new piece).
      std::vector<Observation> piece(startup_buffer_.begin(), startup_buffer_.begin() + i + 1);
      std::vector<char> members;
      const bool found = find_consensus(piece, &members);
      for (int j = 0; j <= i; ++j) keep[static_cast<std::size_t>(j)] = found && members[static_cast<std::size_t>(j)];
      break;
    }
    if ((startup_buffer_[i].position - pred).norm() > options_.threshold) {
      keep[static_cast<std::size_t>(i)] = 0;
      continue;
    }
    if (reflected) queue.clear();  // the queue must not straddle the bounce
    queue.push_front(startup_buffer_[i]);
    if (static_cast<int>(queue.size()) > options_.queue_size) queue.pop_back();
  }
  for (int i = 0; i < n; ++i) {
    if (keep[static_cast<std::size_t>(i)]) {
      released.push_back(startup_buffer_[i]);
    } else {
      rejected_.push_back(startup_buffer_[i]);
      ++rejected_total_;
    }
  }
  while (rejected_.size() > kMaxRejectedKept) rejected_.pop_front();
  queue_.clear();
  const int start = std::max(0, static_cast<int>(released.size()) - options_.queue_size);
  queue_.assign(released.begin() + start, released.end());
  accepted_ += static_cast<int>(released.size());
  startup_buffer_.clear();
  startup_ = false;
  return released;
}

std::vector<Observation> OutlierFilter::flush() {
  std::vector<Observation> out;
  if (startup_) out = run_startup_check();
  // End of the flight: if the newest held-back observation fits the old trajectory, the ones
  // that fit it are released (the old trajectory held to the end); everything else is rejected.
  const bool old_holds = !held_.empty() && held_.back().fits_old;
  for (const auto& h : held_) {
    if (old_holds && h.fits_old) {
      out.push_back(h.obs);
      ++accepted_;
    } else {
      reject(h.obs);
    }
  }
  held_.clear();
  while (rejected_.size() > kMaxRejectedKept) rejected_.pop_front();
  startup_ = true;
  queue_.clear();
  return out;
}

std::vector<Observation> OutlierFilter::add(const Observation& obs) {
  std::vector<Observation> out;
  const InputCheck check = check_observation(obs, last_t_);
  if (!check.ok()) {
    if (check.status == InputStatus::kTimeNotIncreasing) {
      rejected_.push_back(obs);
      while (rejected_.size() > kMaxRejectedKept) rejected_.pop_front();
    }
    ++rejected_total_;
    return out;
  }
  if (last_t_ && obs.t - *last_t_ > options_.max_gap) out = flush();  // new flight
  last_t_ = obs.t;

  if (startup_) {
    startup_buffer_.push_back(obs);
    if (static_cast<int>(startup_buffer_.size()) >= options_.startup_count) {
      std::vector<Observation> r = run_startup_check();
      out.insert(out.end(), r.begin(), r.end());
    }
    return out;
  }

  forward(obs, &out);
  return out;
}

void OutlierFilter::reject(const Observation& obs) {
  rejected_.push_back(obs);
  ++rejected_total_;
  while (rejected_.size() > kMaxRejectedKept) rejected_.pop_front();
}

void OutlierFilter::accept(const Observation& obs, std::vector<Observation>* out) {
  Eigen::Vector3d pred;
  bool reflected = false;
  predict(queue_, obs.t, &pred, &reflected);
  if (reflected) queue_.clear();  // the queue must not straddle the bounce
  queue_.push_back(obs);
  while (static_cast<int>(queue_.size()) > options_.queue_size) queue_.pop_front();
  ++accepted_;
  out->push_back(obs);
}

void OutlierFilter::forward(const Observation& obs, std::vector<Observation>* out) {
  Eigen::Vector3d pred;
  bool reflected = false;
  const bool can_check = predict(queue_, obs.t, &pred, &reflected);
  const bool fits = !can_check || (obs.position - pred).norm() <= options_.threshold;
  if (held_.empty() && fits) {
    accept(obs, out);
    return;
  }
  held_.push_back({obs, fits});
  resolve_held(out);
}

void OutlierFilter::resolve_held(std::vector<Observation>* out) {
  // 1. A new piece of trajectory among the held-back observations.
  std::vector<char> members;
  if (find_new_piece(&members)) {
    std::size_t last = 0;
    for (std::size_t i = 0; i < held_.size(); ++i)
      if (members[i]) last = i;
    std::vector<Held> later(held_.begin() + static_cast<std::ptrdiff_t>(last) + 1, held_.end());
    queue_.clear();
    for (std::size_t i = 0; i <= last; ++i) {
      if (members[i]) {
        queue_.push_back(held_[i].obs);
        while (static_cast<int>(queue_.size()) > options_.queue_size) queue_.pop_front();
        ++accepted_;
        out->push_back(held_[i].obs);
      } else {
        reject(held_[i].obs);
      }
    }
    held_.clear();
    for (const auto& h : later) forward(h.obs, out);  // checked against the new piece
    return;
  }
  // 2. The old trajectory holds: the last old_confirm_count observations fit it.
  const int k = options_.old_confirm_count;
  if (static_cast<int>(held_.size()) > k) {
    bool holds = true;
    for (std::size_t i = held_.size() - static_cast<std::size_t>(k); i < held_.size(); ++i)
      holds = holds && held_[i].fits_old;
    if (holds) {
      std::vector<Held> held;
      held.swap(held_);
      for (const auto& h : held) {
        if (h.fits_old) accept(h.obs, out);
        else reject(h.obs);
      }
      return;
    }
  }
  // 3. Undecided: keep at most confirm_window observations back.
  while (static_cast<int>(held_.size()) > options_.confirm_window) {
    reject(held_.front().obs);
    held_.erase(held_.begin());
  }
}

bool OutlierFilter::find_new_piece(std::vector<char>* members) const {
  std::vector<Observation> pts;
  pts.reserve(held_.size());
  for (const auto& h : held_) pts.push_back(h.obs);
  return find_consensus(pts, members);
}

bool OutlierFilter::find_consensus(const std::vector<Observation>& pts, std::vector<char>* members) const {
  const std::size_t m = pts.size();
  if (static_cast<int>(m) < options_.confirm_count) return false;
  const double t0 = pts.back().t, g = options_.gravity;
  std::vector<Eigen::Vector3d> q(m);
  for (std::size_t i = 0; i < m; ++i) q[i] = compensated(pts[i], t0, g);
  int best_count = 0;
  double best_ss = 0;
  std::vector<char> use(m), best(m, 0);
  for (std::size_t i = 0; i + 1 < m; ++i) {
    for (std::size_t j = i + 1; j < m; ++j) {
      const double dt = pts[j].t - pts[i].t;
      if (!(dt > 0)) continue;
      const Eigen::Vector3d v = (q[j] - q[i]) / dt;
      if (v.norm() > options_.max_speed) continue;
      // Hypothesis: inliers at the forward threshold, then the refit's inliers at the tighter
      // confirm_threshold (twice: the refit of the refit).
      int count = 0;
      for (std::size_t k = 0; k < m; ++k) {
        use[k] = (q[k] - (q[i] + v * (pts[k].t - pts[i].t))).norm() <= options_.threshold;
        count += use[k];
      }
      if (count < options_.confirm_count) continue;
      double ss = 0;
      for (int pass = 0; pass < 2 && count >= options_.confirm_count; ++pass) {
        const auto line = fit_line(pts, use, t0, g);
        if (!line || line->b.norm() > options_.max_speed) {
          count = 0;
          break;
        }
        count = 0;
        ss = 0;
        for (std::size_t k = 0; k < m; ++k) {
          const double r = (pts[k].position - line->position(pts[k].t)).norm();
          use[k] = r <= options_.confirm_threshold;
          if (use[k]) {
            ++count;
            ss += r * r;
          }
        }
      }
      // Leave-one-out check: each member must be predicted within `threshold` by the line
      // through the others (r / (1 - h)). A member far in time from the others (a hand
      // detection before the ball frames) has a leverage near 1 and a tiny residual, but a
      // large leave-one-out error. The worst member is dropped until all pass.
      while (count >= options_.confirm_count) {
        const auto line = fit_line(pts, use, t0, g);
        if (!line) {
          count = 0;
          break;
        }
        std::size_t worst = m;
        double worst_loo = options_.threshold;
        ss = 0;
        for (std::size_t k = 0; k < m; ++k) {
          if (!use[k]) continue;
          const double r = (pts[k].position - line->position(pts[k].t)).norm();
          ss += r * r;
          const double loo = r / std::max(1e-9, 1.0 - line->leverage(pts[k].t));
          if (loo > worst_loo) {
            worst_loo = loo;
            worst = k;
          }
        }
        if (worst == m) break;
        use[worst] = 0;
        --count;
      }
      if (count < options_.confirm_count) continue;
      if (count > best_count || (count == best_count && ss < best_ss)) {
        best_count = count;
        best_ss = ss;
        best = use;
      }
    }
  }
  if (best_count < options_.confirm_count) return false;
  *members = best;
  return true;
}

}  // namespace topspin::estimation
