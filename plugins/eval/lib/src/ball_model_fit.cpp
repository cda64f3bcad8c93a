#include "topspin/eval/ball_model_fit.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <memory>

#include <ceres/ceres.h>

namespace topspin::eval {
namespace {

// Model block: k_D, k_M, table offset, then the bounce: linear (e, alpha, beta) or friction
// (e0, mu, slope).
constexpr int kModel = 6;
constexpr int kState = 9;  // position, velocity, spin at the first sample
// Residuals that would come out non-finite are replaced by this (zero derivative).
constexpr double kNonFiniteResidual = 1e6;

inline double val(double x) { return x; }
template <int N>
double val(const ceres::Jet<double, N>& x) {
  return x.a;
}

template <class T>
using V3 = Eigen::Matrix<T, 3, 1>;

template <class T>
struct Ball {
  V3<T> p, v, w;
};

// Fixed part of the model (not fitted).
struct ModelConst {
  double gravity = 9.81, radius = 0.02;
  bool friction = false;
  double vy_to_wx = -26, vx_to_wy = 25;
  Eigen::Vector3d spin_keep{0.53, 0.6, 0.9};
  double inertia_factor = 2.0 / 3.0;
};

ModelConst const_of(const BallModel& m) {
  ModelConst c;
  c.gravity = m.gravity;
  c.radius = m.radius;
  c.friction = m.friction;
  c.vy_to_wx = m.vy_to_wx;
  c.vx_to_wy = m.vx_to_wy;
  c.spin_keep = m.spin_keep;
  c.inertia_factor = m.inertia_factor;
  return c;
}

std::array<double, kModel> block_of(const BallModel& m) {
  if (m.friction) return {m.k_d, m.k_m, m.table_z, m.friction_restitution, m.friction_mu, m.restitution_slope};
  return {m.k_d, m.k_m, m.table_z, m.restitution, m.tangential, m.spin_to_v};
}

BallModel model_of(const BallModel& base, const double* b) {
  BallModel m = base;
  m.k_d = b[0];
  m.k_m = b[1];
  m.table_z = b[2];
  if (m.friction) {
    m.friction_restitution = b[3];
    m.friction_mu = b[4];
    m.restitution_slope = b[5];
  } else {
    m.restitution = b[3];
    m.tangential = b[4];
    m.spin_to_v = b[5];
  }
  return m;
}

template <class T>
V3<T> accel(const V3<T>& v, const V3<T>& w, const T* m, const ModelConst& c) {
  using std::sqrt;
  // |v| with a floor: sqrt has an infinite derivative at 0, which would make the Jacobian
  // non-finite for a ball at rest.
  const T speed = sqrt(v.squaredNorm() + T(1e-12));
  V3<T> a = v * (-m[0] * speed) + w.cross(v) * m[1];
  a.z() -= T(c.gravity);
  return a;
}

template <class T>
Ball<T> rk4(const Ball<T>& s, const T& dt, const T* m, const ModelConst& c) {
  const V3<T> k1v = accel(s.v, s.w, m, c);
  const V3<T> v2 = s.v + k1v * (dt * 0.5);
  const V3<T> k2v = accel(v2, s.w, m, c);
  const V3<T> v3 = s.v + k2v * (dt * 0.5);
  const V3<T> k3v = accel(v3, s.w, m, c);
  const V3<T> v4 = s.v + k3v * dt;
  const V3<T> k4v = accel(v4, s.w, m, c);
  Ball<T> o = s;
  o.p = s.p + (s.v + v2 * 2.0 + v3 * 2.0 + v4) * (dt / 6.0);
  o.v = s.v + (k1v + k2v * 2.0 + k3v * 2.0 + k4v) * (dt / 6.0);
  return o;
}

template <class T>
void bounce(Ball<T>& s, const T* m, const ModelConst& c) {
  const V3<T> v = s.v, w = s.w;
  if (!c.friction) {
    s.v = V3<T>(m[4] * v.x() + m[5] * w.y(), m[4] * v.y() - m[5] * w.x(), -m[3] * v.z());
    s.w = V3<T>(c.spin_keep.x() * w.x() + c.vy_to_wx * v.y(), c.spin_keep.y() * w.y() + c.vx_to_wy * v.x(),
                c.spin_keep.z() * w.z());
    return;
  }
  using std::sqrt;
  // friction_bounce.h, with a floor under |slip| for a finite derivative at zero slip.
  const T vn = -v.z();
  T e = m[3] - m[5] * vn;
  if (val(e) < 0) e = T(0);
  if (val(e) > 1) e = T(1);
  const T pn = (1.0 + e) * vn;
  const double r = c.radius, k = c.inertia_factor;
  const T sx = v.x() - r * w.y(), sy = v.y() + r * w.x();
  const T slip = sqrt(sx * sx + sy * sy + T(1e-12));
  T jx = -k / (1.0 + k) * sx, jy = -k / (1.0 + k) * sy;
  if (val(k / (1.0 + k) * slip) > val(m[4] * pn)) {
    jx = -m[4] * pn * sx / slip;
    jy = -m[4] * pn * sy / slip;
  }
  s.v = V3<T>(v.x() + jx, v.y() + jy, e * vn);
  s.w = V3<T>(w.x() + jy / (k * r), w.y() - jx / (k * r), w.z());
}

// Advances by `duration` (> 0) in equal steps <= max_step, bouncing at every downward crossing
// of the contact height. `contact` (optional) gets the first contact's state.
template <class T>
void advance(Ball<T>& s, double duration, double max_step, const T* m, const ModelConst& c, bool* bounced = nullptr,
             Ball<double>* contact = nullptr) {
  if (!(duration > 0)) return;
  const int n = std::max(1, static_cast<int>(std::ceil(duration / max_step - 1e-9)));
  const T dt = T(duration / n);
  const T zc = m[2] + c.radius;
  for (int i = 0; i < n; ++i) {
    Ball<T> next = rk4(s, dt, m, c);
    if (val(s.v.z()) < 0 && val(s.p.z()) >= val(zc) && val(next.p.z()) < val(zc)) {
      // Contact inside this step: step to it (fraction by linear interpolation of z), bounce,
      // then the rest of the step.
      const T f = (s.p.z() - zc) / (s.p.z() - next.p.z());
      Ball<T> at = rk4(s, f * dt, m, c);
      if (contact && bounced && !*bounced) {
        contact->p = V3<double>(val(at.p.x()), val(at.p.y()), val(at.p.z()));
        contact->v = V3<double>(val(at.v.x()), val(at.v.y()), val(at.v.z()));
      }
      if (bounced) *bounced = true;
      bounce(at, m, c);
      next = rk4(at, (1.0 - f) * dt, m, c);
    }
    s = next;
  }
}

struct FlightResidual {
  const ObservedFlight* flight;
  ModelConst c;
  double inv_sigma, inv_spin_prior, max_step;
  std::atomic<int>* non_finite;

  int residuals() const { return 3 * static_cast<int>(flight->samples.size()) + (inv_spin_prior > 0 ? 3 : 0); }

  template <class T>
  bool operator()(const T* state, const T* m, T* r) const {
    Ball<T> s{V3<T>(state[0], state[1], state[2]), V3<T>(state[3], state[4], state[5]),
              V3<T>(state[6], state[7], state[8])};
    const auto& smp = flight->samples;
    double t = smp.front().t;
    for (std::size_t i = 0; i < smp.size(); ++i) {
      advance(s, smp[i].t - t, max_step, m, c);
      t = smp[i].t;
      for (int k = 0; k < 3; ++k) r[3 * i + k] = (s.p(k) - smp[i].position(k)) * inv_sigma;
    }
    const std::size_t np = 3 * smp.size();
    if (inv_spin_prior > 0)
      for (int k = 0; k < 3; ++k) r[np + k] = state[6 + k] * inv_spin_prior;
    const int nr = residuals();
    for (int i = 0; i < nr; ++i) {
      using std::isfinite;
      if (!isfinite(r[i])) {
        r[i] = T(kNonFiniteResidual);
        if (non_finite) ++*non_finite;
      }
    }
    return true;
  }
};

std::array<double, kState> initial_state(const ObservedFlight& f, double gravity) {
  const auto& s = f.samples;
  const std::size_t k = std::min<std::size_t>(6, s.size() - 1);
  const double T = s[k].t - s[0].t;
  Eigen::Vector3d v = (s[k].position - s[0].position) / T;
  v.z() += 0.5 * gravity * T;
  return {s[0].position.x(), s[0].position.y(), s[0].position.z(), v.x(), v.y(), v.z(), 0, 0, 0};
}

void bound_state(ceres::Problem& pb, double* x, const ObservedFlight& f, const BallModelFitOptions& o) {
  for (int k = 0; k < 3; ++k) {
    pb.SetParameterLowerBound(x, k, f.samples[0].position(k) - 0.5);
    pb.SetParameterUpperBound(x, k, f.samples[0].position(k) + 0.5);
    pb.SetParameterLowerBound(x, 3 + k, -o.max_speed);
    pb.SetParameterUpperBound(x, 3 + k, o.max_speed);
    pb.SetParameterLowerBound(x, 6 + k, -3000);
    pb.SetParameterUpperBound(x, 6 + k, 3000);
  }
}

void bound_model(ceres::Problem& pb, double* m, bool friction) {
  const double lo[kModel] = {0, 0, -0.3, 0.05, 0, friction ? 0.0 : -0.05};
  const double hi[kModel] = {2, 0.05, 0.3, 1.2, friction ? 2.0 : 1.5, friction ? 10.0 : 0.05};
  for (int k = 0; k < kModel; ++k) {
    pb.SetParameterLowerBound(m, k, lo[k]);
    pb.SetParameterUpperBound(m, k, hi[k]);
  }
}

ceres::CostFunction* make_cost(const FlightResidual& r) {
  return new ceres::AutoDiffCostFunction<FlightResidual, ceres::DYNAMIC, kState, kModel>(new FlightResidual(r),
                                                                                        r.residuals());
}

void clamp_into_bounds(std::array<double, kState>& x, const ObservedFlight& f, const BallModelFitOptions& o) {
  for (int k = 0; k < 3; ++k) {
    x[k] = std::clamp(x[k], f.samples[0].position(k) - 0.5, f.samples[0].position(k) + 0.5);
    x[3 + k] = std::clamp(x[3 + k], -o.max_speed, o.max_speed);
    x[6 + k] = std::clamp(x[6 + k], -3000.0, 3000.0);
  }
}

// The state of one flight fitted with the model fixed.
std::array<double, kState> fit_state(const ObservedFlight& f, const BallModel& model, const BallModelFitOptions& o,
                                     std::atomic<int>* non_finite, int iterations) {
  std::array<double, kState> x = initial_state(f, model.gravity);
  clamp_into_bounds(x, f, o);
  std::array<double, kModel> m = block_of(model);
  ceres::Problem pb;
  FlightResidual r{&f, const_of(model), 1.0 / o.position_sigma, o.spin_prior > 0 ? 1.0 / o.spin_prior : 0.0,
                   o.max_step, non_finite};
  pb.AddResidualBlock(make_cost(r), nullptr, x.data(), m.data());
  pb.SetParameterBlockConstant(m.data());
  bound_state(pb, x.data(), f, o);
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_QR;
  so.max_num_iterations = iterations;
  so.logging_type = ceres::SILENT;
  ceres::Solver::Summary sum;
  ceres::Solve(so, &pb, &sum);
  return x;
}

double median_of(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

ScoreStats stats_of(const std::vector<double>& v) {
  ScoreStats s;
  s.n = static_cast<int>(v.size());
  if (v.empty()) return s;
  double sum = 0;
  for (double x : v) sum += x;
  s.mean = sum / static_cast<double>(v.size());
  s.median = median_of(v);
  return s;
}

double position_rms(std::span<const ObservedFlight> flights, const std::vector<std::size_t>& used,
                    const std::vector<std::array<double, kState>>& states, const BallModel& model, double max_step) {
  double ss = 0;
  std::size_t n = 0;
  for (std::size_t j = 0; j < used.size(); ++j) {
    const auto& f = flights[used[j]];
    std::vector<double> times;
    for (const auto& s : f.samples) times.push_back(s.t);
    const auto& x = states[j];
    const auto p = simulate_ball(model, f.samples[0].t, {x[0], x[1], x[2]}, {x[3], x[4], x[5]}, {x[6], x[7], x[8]},
                                 times, max_step);
    for (std::size_t i = 0; i < p.size(); ++i) {
      ss += (p[i] - f.samples[i].position).squaredNorm();
      n += 3;
    }
  }
  return n ? std::sqrt(ss / static_cast<double>(n)) : 0.0;
}

BallModelFitResult run_fit(std::span<const ObservedFlight> flights, const BallModel& initial,
                           const BallModelFitOptions& o, ResidualCheck* check) {
  BallModelFitResult res;
  res.model = initial;
  std::atomic<int> non_finite{0};
  std::vector<std::size_t> used;
  for (std::size_t i = 0; i < flights.size(); ++i) {
    FlightDiagnostic d;
    d.flight = flights[i].name;
    d.reason = check_flight(flights[i], o, initial.table_z + initial.radius);
    d.used = d.reason.empty();
    if (d.used) used.push_back(i);
    res.flights.push_back(std::move(d));
  }
  res.flights_used = static_cast<int>(used.size());
  if (used.empty()) {
    res.message = "no usable flight (see the per-flight diagnostics)";
    return res;
  }
  // Each flight's state with the starting model, then everything together.
  std::vector<std::array<double, kState>> states;
  states.reserve(used.size());
  for (std::size_t i : used) states.push_back(fit_state(flights[i], initial, o, &non_finite, 30));
  res.rms_before = position_rms(flights, used, states, initial, o.max_step);
  std::array<double, kModel> m = block_of(initial);
  ceres::Problem::Options po;
  ceres::Problem pb(po);
  const ModelConst c = const_of(initial);
  for (std::size_t j = 0; j < used.size(); ++j) {
    FlightResidual r{&flights[used[j]], c, 1.0 / o.position_sigma, o.spin_prior > 0 ? 1.0 / o.spin_prior : 0.0,
                     o.max_step, &non_finite};
    pb.AddResidualBlock(make_cost(r), nullptr, states[j].data(), m.data());
    bound_state(pb, states[j].data(), flights[used[j]], o);
  }
  for (int k = 0; k < kModel; ++k) m[k] = std::clamp(m[k], -1e9, 1e9);
  bound_model(pb, m.data(), initial.friction);
  std::vector<int> constant;
  if (!o.fit_drag) constant.push_back(0);
  if (!o.fit_magnus) constant.push_back(1);
  if (!o.fit_table) constant.push_back(2);
  if (!o.fit_bounce) constant.insert(constant.end(), {3, 4, 5});
  else if (initial.friction) constant.push_back(5);  // e0 and mu; the slope stays as given
  if (constant.size() == kModel) pb.SetParameterBlockConstant(m.data());
  else if (!constant.empty()) pb.SetManifold(m.data(), new ceres::SubsetManifold(kModel, constant));

  auto evaluate = [&] {
    if (!check) return;
    std::vector<double> r;
    pb.Evaluate(ceres::Problem::EvaluateOptions(), nullptr, &r, nullptr, nullptr);
    check->evaluated += r.size();
    for (double x : r) check->non_finite += !std::isfinite(x);
  };
  evaluate();
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_SCHUR;
  so.max_num_iterations = o.max_iterations;
  so.logging_type = ceres::SILENT;
  so.num_threads = 1;
  ceres::Solver::Summary sum;
  ceres::Solve(so, &pb, &sum);
  evaluate();
  res.iterations = static_cast<int>(sum.iterations.size());
  res.message = sum.message;
  res.ok = sum.IsSolutionUsable();
  if (res.ok) res.model = model_of(initial, m.data());
  res.rms_after = position_rms(flights, used, states, res.model, o.max_step);
  res.non_finite_residuals = non_finite.load();
  if (check) check->non_finite += static_cast<std::size_t>(res.non_finite_residuals);
  return res;
}

}  // namespace

std::string check_flight(const ObservedFlight& f, const BallModelFitOptions& o, double contact_z) {
  char buf[256];
  const auto& s = f.samples;
  if (static_cast<int>(s.size()) < o.min_samples) {
    std::snprintf(buf, sizeof(buf), "%zu samples, fewer than %d", s.size(), o.min_samples);
    return buf;
  }
  double zmax = -1e300;
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (!std::isfinite(s[i].t) || !s[i].position.allFinite()) {
      std::snprintf(buf, sizeof(buf), "sample %zu is not finite", i);
      return buf;
    }
    if (s[i].position.cwiseAbs().maxCoeff() > o.max_abs_position || std::abs(s[i].t) > 1e9) {
      std::snprintf(buf, sizeof(buf), "sample %zu lies more than %g m from the origin (or its time is huge)", i,
                    o.max_abs_position);
      return buf;
    }
    zmax = std::max(zmax, s[i].position.z());
    if (i == 0) continue;
    const double dt = s[i].t - s[i - 1].t;
    if (!(dt > 0)) {
      std::snprintf(buf, sizeof(buf), "time step %zu is %g s (not positive)", i, dt);
      return buf;
    }
    const double speed = (s[i].position - s[i - 1].position).norm() / dt;
    if (!(speed <= o.max_speed)) {
      std::snprintf(buf, sizeof(buf), "implied speed %.3g m/s between samples %zu and %zu is above %g m/s", speed,
                    i - 1, i, o.max_speed);
      return buf;
    }
  }
  const double duration = s.back().t - s.front().t;
  if (!(duration >= o.min_duration) || !(duration <= o.max_duration)) {
    std::snprintf(buf, sizeof(buf), "duration %.3g s outside [%g, %g] s", duration, o.min_duration, o.max_duration);
    return buf;
  }
  if (zmax < contact_z) {
    std::snprintf(buf, sizeof(buf), "every sample is below the contact height %.4g m (the table is above the flight)",
                  contact_z);
    return buf;
  }
  return {};
}

std::vector<Eigen::Vector3d> simulate_ball(const BallModel& model, double t0, const Eigen::Vector3d& p0,
                                           const Eigen::Vector3d& v0, const Eigen::Vector3d& w0,
                                           std::span<const double> times, double max_step) {
  const auto m = block_of(model);
  const ModelConst c = const_of(model);
  Ball<double> s{p0, v0, w0};
  std::vector<Eigen::Vector3d> out;
  double t = t0;
  for (double ti : times) {
    advance(s, ti - t, max_step, m.data(), c);
    t = std::max(t, ti);
    out.push_back(s.p);
  }
  return out;
}

BallModelFitResult fit_ball_model(std::span<const ObservedFlight> flights, const BallModel& initial,
                                  const BallModelFitOptions& options) {
  return run_fit(flights, initial, options, nullptr);
}

ResidualCheck check_fit_residuals(std::span<const ObservedFlight> flights, const BallModel& model,
                                  const BallModelFitOptions& options) {
  ResidualCheck c;
  run_fit(flights, model, options, &c);
  return c;
}

BallModelScore score_ball_model(std::span<const ObservedFlight> flights, const BallModel& model,
                                const BallModelFitOptions& o) {
  BallModelScore sc;
  sc.flights = static_cast<int>(flights.size());
  std::vector<double> eb, et, ep;
  const auto m = block_of(model);
  const ModelConst c = const_of(model);
  BounceMeasureOptions bo;
  for (const auto& f : flights) {
    if (!check_flight(f, o, model.table_z + model.radius).empty()) continue;
    // Truth from the flight's own samples (the contact in the model's table frame).
    std::vector<TrackSample> shifted = f.samples;
    for (auto& s : shifted) s.position.z() -= model.table_z;
    const MeasuredBounce b = measure_bounce(shifted, bo);
    if (!b.valid) continue;
    const auto plane = plane_crossing(shifted, o.plane_x, b.first_post_index);
    if (!plane) continue;
    ObservedFlight early{f.name, {}};
    for (const auto& s : f.samples) {
      if (s.position.x() < o.cutoff_x) break;
      early.samples.push_back(s);
    }
    if (static_cast<int>(early.samples.size()) < 5 || early.samples.back().t >= b.t) continue;
    const auto x = fit_state(early, model, o, nullptr, 50);
    Ball<double> s{{x[0], x[1], x[2]}, {x[3], x[4], x[5]}, {x[6], x[7], x[8]}};
    bool bounced = false;
    Ball<double> contact{};
    double t = early.samples.front().t;
    const double h = std::min(o.max_step, 0.001);
    bool hit = false;
    for (int i = 0; i < 5000 && !hit; ++i) {
      Ball<double> prev = s;
      advance(s, h, h, m.data(), c, &bounced, &contact);
      t += h;
      if (bounced && prev.p.x() > o.plane_x && s.p.x() <= o.plane_x) {
        const double f = (prev.p.x() - o.plane_x) / (prev.p.x() - s.p.x());
        const double tc = t - h + f * h;
        const Eigen::Vector3d pc = prev.p + f * (s.p - prev.p);
        et.push_back(std::abs(tc - plane->t));
        ep.push_back((pc - (plane->position + Eigen::Vector3d(0, 0, model.table_z))).tail<2>().norm());
        hit = true;
      }
      if (s.p.z() < model.table_z - 1.0) break;
    }
    if (!bounced) continue;
    eb.push_back((contact.p.head<2>() - b.point.head<2>()).norm());
    ++sc.scored;
  }
  sc.bounce_error_m = stats_of(eb);
  sc.plane_time_error_s = stats_of(et);
  sc.plane_position_error_m = stats_of(ep);
  return sc;
}

}  // namespace topspin::eval
