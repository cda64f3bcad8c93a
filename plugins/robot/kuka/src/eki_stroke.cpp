// Approximate-PTP stroke strategy; see eki_stroke.h.
#include "topspin/kuka/eki_stroke.h"

#include <cmath>
#include <algorithm>
#include <limits>
#include <stdexcept>

namespace topspin::kuka {

void ApproxPtpOptions::validate() const {
  auto bad = [](const std::string& m) { throw std::invalid_argument("ApproxPtpOptions: " + m); };
  if (!(first_guess_lead_s > stroke_lead_s)) bad("first_guess_lead_s must exceed stroke_lead_s");
  if (!(stroke_lead_s > 0)) bad("stroke_lead_s must be > 0");
  if (max_corrections < 0 || max_corrections > 100) bad("max_corrections must be in [0, 100]");
  if (!(min_correction_m >= 0)) bad("min_correction_m must be >= 0");
  if (!(preparation_time_s >= 0) || !(before_time_s >= 0) || !(after_time_s >= 0)) bad("times must be >= 0");
  if (!(min_offset_m > 0)) bad("min_offset_m must be > 0");
}

ApproxPtpStrategy::ApproxPtpStrategy(ApproxPtpOptions options) : options_(options) { options_.validate(); }

void ApproxPtpStrategy::reset() {
  phase_ = StrokePhase::kIdle;
  corrections_ = 0;
}

StrokeRefusal ApproxPtpStrategy::check(const StrokeRequest& r, std::string* why) const {
  auto refuse = [why](StrokeRefusal kind, std::string text) {
    *why = std::move(text);
    return kind;
  };
  if (!std::isfinite(r.time_s) || !std::isfinite(r.hit_time_s)) return refuse(StrokeRefusal::kNotFinite, "time is not finite");
  if (!r.racket_pose.matrix().allFinite())
    return refuse(StrokeRefusal::kNotFinite, "racket pose contains NaN or infinity");
  if (!r.racket_velocity.allFinite()) return refuse(StrokeRefusal::kNotFinite, "racket velocity contains NaN or infinity");
  if (r.hit_time_s <= r.time_s) return refuse(StrokeRefusal::kHitTimePassed, "the hitting time has passed");
  for (const Eigen::Isometry3d& p : stroke_poses(r)) {
    const Eigen::Vector3d x = p.translation();
    if (x.x() >= 0 && x.x() <= options_.table_length && std::abs(x.y()) <= options_.table_half_width &&
        x.z() < options_.table_clearance_m) {
      return refuse(StrokeRefusal::kInsideTable, "racket target (" + std::to_string(x.x()) + ", " + std::to_string(x.y()) +
                                                     ", " + std::to_string(x.z()) + ") m is inside the table");
    }
  }
  return StrokeRefusal::kNone;
}

std::vector<Eigen::Isometry3d> ApproxPtpStrategy::stroke_poses(const StrokeRequest& r) const {
  const double speed = r.racket_velocity.norm();
  const Eigen::Vector3d dir = speed > 1e-9 ? Eigen::Vector3d(r.racket_velocity / speed) : Eigen::Vector3d::UnitX();
  auto shifted = [&](double d) {
    Eigen::Isometry3d p = r.racket_pose;
    p.translation() += d * dir;
    return p;
  };
  if (options_.heuristic == VelocityHeuristic::kPreparationAndHit) {
    const double back = std::max(options_.min_offset_m, speed * options_.preparation_time_s);
    return {shifted(-back), r.racket_pose};
  }
  const double before = std::max(options_.min_offset_m, speed * options_.before_time_s);
  const double after = std::max(options_.min_offset_m, speed * options_.after_time_s);
  return {shifted(-before), shifted(after)};
}

Eigen::Isometry3d ApproxPtpStrategy::guess_pose(const StrokeRequest& r) const { return stroke_poses(r).front(); }

StrokeDecision ApproxPtpStrategy::update(const StrokeRequest& r) {
  StrokeDecision d;
  std::string problem;
  d.refusal = check(r, &problem);
  if (d.refusal != StrokeRefusal::kNone) {
    d.refused = true;
    d.reason = "refused: " + problem;
    return d;
  }
  const double lead = r.hit_time_s - r.time_s;
  auto send_stroke = [&]() {
    d.send = true;
    d.poses = stroke_poses(r);
    d.approximate = {true, false};
    d.reason = "stroke";
    phase_ = StrokePhase::kStrokeSent;
  };
  switch (phase_) {
    case StrokePhase::kIdle:
      if (lead <= options_.stroke_lead_s) {
        send_stroke();
        d.reason = "stroke (prediction came too late for a guess)";
      } else if (lead <= options_.first_guess_lead_s) {
        d.send = true;
        d.poses = {guess_pose(r)};
        d.approximate = {true};
        d.reason = "first guess";
        last_sent_ = d.poses[0].translation();
        phase_ = StrokePhase::kApproaching;
      } else {
        d.reason = "waiting: " + std::to_string(lead) + " s before the hit";
      }
      break;
    case StrokePhase::kApproaching: {
      if (lead <= options_.stroke_lead_s) {
        send_stroke();
        break;
      }
      const Eigen::Isometry3d g = guess_pose(r);
      const double moved = (g.translation() - last_sent_).norm();
      if (corrections_ >= options_.max_corrections) {
        d.reason = "no corrections left";
      } else if (moved < options_.min_correction_m) {
        d.reason = "guess moved only " + std::to_string(moved) + " m";
      } else {
        d.send = true;
        d.poses = {g};
        d.approximate = {true};
        d.reason = "correction " + std::to_string(corrections_ + 1);
        last_sent_ = g.translation();
        ++corrections_;
      }
      break;
    }
    case StrokePhase::kStrokeSent:
      d.reason = "stroke already sent";
      break;
  }
  return d;
}

std::optional<std::vector<EkiJointTarget>> to_joint_targets(const domain::RobotModel& model,
                                                            const std::vector<Eigen::Isometry3d>& poses,
                                                            const std::vector<bool>& approximate,
                                                            const JointVector& q_near, std::string* why) {
  if (poses.size() != approximate.size()) {
    if (why) *why = "poses and approximation flags differ in number";
    return std::nullopt;
  }
  std::vector<EkiJointTarget> out;
  JointVector near = q_near;
  for (std::size_t i = 0; i < poses.size(); ++i) {
    const domain::IkSolution ik = model.inverse_nearest(poses[i], near);
    if (!ik.ok) {
      if (why) *why = "pose " + std::to_string(i + 1) + ": " + ik.message;
      return std::nullopt;
    }
    EkiJointTarget t;
    t.q = ik.q;
    t.approximate = approximate[i];
    out.push_back(t);
    near = ik.q;
  }
  return out;
}

}  // namespace topspin::kuka

namespace topspin::kuka {
namespace {

double wire_percent(double p) { return std::round(p * 100.0) / 100.0; }  // two decimals, as encoded

// Optimisation variables of a command: per target its joints (6) and its PTP velocity percent.
Eigen::VectorXd to_vars(const std::vector<EkiJointTarget>& t) {
  Eigen::VectorXd x(7 * static_cast<int>(t.size()));
  for (std::size_t i = 0; i < t.size(); ++i) {
    x.segment<6>(7 * static_cast<int>(i)) = t[i].q;
    x[7 * static_cast<int>(i) + 6] = t[i].velocity_percent;
  }
  return x;
}

// The racket state at `time_s` predicted for `targets` sent now, by linear interpolation between
// the two cycles around it; false when the model's samples do not reach it.
struct RacketAtHit {
  JointVector q = JointVector::Zero();
  JointVector qd = JointVector::Zero();
  std::vector<EkiModelSample> samples;
};
bool predict_at(const EkiMotionModel& model, double now_s, double time_s, const std::vector<EkiJointTarget>& targets,
                RacketAtHit& out) {
  EkiMotionModel m = model;
  m.command(now_s, to_program_targets(targets));
  out.samples = m.run_until(time_s + m.options().cycle_s);
  const std::vector<EkiModelSample>& s = out.samples;
  for (std::size_t i = 1; i < s.size(); ++i) {
    if (s[i].time_s >= time_s) {
      const double span = s[i].time_s - s[i - 1].time_s;
      const double w = span > 0 ? std::clamp((time_s - s[i - 1].time_s) / span, 0.0, 1.0) : 1.0;
      out.q = (1 - w) * s[i - 1].actual + w * s[i].actual;
      out.qd = (1 - w) * s[i - 1].actual_velocity + w * s[i].actual_velocity;
      return true;
    }
  }
  return false;
}

// The part of a position error across the ball's path relative to the racket (the direction of
// ball velocity minus the wanted racket velocity); all of it when the request carries no ball
// velocity.
Eigen::Vector3d across_ball_path(const Eigen::Vector3d& error, const StrokeRequest& r) {
  if (r.ball_velocity.squaredNorm() == 0) return error;
  const Eigen::Vector3d w = r.ball_velocity - r.racket_velocity;
  const double n = w.norm();
  if (!(n > 1e-6)) return error;
  const Eigen::Vector3d u = w / n;
  return error - error.dot(u) * u;
}

}  // namespace

StrokeRequest later_along_ball_path(const StrokeRequest& r, double dt, const Eigen::Vector3d& gravity) {
  StrokeRequest out = r;
  out.hit_time_s = r.hit_time_s + dt;
  out.racket_pose.translation() = r.racket_pose.translation() + r.ball_velocity * dt + 0.5 * gravity * dt * dt;
  out.ball_velocity = r.ball_velocity + gravity * dt;
  return out;
}

std::vector<PtpProgramTarget> to_program_targets(const std::vector<EkiJointTarget>& t) {
  std::vector<PtpProgramTarget> out;
  for (std::size_t i = 0; i < t.size(); ++i) {
    out.push_back(PtpProgramTarget{t[i].q, t[i].approximate, wire_percent(t[i].velocity_percent) / 100.0,
                                   wire_percent(t[i].acceleration_percent) / 100.0, 0, i + 1 == t.size()});
  }
  return out;
}

void EkiStrokeOptimizerOptions::validate() const {
  auto bad = [](const std::string& m) { throw std::invalid_argument("EkiStrokeOptimizerOptions: " + m); };
  if (!(position_scale_m > 0) || !(velocity_scale_mps > 0) || !(normal_scale_rad > 0) || !(roll_scale_rad > 0) ||
      !(regularization_scale_rad > 0))
    bad("residual scales must be > 0");
  if (max_iterations < 0 || max_iterations > 1000) bad("max_iterations must be in [0, 1000]");
  if (!(min_velocity_percent >= 1 && min_velocity_percent <= 100)) bad("min_velocity_percent must be in [1, 100]");
  if (!(position_margin_rad >= 0)) bad("position_margin_rad must be >= 0");
  if (!(accept_position_m > 0) || !(accept_velocity_mps > 0) || !(accept_normal_rad > 0)) bad("acceptance thresholds must be > 0");
  for (const auto& [b, a] : start_offsets_s)
    if (!(b >= 0 && b <= 1 && a >= 0 && a <= 1)) bad("start_offsets_s must lie in [0, 1] s");
}

EkiStrokeOptimizer::EkiStrokeOptimizer(const domain::RobotModel& robot, EkiStrokeOptimizerOptions options,
                                       CollisionPredicate collides)
    : robot_(robot), options_(options), collides_(std::move(collides)) {
  options_.validate();
}

EkiStrokePrediction EkiStrokeOptimizer::predict(const EkiMotionModel& model, const StrokeRequest& r,
                                                const std::vector<EkiJointTarget>& targets) const {
  EkiStrokePrediction p;
  RacketAtHit at;
  if (!predict_at(model, r.time_s, r.hit_time_s, targets, at)) {
    p.position_error_m = p.across_path_error_m = p.velocity_error_mps = p.normal_error_rad =
        std::numeric_limits<double>::infinity();
    return p;
  }
  const Eigen::Isometry3d pose = robot_.tool_in_table(at.q);
  const Eigen::Vector3d v = (robot_.tool_jacobian_in_table(at.q) * at.qd).head<3>();
  const Eigen::Vector3d error = pose.translation() - r.racket_pose.translation();
  p.position_error_m = error.norm();
  p.across_path_error_m = across_ball_path(error, r).norm();
  p.velocity_error_mps = (v - r.racket_velocity).norm();
  const Eigen::Vector3d n = pose.linear().col(0), nt = r.racket_pose.linear().col(0);  // tool x = face normal
  p.normal_error_rad = std::acos(std::clamp(n.dot(nt), -1.0, 1.0));
  if (collides_) {
    // The predicted path up to the hit, and the targets themselves (the controller goes on to the
    // last one after the hit, and the client refuses a target in collision).
    for (const EkiModelSample& s : at.samples) {
      if (collides_(s.actual, &p.collision)) {
        p.collides = true;
        break;
      }
    }
    for (std::size_t i = 0; i < targets.size() && !p.collides; ++i) p.collides = collides_(targets[i].q, &p.collision);
  }
  return p;
}

EkiStrokePlan EkiStrokeOptimizer::plan(const EkiMotionModel& model, const StrokeRequest& r,
                                       const std::vector<EkiJointTarget>& initial) const {
  EkiStrokePlan out;
  out.targets = initial;
  if (initial.empty() || initial.size() > 2) throw std::invalid_argument("EkiStrokeOptimizer::plan: a stroke has one or two targets");
  out.initial = predict(model, r, initial);
  const int n = static_cast<int>(initial.size());
  const int nv = 7 * n;
  const domain::JointLimits& lim = robot_.limits();
  const Eigen::VectorXd x0 = to_vars(initial);
  auto clamp_vars = [&](Eigen::VectorXd x) {
    for (int k = 0; k < n; ++k) {
      for (int i = 0; i < 6; ++i) {
        x[7 * k + i] = std::clamp(x[7 * k + i], lim.position_min[i] + options_.position_margin_rad,
                                  lim.position_max[i] - options_.position_margin_rad);
      }
      x[7 * k + 6] = std::clamp(x[7 * k + 6], options_.min_velocity_percent, 100.0);
    }
    return x;
  };
  auto targets_of = [&](const Eigen::VectorXd& x) {
    std::vector<EkiJointTarget> t = initial;
    for (int k = 0; k < n; ++k) {
      t[static_cast<std::size_t>(k)].q = x.segment<6>(7 * k);
      t[static_cast<std::size_t>(k)].velocity_percent = wire_percent(x[7 * k + 6]);
    }
    return t;
  };
  const Eigen::Matrix3d Rt = r.racket_pose.linear();
  // Residuals: position (3), velocity (3), orientation in the target's tool frame (3: roll about
  // the normal, then the two tilts of the normal), regularisation of the joints toward the start.
  const int nr = 9 + 6 * n;
  auto residual = [&](const Eigen::VectorXd& x, Eigen::VectorXd& f) {
    RacketAtHit at;
    if (!predict_at(model, r.time_s, r.hit_time_s, targets_of(x), at)) return false;
    const Eigen::Isometry3d pose = robot_.tool_in_table(at.q);
    const Eigen::Vector3d v = (robot_.tool_jacobian_in_table(at.q) * at.qd).head<3>();
    f.resize(nr);
    f.segment<3>(0) = (pose.translation() - r.racket_pose.translation()) / options_.position_scale_m;
    f.segment<3>(3) = (v - r.racket_velocity) / options_.velocity_scale_mps;
    const Eigen::AngleAxisd e(Rt.transpose() * pose.linear());
    const Eigen::Vector3d w = e.angle() * e.axis();
    f[6] = w.x() / options_.roll_scale_rad;
    f[7] = w.y() / options_.normal_scale_rad;
    f[8] = w.z() / options_.normal_scale_rad;
    for (int k = 0; k < n; ++k) f.segment<6>(9 + 6 * k) = (x.segment<6>(7 * k) - x0.segment<6>(7 * k)) / options_.regularization_scale_rad;
    return f.allFinite();
  };
  // Levenberg-Marquardt from one start; returns the cost reached (infinite when it cannot predict).
  auto solve = [&](Eigen::VectorXd& x, int& iterations) {
    x = clamp_vars(x);
    Eigen::VectorXd f;
    if (!residual(x, f)) return std::numeric_limits<double>::infinity();
    double cost = f.squaredNorm();
    double lambda = 1e-2;
    Eigen::MatrixXd J(nr, nv);
    for (int it = 0; it < options_.max_iterations; ++it) {
      ++iterations;
      for (int j = 0; j < nv; ++j) {
        Eigen::VectorXd xp = x;
        const double h = j % 7 < 6 ? 1e-4 : 0.5;  // rad; velocity percent
        xp[j] += h;
        xp = clamp_vars(xp);
        if (xp[j] == x[j]) {  // at the upper bound: the backward difference
          xp[j] -= h;
          xp = clamp_vars(xp);
        }
        const double dh = xp[j] - x[j];
        Eigen::VectorXd fp;
        if (dh == 0 || !residual(xp, fp)) {
          J.col(j).setZero();
          continue;
        }
        J.col(j) = (fp - f) / dh;
      }
      const Eigen::MatrixXd H = J.transpose() * J;
      const Eigen::VectorXd g = J.transpose() * f;
      bool stepped = false;
      for (int tries = 0; tries < 8 && !stepped; ++tries) {
        Eigen::MatrixXd A = H;
        A.diagonal() += lambda * (H.diagonal().array() + 1e-9).matrix();
        const Eigen::VectorXd xn = clamp_vars(x + A.ldlt().solve(-g));
        Eigen::VectorXd fn;
        if (residual(xn, fn) && fn.squaredNorm() < cost) {
          x = xn;
          f = fn;
          cost = fn.squaredNorm();
          lambda = std::max(lambda * 0.3, 1e-7);
          stepped = true;
        } else {
          lambda *= 10;
        }
      }
      if (!stepped) break;
    }
    return cost;
  };
  auto good = [&](const EkiStrokePrediction& p) { return acceptable(p); };
  // Starts: the given targets; for a two-target stroke also poses before and after the hitting
  // point at other distances along the wanted velocity (the optimum's basin depends on where the
  // blend happens).
  std::vector<Eigen::VectorXd> starts = {x0};
  const double speed = r.racket_velocity.norm();
  const Eigen::Vector3d dir = speed > 1e-9 ? Eigen::Vector3d(r.racket_velocity / speed) : Eigen::Vector3d::UnitX();
  if (n == 2) {
    for (const auto& [before, after] : options_.start_offsets_s) {
      Eigen::Isometry3d p1 = r.racket_pose, p2 = r.racket_pose;
      p1.translation() -= std::max(0.03, speed * before) * dir;
      p2.translation() += std::max(0.03, speed * after) * dir;
      const domain::IkSolution a = robot_.inverse_nearest(p1, initial[0].q);
      if (!a.ok) continue;
      const domain::IkSolution b = robot_.inverse_nearest(p2, a.q);
      if (!b.ok) continue;
      Eigen::VectorXd x = x0;
      x.segment<6>(0) = a.q;
      x.segment<6>(7) = b.q;
      starts.push_back(x);
    }
  }
  double best_cost = std::numeric_limits<double>::infinity();
  Eigen::VectorXd x = x0;
  for (const Eigen::VectorXd& start : starts) {
    Eigen::VectorXd xs = start;
    const double c = solve(xs, out.iterations);
    if (c < best_cost) {
      best_cost = c;
      x = xs;
    }
    ++out.starts;
    if (std::isfinite(c) && good(predict(model, r, targets_of(x)))) break;
  }
  out.targets = targets_of(x);
  out.predicted = predict(model, r, out.targets);
  out.accepted = good(out.predicted);
  return out;
}

bool EkiStrokeOptimizer::acceptable(const EkiStrokePrediction& p) const {
  return !p.collides && p.position_error_m <= options_.accept_position_m && p.velocity_error_mps <= options_.accept_velocity_mps &&
         p.normal_error_rad <= options_.accept_normal_rad;
}

double EkiStrokeOptimizer::score(const EkiStrokePrediction& p) const {
  return p.position_error_m / options_.accept_position_m + p.velocity_error_mps / options_.accept_velocity_mps +
         p.normal_error_rad / options_.accept_normal_rad + (p.collides ? 100.0 : 0.0);
}

std::optional<EkiStrike> EkiStrokeOptimizer::strike(const StrokeRequest& r, const JointVector& q_near, double margin_s) const {
  const domain::IkSolution hit = robot_.inverse_nearest(r.racket_pose, q_near);
  if (!hit.ok) return std::nullopt;
  Eigen::Matrix<double, 6, 1> twist;
  twist << r.racket_velocity, Eigen::Vector3d::Zero();
  const Eigen::Matrix<double, 6, 6> J = robot_.tool_jacobian_in_table(hit.q);
  Eigen::FullPivLU<Eigen::Matrix<double, 6, 6>> lu(J);
  if (lu.rank() < 6) return std::nullopt;  // singular at the hitting point
  const JointVector qd = lu.solve(twist);
  if (!qd.allFinite()) return std::nullopt;
  const domain::JointLimits& lim = robot_.limits();
  // Along the joint-space line q_hit + s qd the racket moves with the wanted velocity at ds/dt = 1.
  // PTP reaches that on its leading axis with the velocity percent below, after accelerating over
  // 1 / (2 a_s) of s; the preparation pose lies that far back plus a margin of cruising.
  double fraction = 0, a_s = std::numeric_limits<double>::infinity();
  for (int i = 0; i < 6; ++i) {
    if (std::abs(qd[i]) < 1e-9) continue;
    fraction = std::max(fraction, std::abs(qd[i]) / lim.velocity_max[i]);
    a_s = std::min(a_s, lim.acceleration_max[i] / std::abs(qd[i]));
  }
  if (!(fraction > 0) || !std::isfinite(a_s)) return std::nullopt;
  const double ramp = 0.5 / a_s;
  auto usable = [&](const JointVector& q) {
    for (int i = 0; i < 6; ++i) {
      if (q[i] < lim.position_min[i] + options_.position_margin_rad || q[i] > lim.position_max[i] - options_.position_margin_rad) return false;
    }
    return !(collides_ && collides_(q, nullptr));
  };
  // The full distances first; near an obstacle or a limit shorter ones (the racket then reaches
  // less than the wanted speed, which the optimisation on the model partly recovers).
  for (const double scale : {1.0, 0.6, 0.3}) {
    EkiStrike out;
    out.preparation.q = hit.q - scale * (ramp + margin_s) * qd;
    out.preparation.approximate = true;
    out.through.q = hit.q + scale * (ramp + margin_s) * qd;
    out.through.approximate = false;
    out.through.velocity_percent = wire_percent(std::clamp(100.0 * fraction, options_.min_velocity_percent, 100.0));
    out.hit_q = hit.q;
    if (usable(out.preparation.q) && usable(out.through.q)) return out;
  }
  return std::nullopt;
}

double EkiStrokeOptimizer::pass_time(const EkiMotionModel& model, const StrokeRequest& r, const std::vector<EkiJointTarget>& targets,
                                     double horizon_s) const {
  EkiMotionModel m = model;
  m.command(r.time_s, to_program_targets(targets));
  const std::vector<EkiModelSample> s = m.run_until(r.time_s + horizon_s);
  double best = std::numeric_limits<double>::infinity(), when = best;
  for (const EkiModelSample& x : s) {
    const double d = (robot_.tool_in_table(x.actual).translation() - r.racket_pose.translation()).norm();
    if (d < best) {
      best = d;
      when = x.time_s;
    }
  }
  return when;
}

}  // namespace topspin::kuka
