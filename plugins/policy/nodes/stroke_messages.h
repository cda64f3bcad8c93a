// Conversions between the policy library's vectors and the table-tennis messages
// (topspin.PredictedTrajectory, topspin.StrokeTarget, topspin.StrokeOutcome), shared by the
// policy plugin's nodes. Time: messages carry topspin::Time (ns); the library uses seconds.
#pragma once

#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include <topspin/messages.h>
#include <topspin/params.h>
#include <topspin/reflect.h>

#include "topspin/policy/environment.h"
#include "topspin/policy/model_stroke.h"
#include "topspin/policy/stroke_action.h"

namespace topspin::policy {

// The 9-D state at hitting time of a usable prediction; nothing (and `why`) otherwise.
inline std::optional<StateVector> state_from_prediction(const msg::PredictedTrajectory& p, std::string* why) {
  if (!p.ok()) {
    if (why) *why = "no stroke: prediction status " + std::to_string(static_cast<int>(p.status)) +
                    (p.note.empty() ? "" : " (" + p.note + ")");
    return std::nullopt;
  }
  const StateVector s = make_state(p.hitting_point, p.hitting_velocity, p.hitting_spin);
  if (!s.allFinite()) {
    if (why) *why = "no stroke: the prediction holds non-finite numbers";
    return std::nullopt;
  }
  return s;
}

// The prediction with its hitting point, velocity, spin and time moved to a later hit
// (model_stroke.h, later_hit); unchanged for a delay of 0.
inline msg::PredictedTrajectory moved_to_later_hit(const msg::PredictedTrajectory& p, const LaterHit& later) {
  msg::PredictedTrajectory at = p;
  if (later.delay > 0) {
    at.hitting_point = later.state.segment<3>(0);
    at.hitting_velocity = later.state.segment<3>(3);
    at.hitting_spin = later.state.segment<3>(6);
    at.hitting_time = p.hitting_time + Duration::seconds(later.delay);
  }
  return at;
}

// A stroke target for `action` at the prediction's hitting point and time.
inline msg::StrokeTarget make_stroke_target(const msg::PredictedTrajectory& p, const ActionVector& action, double roll,
                                            double ball_radius, std::string note) {
  msg::StrokeTarget t;
  const RacketState r = racket_state_for(action, p.hitting_point, roll, ball_radius);
  t.valid = r.position.allFinite() && r.velocity.allFinite() && r.orientation.coeffs().allFinite();
  t.hitting_time = p.hitting_time;
  t.position = r.position;
  t.orientation = r.orientation;
  t.velocity = r.velocity;
  t.ball_velocity = p.hitting_velocity;
  t.ball_spin = p.hitting_spin;
  t.flight = p.flight;
  t.note = t.valid ? std::move(note) : "no stroke: non-finite racket state";
  return t;
}

inline msg::StrokeTarget invalid_stroke_target(const msg::PredictedTrajectory& p, std::string note) {
  msg::StrokeTarget t;
  t.valid = false;
  t.hitting_time = p.hitting_time;
  t.flight = p.flight;
  t.note = std::move(note);
  return t;
}

// The learner's view of a referee verdict. A stroke without racket contact (missed, or refused
// by the robot layer) is a failure. A hit counts as landed when the referee reports a landing:
// returned, or a non-zero landing point or error (topspin.StrokeOutcome has no explicit
// "landed" flag; a hit that never touched the table, e.g. long, comes with a zero landing
// point and is a failure).
inline StrokeResult result_from_outcome(const msg::StrokeOutcome& o) {
  StrokeResult r;
  r.note = o.note;
  const bool finite = o.landing_point.allFinite() && std::isfinite(o.height_halfway) && std::isfinite(o.error_to_target);
  const bool has_landing = o.returned || o.landing_point.squaredNorm() > 0 || o.error_to_target > 0;
  if (!o.hit || !finite || !has_landing) {
    r.status = StrokeStatus::kFailed;
    if (r.note.empty()) r.note = o.hit ? "hit without a landing" : "missed";
    return r;
  }
  r.status = StrokeStatus::kLanded;
  r.outcome = OutcomeVector(o.landing_point.x(), o.landing_point.y(), o.height_halfway);
  r.over_net = o.returned;
  r.on_opponent_half = o.returned;
  return r;
}

// A hit that never touched the table (the referee's "out": long or wide) has no landing point;
// its landing on the extended table plane (the one-step simulation's definition, docs/learning.md)
// is extrapolated from the ball's position at the hit and its velocity after it (the
// outcome's velocity_after) on a drag-free parabola to one ball radius above the
// table, and the height halfway from the same parabola. Drag would shorten the flight by some
// centimetres over 2-3 m: the outcome stays on the right side (long stays long), which is what the
// critic needs, instead of the failure pseudo-outcome "the ball stayed at the robot", which tells
// it the opposite for a ball hit too long. Nothing when the outcome carries no velocity_after.
inline std::optional<StrokeResult> extrapolated_out(const msg::StrokeOutcome& o, double ball_radius = 0.02,
                                                    double gravity = 9.81) {
  if (!o.hit || o.returned || o.landing_point.squaredNorm() > 0) return std::nullopt;
  if (!o.velocity_after) return std::nullopt;
  const Eigen::Vector3d v = *o.velocity_after;
  const Eigen::Vector3d p = o.ball_state_at_hit.head<3>();
  if (!v.allFinite() || !p.allFinite() || v.x() <= 0) return std::nullopt;
  // z(t) = p_z + v_z t - g t^2 / 2 = r, the positive root.
  const double c = p.z() - ball_radius;
  const double disc = v.z() * v.z() + 2.0 * gravity * c;
  if (disc < 0) return std::nullopt;
  const double t = (v.z() + std::sqrt(disc)) / gravity;
  if (!(t > 0) || !std::isfinite(t)) return std::nullopt;
  StrokeResult r;
  r.status = StrokeStatus::kLanded;
  const double th = 0.5 * t;
  r.outcome = OutcomeVector(p.x() + v.x() * t, p.y() + v.y() * t, p.z() + v.z() * th - 0.5 * gravity * th * th);
  r.over_net = false;
  r.on_opponent_half = false;
  r.note = "out: landing extrapolated from the velocity after the hit";
  return r;
}

// Goal pairs from the flat parameter list `goals` [x0, y0, x1, y1, ...], each on the opponent's
// half; each node that reads one runs it as a rule of its spec, so validation refuses bad goals.
inline std::vector<GoalVector> goals_from_param(const std::vector<double>& flat) {
  if (flat.empty() || flat.size() % 2 != 0)
    throw std::invalid_argument("parameter 'goals' must hold pairs x, y (got " + std::to_string(flat.size()) +
                                " numbers)");
  std::vector<GoalVector> g;
  for (std::size_t i = 0; i < flat.size(); i += 2) {
    const GoalVector v(flat[i], flat[i + 1]);
    if (!(v.x() > 1.37 && v.x() <= 2.74 && std::abs(v.y()) <= 0.7625))
      throw std::invalid_argument("parameter 'goals': (" + format_param_value(v.x()) + ", " +
                                  format_param_value(v.y()) + ") is not on the opponent's half (x in (1.37, 2.74], "
                                  "|y| <= 0.7625)");
    g.push_back(v);
  }
  return g;
}

// (deg, deg, m/s) parameter triple to an action (rad, rad, m/s).
inline ActionVector action_from_degrees(const std::vector<double>& v) {
  return ActionVector(deg_to_rad(v.at(0)), deg_to_rad(v.at(1)), v.at(2));
}

}  // namespace topspin::policy
