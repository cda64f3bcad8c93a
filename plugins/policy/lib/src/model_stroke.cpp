#include "topspin/policy/model_stroke.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include <Eigen/LU>

namespace topspin::policy {
namespace {

constexpr double kMaxFlight = 2.0;  // s, a return that has not come down by then is not one

domain::BallState ball_from(const StateVector& s) {
  domain::BallState b;
  b.position = s.segment<3>(0);
  b.velocity = s.segment<3>(3);
  b.spin = s.segment<3>(6);
  return b;
}

double landing_error(const ReturnPrediction& p, const ModelStrokeOptions& o) {
  if (!p.ok) return std::numeric_limits<double>::infinity();
  return (p.landing - o.target).norm();
}

ActionVector clamp_angles(ActionVector a, const ModelStrokeOptions& o) {
  a(kYaw) = std::clamp(a(kYaw), o.yaw_min, o.yaw_max);
  a(kPitch) = std::clamp(a(kPitch), o.pitch_min, o.pitch_max);
  return a;
}

}  // namespace

void ModelStrokeOptions::validate() const {
  auto need = [](bool ok, const char* what) {
    if (!ok) throw std::invalid_argument(std::string("ModelStrokeOptions: ") + what);
  };
  need(target.allFinite() && table.on_opponent_half(target.x(), target.y()), "target must lie on the opponent's half");
  need(!speeds.empty(), "speeds must not be empty");
  for (double s : speeds) need(std::isfinite(s) && s > 0 && s < 10, "every speed must be in (0, 10) m/s");
  rubber.validate();
  need(std::isfinite(net_clearance) && net_clearance >= 0, "net_clearance must be >= 0");
  need(std::isfinite(yaw_min) && std::isfinite(yaw_max) && yaw_min < yaw_max, "yaw range must be finite, min < max");
  need(std::isfinite(pitch_min) && std::isfinite(pitch_max) && pitch_min < pitch_max && pitch_min > -1.5 &&
           pitch_max < 1.5,
       "pitch range must be finite, min < max, inside (-86, 86) deg");
  need(std::isfinite(height_weight) && height_weight >= 0, "height_weight must be >= 0");
  need(std::isfinite(scan_step) && scan_step > 1e-3, "scan_step must be > 1e-3 rad");
  need(max_iterations >= 0 && max_iterations <= 100, "max_iterations must be in [0, 100]");
  need(std::isfinite(tolerance) && tolerance > 0, "tolerance must be > 0");
  need(std::isfinite(step) && step >= 1e-4 && step <= 0.02, "step must be in [1e-4, 0.02] s");
  need(std::isfinite(roll.offset) && std::isfinite(roll.per_metre), "roll must be finite");
  need(std::isfinite(min_hit_height) && min_hit_height >= 0 && min_hit_height < 1, "min_hit_height must be in [0, 1) m");
  need(std::isfinite(max_hit_delay) && max_hit_delay >= 0 && max_hit_delay <= 0.3, "max_hit_delay must be in [0, 0.3] s");
  need(std::isfinite(min_hit_height_band) && min_hit_height_band >= 0 && min_hit_height_band <= 0.2,
       "min_hit_height_band must be in [0, 0.2] m");
}

namespace {

LaterHit first_high_enough_point(const StateVector& state, const ModelStrokeOptions& o) {
  LaterHit out;
  out.state = state;
  if (!state.allFinite() || o.min_hit_height <= 0 || state(2) >= o.min_hit_height || state(5) <= 0) return out;
  const domain::BallFlightModel model(o.flight);
  domain::BallState b = ball_from(state);
  const int steps = static_cast<int>(std::ceil(o.max_hit_delay / o.step - 1e-9));
  for (int i = 1; i <= steps; ++i) {
    const double dt = std::min(o.step, o.max_hit_delay - (i - 1) * o.step);
    b = model.step(b, dt);
    if (!b.is_finite()) return out;
    out.delay += dt;
    if (b.position.z() >= o.min_hit_height || b.velocity.z() <= 0) break;
  }
  out.state << b.position, b.velocity, b.spin;
  return out;
}

}  // namespace

LaterHit later_hit(const StateVector& state, const ModelStrokeOptions& o, std::optional<double> previous_delay) {
  const LaterHit now = first_high_enough_point(state, o);
  if (!(o.min_hit_height_band > 0) || !previous_delay || !state.allFinite()) return now;
  const double height = state(2);
  if (*previous_delay > 0 && now.delay == 0 && state(5) > 0 && height < o.min_hit_height + o.min_hit_height_band)
    return LaterHit{flight_state_after(state, *previous_delay, o), *previous_delay};
  if (*previous_delay == 0 && now.delay > 0 && height >= o.min_hit_height - o.min_hit_height_band)
    return LaterHit{state, 0.0};
  return now;
}

StateVector flight_state_after(const StateVector& state, double delay, const ModelStrokeOptions& o) {
  const domain::BallFlightModel model(o.flight);
  domain::BallState b = ball_from(state);
  for (double left = delay; left > 1e-12 && b.is_finite(); left -= o.step) b = model.step(b, std::min(o.step, left));
  StateVector out;
  out << b.position, b.velocity, b.spin;
  return out;
}

ReturnPrediction predict_return(const StateVector& state, const ActionVector& action, const ModelStrokeOptions& o) {
  ReturnPrediction out;
  if (!state.allFinite() || !action.allFinite()) return out;
  const Eigen::Vector3d normal = racket_normal(action(kYaw), action(kPitch));
  const auto hit = domain::racket_rebound(ball_from(state), normal, Eigen::Vector3d(action(kSpeed), 0, 0), o.rubber);
  if (!hit || !hit->impact) return out;
  const domain::BallFlightModel model(o.flight);
  const double r = model.radius();
  const Eigen::Vector2d start = state.head<2>();
  domain::BallState b = hit->after;
  // Samples of the horizontal distance and height for the height halfway.
  double prev_d = 0, prev_z = b.position.z();
  std::vector<std::pair<double, double>> path;
  path.reserve(static_cast<std::size_t>(kMaxFlight / o.step) + 2);
  path.emplace_back(0.0, b.position.z());
  out.clears_net = true;
  for (double t = 0; t < kMaxFlight; t += o.step) {
    const domain::BallState next = model.step(b, o.step);
    if (!next.is_finite()) return out;
    // Net plane.
    if (b.position.x() < o.table.net_x && next.position.x() >= o.table.net_x) {
      const double f = (o.table.net_x - b.position.x()) / (next.position.x() - b.position.x());
      const double z = b.position.z() + f * (next.position.z() - b.position.z());
      const double y = b.position.y() + f * (next.position.y() - b.position.y());
      if (std::abs(y) < o.table.half_width() + o.table.net_overhang &&
          z - r < o.table.net_height + o.net_clearance)
        out.clears_net = false;
    }
    if (next.position.z() <= r && next.velocity.z() < 0) {
      const double f = (b.position.z() - r) / (b.position.z() - next.position.z());
      const Eigen::Vector2d land = b.position.head<2>() + f * (next.position.head<2>() - b.position.head<2>());
      out.ok = true;
      out.landing = out.clears_net ? land : Eigen::Vector2d(std::min(land.x(), o.table.net_x), land.y());
      const double half = 0.5 * (land - start).norm();
      for (std::size_t i = 1; i < path.size(); ++i) {
        if (path[i].first >= half) {
          const double g = (half - path[i - 1].first) / std::max(1e-12, path[i].first - path[i - 1].first);
          out.height_halfway = path[i - 1].second + g * (path[i].second - path[i - 1].second);
          break;
        }
      }
      return out;
    }
    b = next;
    prev_d = (b.position.head<2>() - start).norm();
    prev_z = b.position.z();
    path.emplace_back(prev_d, prev_z);
  }
  return out;
}

ModelStrokeResult model_stroke(const StateVector& state, const ModelStrokeOptions& o) {
  ModelStrokeResult best;
  const double to_target = std::atan2(o.target.y() - state(1), o.target.x() - state(0));
  const double yaw0 = std::clamp(0.5 * to_target, o.yaw_min, o.yaw_max);
  best.roll = o.roll.offset + o.roll.per_metre * state(1);
  best.action = ActionVector(yaw0, 0.0, o.speeds.front());
  if (!state.allFinite()) {
    best.reason = "ball state is not finite";
    return best;
  }
  double best_error = std::numeric_limits<double>::infinity();
  for (const double speed : o.speeds) {
    if (o.speed_choice == ModelStrokeOptions::SpeedChoice::kFirstOnTarget && best.ok && best_error <= o.tolerance) break;
    // Start: the pitch of the scan with the best score (landing error + height_weight * height
    // halfway: two face angles land on the target, a flat return and a lob; the flat one wins).
    ActionVector a(yaw0, o.pitch_min, speed);
    double a_error = std::numeric_limits<double>::infinity(), a_score = a_error;
    ReturnPrediction a_pred;
    for (double pitch = o.pitch_min; pitch <= o.pitch_max + 1e-9; pitch += o.scan_step) {
      const ActionVector c(yaw0, pitch, speed);
      const ReturnPrediction p = predict_return(state, c, o);
      if (!p.ok || !p.clears_net) continue;
      const double e = landing_error(p, o);
      const double score = e + o.height_weight * p.height_halfway;
      if (score < a_score) a_score = score, a_error = e, a = c, a_pred = p;
    }
    if (!std::isfinite(a_error)) continue;
    // Damped Gauss-Newton on (yaw, pitch) toward landing = target; a step that does not reduce
    // the error is halved (up to 4 times), then the search stops.
    int it = 0;
    for (; it < o.max_iterations && a_error > o.tolerance; ++it) {
      constexpr double h = 0.004;  // rad
      Eigen::Matrix2d jac;
      bool usable = true;
      for (int k = 0; k < 2; ++k) {
        ActionVector d = a;
        d(k == 0 ? kYaw : kPitch) += h;
        const ReturnPrediction p = predict_return(state, d, o);
        if (!p.ok || !p.clears_net) {
          d(k == 0 ? kYaw : kPitch) -= 2 * h;
          const ReturnPrediction q = predict_return(state, d, o);
          if (!q.ok || !q.clears_net) { usable = false; break; }
          jac.col(k) = (a_pred.landing - q.landing) / h;
        } else {
          jac.col(k) = (p.landing - a_pred.landing) / h;
        }
      }
      if (!usable || std::abs(jac.determinant()) < 1e-9) break;
      Eigen::Vector2d delta = jac.inverse() * (o.target - a_pred.landing);
      const double max_step = 0.1;  // rad
      if (delta.norm() > max_step) delta *= max_step / delta.norm();
      bool improved = false;
      for (int halving = 0; halving < 5 && !improved; ++halving, delta *= 0.5) {
        const ActionVector c = clamp_angles(ActionVector(a(kYaw) + delta(0), a(kPitch) + delta(1), speed), o);
        const ReturnPrediction p = predict_return(state, c, o);
        if (!p.ok || !p.clears_net) continue;
        const double e = landing_error(p, o);
        if (e < a_error) a = c, a_error = e, a_pred = p, improved = true;
      }
      if (!improved) break;
    }
    if (a_error < best_error) {
      best_error = a_error;
      best.ok = true;
      best.action = a;
      best.predicted = a_pred;
      best.error = a_error;
      best.iterations = it;
    }
  }
  if (!best.ok) best.reason = "no face angle in the ranges returns the ball over the net";
  return best;
}

}  // namespace topspin::policy
