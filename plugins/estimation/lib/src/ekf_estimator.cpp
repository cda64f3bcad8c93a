#include "topspin/estimation/ekf_estimator.h"

#include <cmath>
#include <limits>
#include <stdexcept>

#include <Eigen/Cholesky>
#include <Eigen/LU>

namespace topspin::estimation {
namespace {

using Vec6 = Eigen::Matrix<double, 6, 1>;
using Mat6 = Eigen::Matrix<double, 6, 6>;

void require(bool ok, const char* what) {
  if (!ok) throw std::invalid_argument(std::string("EkfOptions: ") + what);
}

}  // namespace

EkfEstimator::EkfEstimator(const domain::BallFlightModel& model, const EkfOptions& options)
    : model_(model), options_(options) {
  const auto& o = options_;
  require(std::isfinite(o.measurement_stddev) && o.measurement_stddev > 0,
          "measurement_stddev must be finite and > 0");
  require(std::isfinite(o.process_noise) && o.process_noise >= 0, "process_noise must be >= 0");
  require(std::isfinite(o.initial_position_stddev) && o.initial_position_stddev > 0,
          "initial_position_stddev must be > 0");
  require(std::isfinite(o.initial_velocity_stddev) && o.initial_velocity_stddev > 0,
          "initial_velocity_stddev must be > 0");
  require(o.init_observations >= 2, "init_observations must be >= 2");
  require(o.init_observations <= 16, "init_observations must be <= 16");
  require(std::isfinite(o.init_outlier_threshold) && o.init_outlier_threshold >= 0,
          "init_outlier_threshold must be >= 0");
  require(o.min_observations >= o.init_observations, "min_observations must be >= init_observations");
  require(std::isfinite(o.max_step) && o.max_step > 0, "max_step must be > 0");
}

void EkfEstimator::on_reset() {
  initialised_ = false;
  init_buffer_.clear();
  x_.setZero();
  p_.setZero();
  t_ = 0;
  used_ = 0;
}

Vec6 EkfEstimator::propagate(const Vec6& x0, double dt, Mat6* jacobian) const {
  const Eigen::Vector3d& w = spin();
  const int n = std::max(1, static_cast<int>(std::ceil(std::abs(dt) / options_.max_step - 1e-9)));
  const double h = dt / n;
  Vec6 x = x0;
  Mat6 a_total = Mat6::Identity();
  auto f = [&](const Vec6& s) {
    Vec6 d;
    d.head<3>() = s.tail<3>();
    d.tail<3>() = model_.acceleration(s.tail<3>(), w);
    return d;
  };
  auto df = [&](const Vec6& s) {
    Mat6 m = Mat6::Zero();
    m.block<3, 3>(0, 3).setIdentity();
    m.block<3, 3>(3, 3) = model_.acceleration_jacobian(s.tail<3>(), w);
    return m;
  };
  for (int i = 0; i < n; ++i) {
    Mat6 a_step;
    if (options_.integrator == domain::Integrator::kEuler) {
      if (jacobian) a_step = Mat6::Identity() + h * df(x);
      x = x + h * f(x);
    } else {
      const Vec6 k1 = f(x);
      const Vec6 x2 = x + 0.5 * h * k1;
      const Vec6 k2 = f(x2);
      const Vec6 x3 = x + 0.5 * h * k2;
      const Vec6 k3 = f(x3);
      const Vec6 x4 = x + h * k3;
      const Vec6 k4 = f(x4);
      if (jacobian) {
        const Mat6 d1 = df(x);
        const Mat6 d2 = df(x2) * (Mat6::Identity() + 0.5 * h * d1);
        const Mat6 d3 = df(x3) * (Mat6::Identity() + 0.5 * h * d2);
        const Mat6 d4 = df(x4) * (Mat6::Identity() + h * d3);
        a_step = Mat6::Identity() + (h / 6.0) * (d1 + 2.0 * d2 + 2.0 * d3 + d4);
      }
      x = x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    }
    if (jacobian) a_total = a_step * a_total;
  }
  if (jacobian) *jacobian = a_total;
  return x;
}

namespace {

// Largest leave-one-out distance of the gravity line through pts (r_i / (1 - h_ii)).
double max_leave_one_out(const std::vector<Observation>& pts, double g) {
  const std::size_t n = pts.size();
  if (n < 3) return 0.0;
  const double t0 = pts.back().t;
  double tm = 0;
  for (const auto& o : pts) tm += o.t;
  tm /= static_cast<double>(n);
  double stt = 0;
  Eigen::Vector3d sq = Eigen::Vector3d::Zero(), sqt = Eigen::Vector3d::Zero();
  auto comp = [&](const Observation& o) {
    Eigen::Vector3d q = o.position;
    q.z() += 0.5 * g * (o.t - t0) * (o.t - t0);
    return q;
  };
  for (const auto& o : pts) {
    const double d = o.t - tm;
    stt += d * d;
    sq += comp(o);
    sqt += comp(o) * d;
  }
  if (!(stt > 1e-12)) return std::numeric_limits<double>::infinity();
  const Eigen::Vector3d a = sq / static_cast<double>(n), b = sqt / stt;
  double worst = 0;
  for (const auto& o : pts) {
    const double d = o.t - tm;
    const double h = 1.0 / static_cast<double>(n) + d * d / stt;
    const double r = (comp(o) - (a + b * d)).norm();
    worst = std::max(worst, r / std::max(1e-9, 1.0 - h));
  }
  return worst;
}

}  // namespace

bool EkfEstimator::choose_consistent_init() {
  const double g = model_.gravity(), tol = options_.init_outlier_threshold;
  const std::size_t want = static_cast<std::size_t>(options_.init_observations);
  if (init_buffer_.size() == want) return max_leave_one_out(init_buffer_, g) <= tol;
  // One or two more than wanted: the consistent subset of `want` newest-first candidates with
  // the smallest leave-one-out error (dropping the odd observations).
  const std::size_t n = init_buffer_.size();
  double best = std::numeric_limits<double>::infinity();
  std::vector<Observation> best_set;
  for (std::size_t mask = 0; mask < (std::size_t{1} << n); ++mask) {
    if (static_cast<std::size_t>(__builtin_popcountll(mask)) != want) continue;
    if (!(mask & (std::size_t{1} << (n - 1)))) continue;  // keep the newest: the state is at its time
    std::vector<Observation> set;
    for (std::size_t i = 0; i < n; ++i)
      if (mask & (std::size_t{1} << i)) set.push_back(init_buffer_[i]);
    const double e = max_leave_one_out(set, g);
    if (e <= tol && e < best) {
      best = e;
      best_set = std::move(set);
    }
  }
  if (!best_set.empty()) {
    init_buffer_ = std::move(best_set);
    return true;
  }
  if (n >= want + 2) init_buffer_.erase(init_buffer_.begin());  // give up on the oldest
  return false;
}

StateEstimate EkfEstimator::accept(const Observation& obs) {
  StateEstimate out;
  if (!initialised_) {
    init_buffer_.push_back(obs);
    if (static_cast<int>(init_buffer_.size()) < options_.init_observations) {
      out.observations_used = static_cast<int>(init_buffer_.size());
      return out;
    }
    if (options_.init_outlier_threshold > 0 && options_.init_observations >= 3 &&
        !choose_consistent_init()) {
      out.observations_used = static_cast<int>(init_buffer_.size());
      return out;
    }
    // Least-squares line through the buffered positions with gravity removed:
    // p_i + 0.5 g tau_i^2 e_z = p + v tau_i, tau_i = t_i - t_last.
    const double t_last = init_buffer_.back().t;
    Eigen::Matrix2d ata = Eigen::Matrix2d::Zero();
    Eigen::Matrix<double, 2, 3> atb = Eigen::Matrix<double, 2, 3>::Zero();
    for (const auto& o : init_buffer_) {
      const double tau = o.t - t_last;
      Eigen::Vector3d y = o.position;
      y.z() += 0.5 * model_.gravity() * tau * tau;
      const Eigen::Vector2d row(1.0, tau);
      ata += row * row.transpose();
      atb += row * y.transpose();
    }
    const Eigen::Matrix<double, 2, 3> c = ata.ldlt().solve(atb);
    x_.head<3>() = c.row(0).transpose();
    x_.tail<3>() = c.row(1).transpose();
    p_.setZero();
    p_.diagonal().head<3>().setConstant(options_.initial_position_stddev * options_.initial_position_stddev);
    p_.diagonal().tail<3>().setConstant(options_.initial_velocity_stddev * options_.initial_velocity_stddev);
    t_ = t_last;
    used_ = static_cast<int>(init_buffer_.size());
    init_buffer_.clear();
    initialised_ = true;
  } else {
    const double dt = obs.t - t_;
    Mat6 a;
    x_ = propagate(x_, dt, &a);
    const double q = options_.process_noise;
    Mat6 qm = Mat6::Zero();
    const Eigen::Matrix3d i3 = Eigen::Matrix3d::Identity();
    qm.block<3, 3>(0, 0) = (q * dt * dt * dt / 3.0) * i3;
    qm.block<3, 3>(0, 3) = (q * dt * dt / 2.0) * i3;
    qm.block<3, 3>(3, 0) = (q * dt * dt / 2.0) * i3;
    qm.block<3, 3>(3, 3) = (q * dt) * i3;
    p_ = a * p_ * a.transpose() + qm;
    // Update with H = [I3 0].
    const double r2 = options_.measurement_stddev * options_.measurement_stddev;
    const Eigen::Matrix3d s = p_.block<3, 3>(0, 0) + r2 * i3;
    const Eigen::Matrix<double, 6, 3> pht = p_.block<6, 3>(0, 0);
    const Eigen::Matrix<double, 6, 3> k = pht * s.inverse();
    x_ += k * (obs.position - x_.head<3>());
    Mat6 ikh = Mat6::Identity();
    ikh.block<6, 3>(0, 0) -= k;
    p_ = ikh * p_ * ikh.transpose() + r2 * k * k.transpose();
    p_ = 0.5 * (p_ + p_.transpose());
    t_ = obs.t;
    ++used_;
  }
  out.observations_used = used_;
  if (used_ >= options_.min_observations) {
    out.status = EstimateStatus::kEstimate;
    out.state.t = t_;
    out.state.position = x_.head<3>();
    out.state.velocity = x_.tail<3>();
  }
  return out;
}

}  // namespace topspin::estimation
