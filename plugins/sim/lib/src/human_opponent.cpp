#include "topspin/sim/human_opponent.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace topspin::sim {

const char* to_string(Drill drill) {
  switch (drill) {
    case Drill::kServe: return "serve";
    case Drill::kIPlay: return "i_play";
    case Drill::kVPlay: return "v_play";
    case Drill::kXPlay: return "x_play";
  }
  return "unknown";
}

std::optional<Drill> parse_drill(const std::string& name) {
  for (Drill d : {Drill::kServe, Drill::kIPlay, Drill::kVPlay, Drill::kXPlay}) {
    if (name == to_string(d)) return d;
  }
  return std::nullopt;
}

std::vector<Eigen::Vector2d> drill_goals(Drill drill) {
  switch (drill) {
    case Drill::kServe: return {Eigen::Vector2d(2.0, 0.0)};
    case Drill::kIPlay:
    case Drill::kVPlay: return {Eigen::Vector2d(2.4, 0.0)};
    case Drill::kXPlay: return {Eigen::Vector2d(2.2, -0.3), Eigen::Vector2d(2.2, 0.3)};
  }
  return {Eigen::Vector2d(2.4, 0.0)};
}

HumanOpponent::HumanOpponent(const HumanOpponentOptions& options)
    : options_(options), aimer_(options.physics, options.scene, options.aim), rng_(options.seed) {
  auto bad = [](const std::string& what) { throw std::invalid_argument("HumanOpponentOptions: " + what); };
  const auto& o = options_;
  auto prob = [](double p) { return std::isfinite(p) && p >= 0 && p <= 1; };
  auto nonneg = [](double x) { return std::isfinite(x) && x >= 0; };
  if (!prob(o.topspin_probability)) bad("topspin_probability must be in [0, 1]");
  if (!prob(o.success_probability)) bad("success_probability must be in [0, 1]");
  if (!(nonneg(o.topspin_min) && nonneg(o.topspin_max) && o.topspin_min <= o.topspin_max)) bad("topspin range");
  if (!(nonneg(o.backspin_min) && nonneg(o.backspin_max) && o.backspin_min <= o.backspin_max)) bad("backspin range");
  if (!(nonneg(o.serve_spin_min) && nonneg(o.serve_spin_max) && o.serve_spin_min <= o.serve_spin_max)) bad("serve spin range");
  for (double s : {o.sidespin_sigma, o.corkscrew_sigma, o.speed_sigma, o.depth_sigma, o.lateral_sigma,
                   o.execution_elevation_sigma, o.execution_yaw_sigma, o.execution_speed_sigma,
                   o.serve_position_sigma, o.serve_pause, o.side_offset}) {
    if (!nonneg(s)) bad("sigmas, side_offset and serve_pause must be finite and >= 0");
  }
  for (double v : {o.topspin_speed, o.backspin_speed, o.serve_speed, o.reach_half_width}) {
    if (!(std::isfinite(v) && v > 0)) bad("speeds and reach_half_width must be > 0");
  }
  if (!o.serve_position.allFinite() || !o.serve_target.allFinite()) bad("serve position and target must be finite");
  if (!(o.serve_target.x() < o.scene.table.net_x)) bad("serve_target must lie on the robot's half");
  if (!(std::isfinite(o.depth) && o.depth > 0 && o.depth < o.scene.table.net_x)) bad("depth must be in (0, net_x)");
  if (o.max_serves < 0) bad("max_serves must be >= 0");
}

std::pair<bool, SpinSpec> HumanOpponent::draw_spin(double min_top, double max_top, double min_back,
                                                   double max_back) {
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  std::normal_distribution<double> n01(0.0, 1.0);
  const bool top = u01(rng_) < options_.topspin_probability;
  SpinSpec s;
  s.topspin = top ? min_top + (max_top - min_top) * u01(rng_) : -(min_back + (max_back - min_back) * u01(rng_));
  s.sidespin = options_.sidespin_sigma * n01(rng_);
  s.corkscrew = options_.corkscrew_sigma * n01(rng_);
  return {top, s};
}

std::optional<LaunchEvent> HumanOpponent::execute(const Eigen::Vector3d& start, double speed, const SpinSpec& spin,
                                                  const Eigen::Vector2d& target, BouncePlan plan, double t) {
  AimRequest req;
  req.start = start;
  req.spin = spin;
  req.target = target;
  req.plan = plan;
  AimResult aimed;
  std::string reason;
  for (double f : {1.0, 0.9, 1.1, 0.8, 1.2, 0.7, 1.35}) {
    req.speed = speed * f;
    aimed = aimer_.aim(req);
    if (aimed.ok) break;
    if (reason.empty()) reason = aimed.reason;
  }
  if (!aimed.ok) {
    last_miss_ = "aim: " + reason;
    return std::nullopt;
  }
  // Execution error: turn the intended velocity in elevation and yaw, scale its speed.
  std::normal_distribution<double> n01(0.0, 1.0);
  Eigen::Vector3d v = aimed.velocity;
  const Eigen::Vector3d horizontal(v.x(), v.y(), 0.0);
  if (horizontal.norm() > 1e-9) {
    const Eigen::Vector3d pitch_axis = Eigen::Vector3d::UnitZ().cross(horizontal).normalized();
    v = Eigen::AngleAxisd(options_.execution_elevation_sigma * n01(rng_), pitch_axis) * v;
  }
  const double yaw = options_.execution_yaw_sigma * n01(rng_);
  v = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) * v;
  v *= std::max(0.2, 1.0 + options_.execution_speed_sigma * n01(rng_));
  LaunchEvent e;
  e.t = t;
  e.position = start;
  e.velocity = v;
  e.spin = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) * aimed.spin;
  last_miss_.clear();
  return e;
}

std::optional<LaunchEvent> HumanOpponent::next_ball(double earliest) {
  if (options_.max_serves > 0 && serves_ >= options_.max_serves) return std::nullopt;
  if (!std::isfinite(earliest)) return std::nullopt;
  std::normal_distribution<double> n01(0.0, 1.0);
  stroke_in_rally_ = 0;
  side_ = 1;
  // A serve is retried (a real player simply serves again) until one can be aimed.
  for (int attempt = 0; attempt < 8; ++attempt) {
    const Eigen::Vector3d start =
        options_.serve_position + options_.serve_position_sigma * Eigen::Vector3d(n01(rng_), n01(rng_), n01(rng_));
    const auto [top, spin] = draw_spin(options_.serve_spin_min, options_.serve_spin_max, options_.serve_spin_min,
                                       options_.serve_spin_max);
    const Eigen::Vector2d target =
        options_.serve_target + Eigen::Vector2d(options_.depth_sigma * n01(rng_), options_.lateral_sigma * n01(rng_));
    auto e = execute(start, options_.serve_speed, spin, target, BouncePlan::kServe, earliest + options_.serve_pause);
    if (e) {
      e->kind = LaunchKind::kServe;
      e->label = std::string(to_string(options_.drill)) + ":serve:" + (top ? "topspin" : "backspin");
      e->spin_class = top ? "topspin" : "backspin";
      ++serves_;
      return e;
    }
  }
  return std::nullopt;
}

Eigen::Vector2d HumanOpponent::placement(const domain::BallState& ball) {
  std::normal_distribution<double> n01(0.0, 1.0);
  Eigen::Vector2d p(options_.depth, 0.0);
  switch (options_.drill) {
    case Drill::kServe:
    case Drill::kIPlay: break;
    case Drill::kVPlay:
      p.y() = side_ * options_.side_offset;
      side_ = -side_;
      break;
    case Drill::kXPlay: {
      // Down the line: to the side of the table the ball came to the player on.
      int side = side_;
      if (std::abs(ball.position.y()) > 0.1) side = ball.position.y() > 0 ? 1 : -1;
      p.y() = side * options_.side_offset;
      side_ = -side;
      break;
    }
  }
  p += Eigen::Vector2d(options_.depth_sigma * n01(rng_), options_.lateral_sigma * n01(rng_));
  const auto& table = options_.scene.table;
  p.x() = std::clamp(p.x(), 0.10, table.net_x - 0.15);
  p.y() = std::clamp(p.y(), -table.half_width() + 0.06, table.half_width() - 0.06);
  return p;
}

std::optional<LaunchEvent> HumanOpponent::play_back(const domain::BallState& ball) {
  if (!plays_back()) {
    last_miss_ = "drill without rally";
    return std::nullopt;
  }
  if (!ball.is_finite()) {
    last_miss_ = "non-finite ball";
    return std::nullopt;
  }
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  std::normal_distribution<double> n01(0.0, 1.0);
  if (std::abs(ball.position.y()) > options_.reach_half_width) {
    last_miss_ = "out of reach";
    return std::nullopt;
  }
  if (u01(rng_) >= options_.success_probability) {
    last_miss_ = "success draw";
    return std::nullopt;
  }
  ++stroke_in_rally_;
  const Eigen::Vector2d target = placement(ball);
  const auto [top, spin] =
      draw_spin(options_.topspin_min, options_.topspin_max, options_.backspin_min, options_.backspin_max);
  const double speed =
      std::max(1.5, (top ? options_.topspin_speed : options_.backspin_speed) + options_.speed_sigma * n01(rng_));
  auto e = execute(ball.position, speed, spin, target, BouncePlan::kDirect, ball.t);
  if (!e) return std::nullopt;
  e->kind = LaunchKind::kRallyStroke;
  e->label = std::string(to_string(options_.drill)) + ":stroke" + std::to_string(stroke_in_rally_) + ":" +
             (top ? "topspin" : "backspin");
  e->spin_class = top ? "topspin" : "backspin";
  return e;
}

}  // namespace topspin::sim
