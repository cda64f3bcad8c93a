#include "topspin/estimation/logo_spin_fit.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include <Eigen/Eigenvalues>

namespace topspin::estimation {

void LogoSpinFitOptions::validate() const {
  if (min_visible < 3) throw std::invalid_argument("LogoSpinFitOptions: min_visible must be >= 3");
  if (!(std::isfinite(position_noise) && position_noise > 0 && position_noise < 1))
    throw std::invalid_argument("LogoSpinFitOptions: position_noise must be in (0, 1) rad");
  if (!(std::isfinite(confidence_scale) && confidence_scale > 0))
    throw std::invalid_argument("LogoSpinFitOptions: confidence_scale must be > 0");
  if (!(std::isfinite(max_rate) && max_rate > 0)) throw std::invalid_argument("LogoSpinFitOptions: max_rate must be > 0");
  if (!(aliasing_fraction > 0 && aliasing_fraction <= 1))
    throw std::invalid_argument("LogoSpinFitOptions: aliasing_fraction must be in (0, 1]");
}

std::string_view to_string(LogoSpinStatus status) {
  switch (status) {
    case LogoSpinStatus::kEstimate: return "estimate";
    case LogoSpinStatus::kTooFewVisible: return "too_few_visible";
    case LogoSpinStatus::kAliased: return "aliased";
    case LogoSpinStatus::kTooFast: return "too_fast";
    case LogoSpinStatus::kBadInput: return "bad_input";
  }
  return "unknown";
}

namespace {

constexpr double kPi = std::numbers::pi;

double wrap(double a) {
  a = std::fmod(a + kPi, 2 * kPi);
  if (a <= 0) a += 2 * kPi;
  return a - kPi;  // (-pi, pi]
}

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
  double m = v[v.size() / 2];
  if (v.size() % 2 == 0) {
    m = (m + *std::max_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2))) / 2;
  }
  return m;
}

int points_visible(std::span<const LogoPoint> points) {
  int n = 0;
  for (const auto& q : points) n += q.visible;
  return n;
}

LogoSpinEstimate fit_visible(const std::vector<double>& t, const std::vector<Eigen::Vector3d>& p, double period,
                             const LogoSpinFitOptions& options, LogoSpinEstimate out, std::vector<double>* residual);

}  // namespace

LogoSpinEstimate fit_logo_spin(std::span<const LogoPoint> points, const LogoSpinFitOptions& options) {
  LogoSpinEstimate out;
  out.frames = static_cast<int>(points.size());
  auto fail = [&](LogoSpinStatus s, std::string why) {
    out.status = s;
    out.reason = std::move(why);
    out.spin.setZero();
    out.covariance.setZero();
    out.confidence = 0;
    return out;
  };
  // Input: times increase, visible directions are (near) unit vectors.
  std::vector<double> t;
  std::vector<Eigen::Vector3d> p;
  std::vector<double> frame_dt;
  for (std::size_t i = 0; i < points.size(); ++i) {
    const LogoPoint& q = points[i];
    if (!std::isfinite(q.t) || (i > 0 && !(q.t > points[i - 1].t)))
      return fail(LogoSpinStatus::kBadInput, "frame times must be finite and increasing");
    if (i > 0) frame_dt.push_back(q.t - points[i - 1].t);
    if (!q.visible) continue;
    const double norm = q.direction.norm();
    if (!q.direction.allFinite() || norm < 0.9 || norm > 1.1)
      return fail(LogoSpinStatus::kBadInput, "a visible logo direction is not a unit vector");
    t.push_back(q.t);
    p.push_back(q.direction / norm);
  }
  const int n = static_cast<int>(p.size());
  out.visible = n;
  if (n < options.min_visible)
    return fail(LogoSpinStatus::kTooFewVisible, "logo visible in " + std::to_string(n) + " of " +
                                                     std::to_string(points.size()) + " frames (need " +
                                                     std::to_string(options.min_visible) + ")");
  // Aliasing: the logo in every second frame only.
  if (points.size() >= 6) {
    int changes = 0;
    for (std::size_t i = 1; i < points.size(); ++i) changes += points[i].visible != points[i - 1].visible;
    if (changes >= options.aliasing_fraction * static_cast<double>(points.size() - 1))
      return fail(LogoSpinStatus::kAliased, "logo visible in every second frame only (" + std::to_string(changes) +
                                                " visibility changes in " + std::to_string(points.size()) +
                                                " frames): above the camera's Nyquist limit");
  }
  const double period = frame_dt.empty() ? 0 : median(frame_dt);
  // A fit on every visible position, then again without the gross outliers (a crop over the
  // net's white tape, a logo method's mistake): a position farther from the fitted circle at its
  // time than three robust standard deviations (and than three position_noise) is left out.
  std::vector<double> residual;
  LogoSpinEstimate fit = fit_visible(t, p, period, options, out, &residual);
  for (int round = 0; round < 2 && fit.has_estimate(); ++round) {
    std::vector<double> sorted = residual;
    const double scale = 1.4826 * median(sorted);
    const double limit = std::max(3.0 * scale, 3.0 * options.position_noise);
    std::vector<double> t_in;
    std::vector<Eigen::Vector3d> p_in;
    for (std::size_t k = 0; k < residual.size(); ++k) {
      if (residual[k] <= limit) {
        t_in.push_back(t[k]);
        p_in.push_back(p[k]);
      }
    }
    if (t_in.size() == t.size() || static_cast<int>(t_in.size()) < options.min_visible) break;
    LogoSpinEstimate refit = fit_visible(t_in, p_in, period, options, out, &residual);
    refit.outliers = static_cast<int>(points_visible(points) - t_in.size());
    t = std::move(t_in);
    p = std::move(p_in);
    fit = refit;
  }
  return fit;
}

namespace {

LogoSpinEstimate fit_visible(const std::vector<double>& t, const std::vector<Eigen::Vector3d>& p, double period,
                             const LogoSpinFitOptions& options, LogoSpinEstimate out, std::vector<double>* residual) {
  const int n = static_cast<int>(p.size());
  auto fail = [&](LogoSpinStatus s, std::string why) {
    out.status = s;
    out.reason = std::move(why);
    out.spin.setZero();
    out.covariance.setZero();
    out.confidence = 0;
    return out;
  };

  // 1. Plane through the positions.
  Eigen::Vector3d m = Eigen::Vector3d::Zero();
  for (const auto& x : p) m += x;
  m /= n;
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  for (const auto& x : p) scatter += (x - m) * (x - m).transpose();
  scatter /= n;
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(scatter);
  Eigen::Vector3d axis = eig.eigenvectors().col(0);
  const Eigen::Vector3d lambda = eig.eigenvalues().cwiseMax(0.0);
  if (axis.dot(m) < 0) axis = -axis;  // start on the logo's side: the circle's centre is d * axis, d > 0
  Eigen::Vector3d u = eig.eigenvectors().col(2);
  Eigen::Vector3d w = axis.cross(u);

  // 2. Angles about the axis and their changes between consecutive visible frames.
  std::vector<double> theta(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d q = p[static_cast<std::size_t>(i)] - axis.dot(p[static_cast<std::size_t>(i)]) * axis;
    theta[static_cast<std::size_t>(i)] = std::atan2(w.dot(q), u.dot(q));
  }
  std::vector<double> delta(static_cast<std::size_t>(n - 1)), dt(static_cast<std::size_t>(n - 1));
  std::vector<long> gap(static_cast<std::size_t>(n - 1));
  for (int j = 0; j + 1 < n; ++j) {
    const auto k = static_cast<std::size_t>(j);
    delta[k] = wrap(theta[k + 1] - theta[k]);
    dt[k] = t[k + 1] - t[k];
    gap[k] = period > 0 ? std::lround(dt[k] / period) : 1;
  }
  // The sense of rotation: most changes are positive about +axis.
  std::vector<double> near;
  for (std::size_t k = 0; k < delta.size(); ++k)
    if (gap[k] <= 1) near.push_back(delta[k]);
  if (median(near.empty() ? delta : near) < 0) {
    axis = -axis;
    w = -w;
    for (double& d : delta) d = -d;
  }
  if (!near.empty()) {
    std::vector<double> abs_near;
    for (std::size_t k = 0; k < delta.size(); ++k)
      if (gap[k] <= 1) abs_near.push_back(std::abs(delta[k]));
    if (median(abs_near) > 0.75 * kPi)
      return fail(LogoSpinStatus::kAliased, "the logo turns by about half a turn per frame: above the camera's "
                                            "Nyquist limit, the sense of rotation is ambiguous");
  }
  // 3. Through hidden frames: unwrap to the rate of the consecutive frames, or the paper's rule.
  std::vector<double> rates;
  for (std::size_t k = 0; k < delta.size(); ++k)
    if (gap[k] <= 1 && dt[k] > 0) rates.push_back(delta[k] / dt[k]);
  const bool have_rate = !rates.empty();
  const double rate0 = have_rate ? median(rates) : 0;
  std::vector<double> angle(static_cast<std::size_t>(n), 0.0);
  for (std::size_t k = 0; k < delta.size(); ++k) {
    double d = delta[k];
    if (have_rate) {
      d += 2 * kPi * std::round((rate0 * dt[k] - d) / (2 * kPi));
    } else if (gap[k] >= 3 && d < 0) {
      d += 2 * kPi;
    }
    angle[k + 1] = angle[k] + d;
  }
  // 4. The rate: slope of the accumulated angle over time.
  double tm = 0, am = 0;
  for (int i = 0; i < n; ++i) {
    tm += t[static_cast<std::size_t>(i)];
    am += angle[static_cast<std::size_t>(i)];
  }
  tm /= n;
  am /= n;
  double stt = 0, sta = 0;
  for (int i = 0; i < n; ++i) {
    const auto k = static_cast<std::size_t>(i);
    stt += (t[k] - tm) * (t[k] - tm);
    sta += (t[k] - tm) * (angle[k] - am);
  }
  if (!(stt > 0)) return fail(LogoSpinStatus::kBadInput, "the visible frames span no time");
  const double rate = sta / stt;
  double ss = 0, plane_ss = 0;
  const double d_plane = axis.dot(m);
  const double circle_radius = std::sqrt(std::max(0.0, 1.0 - d_plane * d_plane));
  residual->assign(static_cast<std::size_t>(n), 0.0);
  for (int i = 0; i < n; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const double r = angle[k] - (am + rate * (t[k] - tm));
    ss += r * r;
    const double e = axis.dot(p[k]) - d_plane;
    plane_ss += e * e;
    // Distance on the sphere to where the fitted circle puts the logo at t_k (off the plane, and
    // along the circle by the angle residual).
    (*residual)[k] = std::hypot(e, r * circle_radius);
  }
  out.rate = rate;
  out.axis = axis;
  out.rate_rms = std::sqrt(ss / n);
  out.plane_rms = std::sqrt(plane_ss / n);
  if (!std::isfinite(rate)) return fail(LogoSpinStatus::kBadInput, "non-finite rate");
  if (std::abs(rate) > options.max_rate)
    return fail(LogoSpinStatus::kTooFast, "fitted rate " + std::to_string(std::abs(rate)) + " rad/s above max_rate");

  // Uncertainty.
  const double sigma_p2 = options.position_noise * options.position_noise;
  const double sigma_theta = options.position_noise / std::max(circle_radius, 0.05);
  const double dof = std::max(1, n - 2);
  const double angle_var = std::max(ss / dof, sigma_theta * sigma_theta);
  const double rate_var = angle_var / stt;
  const double plane_var = std::max(lambda(0) * n / std::max(1, n - 3), sigma_p2);
  Eigen::Matrix3d cov = rate_var * axis * axis.transpose();
  for (int k = 1; k < 3; ++k) {
    const Eigen::Vector3d e = eig.eigenvectors().col(k);
    const double tilt_var = plane_var / (n * std::max(lambda(k), 1e-12));
    cov += rate * rate * std::min(tilt_var, 4.0) * e * e.transpose();
  }
  out.status = LogoSpinStatus::kEstimate;
  out.spin = rate * axis;
  out.covariance = cov;
  out.confidence = std::exp(-std::sqrt(std::max(0.0, cov.trace())) / options.confidence_scale);
  return out;
}

}  // namespace

LogoPassTracker::LogoPassTracker(LogoSpinFitOptions options, double pass_gap)
    : options_(options), pass_gap_(pass_gap) {
  options_.validate();
  if (!(std::isfinite(pass_gap_) && pass_gap_ > 0)) throw std::invalid_argument("LogoPassTracker: pass_gap must be > 0");
}

const LogoSpinEstimate& LogoPassTracker::add(const LogoPoint& point) {
  if (!std::isfinite(point.t) || (!pass_.empty() && !(point.t > pass_.back().t))) {
    static const LogoSpinEstimate refused = [] {
      LogoSpinEstimate e;
      e.status = LogoSpinStatus::kBadInput;
      e.reason = "logo point not later than the previous one";
      return e;
    }();
    return refused;
  }
  if (pass_.empty() || split_ || point.t - pass_.back().t > pass_gap_) {
    pass_.clear();
    split_ = false;
    ++passes_;
  }
  pass_.push_back(point);
  current_ = fit_logo_spin(pass_, options_);
  return current_;
}

std::optional<double> LogoPassTracker::pass_start() const {
  if (pass_.empty()) return std::nullopt;
  return pass_.front().t;
}

std::optional<double> LogoPassTracker::pass_end() const {
  if (pass_.empty()) return std::nullopt;
  return pass_.back().t;
}

}  // namespace topspin::estimation
