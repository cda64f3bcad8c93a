#include "topspin/domain/ball_prediction.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace topspin::domain {
namespace {

std::string fmt_point(const Eigen::Vector3d& p) {
  char buf[96];
  std::snprintf(buf, sizeof(buf), "(%.3f, %.3f, %.3f) m", p.x(), p.y(), p.z());
  return buf;
}

std::string fmt_num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.3f", v);
  return buf;
}

// Integrates from `s` by `dt` and then corrects once with a linear step so that coordinate
// `axis` of the position reaches `target` (the event is inside the step, so the correction is
// tiny). Returns the state at the event.
BallState step_to_coordinate(const BallFlightModel& model, const BallState& s, double dt,
                             int axis, double target, Integrator integrator) {
  BallState e = model.step(s, dt, integrator);
  for (int iter = 0; iter < 2; ++iter) {
    const double v = e.velocity(axis);
    if (std::abs(v) < 1e-9) break;
    const double extra = (target - e.position(axis)) / v;
    if (!std::isfinite(extra) || std::abs(extra) > std::abs(dt) + 1e-12) break;
    dt += extra;
    e = model.step(s, dt, integrator);
  }
  return e;
}

}  // namespace

std::string_view to_string(PredictionStatus status) {
  switch (status) {
    case PredictionStatus::kReachesPlane: return "reaches_plane";
    case PredictionStatus::kNoBounceBeforePlane: return "no_bounce_before_plane";
    case PredictionStatus::kHitsNet: return "hits_net";
    case PredictionStatus::kMissesTable: return "misses_table";
    case PredictionStatus::kMovingAway: return "moving_away";
    case PredictionStatus::kPastPlane: return "past_plane";
    case PredictionStatus::kTimeout: return "timeout";
    case PredictionStatus::kInvalidState: return "invalid_state";
    case PredictionStatus::kStopsBouncing: return "stops_bouncing";
  }
  return "unknown";
}

BallPrediction predict_to_plane(const BallFlightModel& model, const BallState& start,
                                const PredictionOptions& options) {
  if (!(std::isfinite(options.step) && options.step > 0))
    throw std::invalid_argument("PredictionOptions: step must be finite and > 0");
  if (!(std::isfinite(options.max_duration) && options.max_duration > 0))
    throw std::invalid_argument("PredictionOptions: max_duration must be finite and > 0");
  if (!std::isfinite(options.plane_x) || !std::isfinite(options.min_approach_speed))
    throw std::invalid_argument("PredictionOptions: plane_x and min_approach_speed must be finite");
  if (!(std::isfinite(options.min_bounce_speed) && options.min_bounce_speed >= 0) || options.max_contacts < 1)
    throw std::invalid_argument("PredictionOptions: min_bounce_speed must be >= 0 and max_contacts >= 1");
  if (options.max_duration / options.step > 1e7)
    throw std::invalid_argument("PredictionOptions: max_duration / step exceeds 1e7 steps");

  BallPrediction out;
  out.final_state = start;
  const TableGeometry& table = options.table;
  // The ball's centre at contact: one radius above the surface.
  const double contact_z = model.radius() + table.surface_z;
  const double plane = options.plane_x;
  const double h = options.step;
  const Integrator integ = options.integrator;

  if (!start.is_finite()) {
    out.status = PredictionStatus::kInvalidState;
    out.message = "start state has non-finite values";
    out.final_state = BallState{};
    return out;
  }
  if (start.position.z() < contact_z - 1e-9) {
    if (table.on_table(start.position.x(), start.position.y())) {
      out.status = PredictionStatus::kInvalidState;
      out.message = "start position " + fmt_point(start.position) +
                    " lies below the table surface (ball centre lower than one radius)";
    } else {
      out.status = PredictionStatus::kMissesTable;
      out.message = "ball is already below table height beside the table at " +
                    fmt_point(start.position);
    }
    return out;
  }
  if (start.position.x() <= plane) {
    out.status = PredictionStatus::kPastPlane;
    out.message = "ball at x = " + fmt_num(start.position.x()) +
                  " m is already at or behind the hitting plane x = " + fmt_num(plane) + " m";
    return out;
  }
  if (start.velocity.x() >= -options.min_approach_speed) {
    out.status = PredictionStatus::kMovingAway;
    out.message = "ball is not flying toward the hitting plane (v_x = " +
                  fmt_num(start.velocity.x()) + " m/s)";
    return out;
  }

  if (options.record_samples) {
    const double n = std::min(options.max_duration / h + 8.0, 1e5);
    out.samples.reserve(static_cast<std::size_t>(n));
    out.samples.push_back(start);
  }

  // The step loop works on plain arrays (the hot path: one RK4 step per millisecond); a
  // BallState is built for samples and events only.
  BallState s = start;
  double p[3] = {s.position.x(), s.position.y(), s.position.z()};
  double v[3] = {s.velocity.x(), s.velocity.y(), s.velocity.z()};
  double w[3] = {s.spin.x(), s.spin.y(), s.spin.z()};
  double t = s.t;
  auto state_of = [&](const double* pp, const double* vv, double tt) {
    BallState b;
    b.t = tt;
    b.position = Eigen::Vector3d(pp[0], pp[1], pp[2]);
    b.velocity = Eigen::Vector3d(vv[0], vv[1], vv[2]);
    b.spin = Eigen::Vector3d(w[0], w[1], w[2]);
    return b;
  };
  const double kd = model.k_d(), km = model.k_m(), g = model.gravity();
  const double net_lo = table.net_x - model.radius(), net_hi = table.net_x + model.radius();
  const double t_end = start.t + options.max_duration;
  double q = v[0] * v[0] + v[1] * v[1] + v[2] * v[2];  // carried squared speed
  int since_anchor = 0;
  while (t < t_end) {
    // Full steps of constant length (lets the compiler hoist the step constants); only the
    // last one before t_end is shorter.
    const double dt = t + h <= t_end ? h : t_end - t;
    double pn[3] = {p[0], p[1], p[2]};
    double vn[3] = {v[0], v[1], v[2]};
    double qn = q;
    if (++since_anchor == 64) {  // re-anchor the carried squared speed (bounds rounding drift)
      since_anchor = 0;
      qn = v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
    }
    if (integ == Integrator::kRk4) {
      detail::rk4_step(pn, vn, w, dt, kd, km, g, qn);
    } else {
      const Eigen::Vector3d a = model.acceleration(Eigen::Vector3d(v[0], v[1], v[2]),
                                                   Eigen::Vector3d(w[0], w[1], w[2]));
      for (int k = 0; k < 3; ++k) {
        pn[k] = p[k] + dt * v[k];
        vn[k] = v[k] + dt * a(k);
      }
    }

    // Candidate events inside this step, as fractions of the step.
    constexpr double kNone = 2.0;
    double f_contact = kNone, f_plane = kNone, f_net = kNone;
    if (pn[2] < contact_z && p[2] >= contact_z && pn[2] < p[2]) f_contact = (p[2] - contact_z) / (p[2] - pn[2]);
    if (pn[0] <= plane) f_plane = (p[0] - plane) / (p[0] - pn[0]);
    if (std::min(p[0], pn[0]) <= net_hi && std::max(p[0], pn[0]) >= net_lo &&
        table.segment_hits_net(Eigen::Vector3d(p[0], p[1], p[2]), Eigen::Vector3d(pn[0], pn[1], pn[2]),
                               model.radius())) {
      const double dx = p[0] - pn[0];
      f_net = std::abs(dx) > 1e-12 ? std::clamp((p[0] - net_hi) / dx, 0.0, 1.0) : 0.0;
    }
    const double f_first = std::min({f_contact, f_plane, f_net});

    if (f_first == kNone) {
      for (int k = 0; k < 3; ++k) {
        p[k] = pn[k];
        v[k] = vn[k];
      }
      q = qn;
      t += dt;
      if (options.record_samples) out.samples.push_back(state_of(p, v, t));
      continue;
    }
    s = state_of(p, v, t);
    if (f_first == f_net) {
      const BallState e = model.step(s, f_net * dt, integ);
      out.status = PredictionStatus::kHitsNet;
      out.message = "ball hits the net at t = " + fmt_num(e.t) + " s near " + fmt_point(e.position);
      out.final_state = e;
      if (options.record_samples) out.samples.push_back(e);
      return out;
    }
    if (f_first == f_plane) {
      const BallState e = step_to_coordinate(model, s, f_plane * dt, 0, plane, integ);
      out.hit = e;
      out.final_state = e;
      if (options.record_samples) out.samples.push_back(e);
      if (out.bounce || options.bounced_on_robot_half) {
        out.status = PredictionStatus::kReachesPlane;
        out.message = "ball reaches the hitting plane at t = " + fmt_num(e.t) + " s at " +
                      fmt_point(e.position);
      } else {
        out.status = PredictionStatus::kNoBounceBeforePlane;
        out.message = "ball crosses the hitting plane at t = " + fmt_num(e.t) +
                      " s without bouncing on the robot's half";
      }
      return out;
    }
    // Table contact (or landing beside the table).
    BallState c = step_to_coordinate(model, s, f_contact * dt, 2, contact_z, integ);
    c.position.z() = contact_z;
    if (!table.on_table(c.position.x(), c.position.y())) {
      out.status = PredictionStatus::kMissesTable;
      out.message = "ball comes down beside the table at t = " + fmt_num(c.t) + " s at " +
                    fmt_point(c.position);
      out.final_state = c;
      if (options.record_samples) out.samples.push_back(c);
      return out;
    }
    if ((options.min_bounce_speed > 0 && -c.velocity.z() < options.min_bounce_speed) ||
        static_cast<int>(out.contacts.size()) >= options.max_contacts) {
      out.status = PredictionStatus::kStopsBouncing;
      out.message = "ball stops bouncing on the table at t = " + fmt_num(c.t) + " s at " + fmt_point(c.position) +
                    " (contact " + std::to_string(out.contacts.size() + 1) + ", v_z = " + fmt_num(c.velocity.z()) +
                    " m/s): not playable";
      out.final_state = c;
      if (options.record_samples) out.samples.push_back(c);
      return out;
    }
    TableContact contact;
    contact.before = c;
    contact.after = apply_bounce(c, options.bounce);
    contact.on_robot_half = c.position.x() < table.net_x;
    out.contacts.push_back(contact);
    if (contact.on_robot_half && !out.bounce) out.bounce = contact;
    s = contact.after;
    if (options.record_samples) out.samples.push_back(s);
    if (s.velocity.x() >= -options.min_approach_speed) {
      out.status = PredictionStatus::kMovingAway;
      out.message = "after the bounce at " + fmt_point(c.position) +
                    " the ball no longer flies toward the hitting plane (v_x = " +
                    fmt_num(s.velocity.x()) + " m/s)";
      out.final_state = s;
      return out;
    }
    for (int k = 0; k < 3; ++k) {
      p[k] = s.position(k);
      v[k] = s.velocity(k);
      w[k] = s.spin(k);
    }
    q = v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
    t = s.t;
  }
  s = state_of(p, v, t);
  out.status = PredictionStatus::kTimeout;
  out.message = "no hitting-plane crossing within " + fmt_num(options.max_duration) + " s";
  out.final_state = s;
  return out;
}

}  // namespace topspin::domain
