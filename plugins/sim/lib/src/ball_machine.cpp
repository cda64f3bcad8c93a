#include "topspin/sim/ball_machine.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

namespace topspin::sim {

namespace {

const char* type_name(SpinType t) {
  switch (t) {
    case SpinType::kBackspin: return "backspin";
    case SpinType::kSidespin: return "sidespin";
    case SpinType::kTopspin: return "topspin";
  }
  return "?";
}

const char* level_name(SpinLevel l) {
  switch (l) {
    case SpinLevel::kLow: return "low";
    case SpinLevel::kMedium: return "medium";
    case SpinLevel::kHigh: return "high";
  }
  return "?";
}

// A random unit vector perpendicular to `axis` (unit).
Eigen::Vector3d any_perpendicular(const Eigen::Vector3d& axis, std::mt19937_64& rng) {
  Eigen::Vector3d a = std::abs(axis.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  const Eigen::Vector3d e1 = axis.cross(a).normalized();
  const Eigen::Vector3d e2 = axis.cross(e1);
  std::uniform_real_distribution<double> phi(0.0, 2.0 * std::numbers::pi);
  const double p = phi(rng);
  return std::cos(p) * e1 + std::sin(p) * e2;
}

double yaw_of(const Eigen::Vector3d& v) {
  // Yaw relative to -x: 0 for a ball flying along -x, positive toward +y.
  return std::atan2(v.y(), -v.x());
}

}  // namespace

std::string to_string(const MachineSetting& s) { return std::string(type_name(s.type)) + "_" + level_name(s.level); }

std::optional<MachineSetting> parse_machine_setting(const std::string& name) {
  for (const auto& s : all_machine_settings()) {
    if (to_string(s) == name) return s;
  }
  return std::nullopt;
}

std::array<MachineSetting, 9> all_machine_settings() {
  std::array<MachineSetting, 9> out;
  int i = 0;
  for (SpinType t : {SpinType::kBackspin, SpinType::kSidespin, SpinType::kTopspin}) {
    for (SpinLevel l : {SpinLevel::kLow, SpinLevel::kMedium, SpinLevel::kHigh}) out[i++] = MachineSetting{t, l};
  }
  return out;
}

double rev_s_to_rad_s(double rev_per_s) { return 2.0 * std::numbers::pi * rev_per_s; }

SettingNominal machine_setting_nominal(const MachineSetting& s) {
  // Dissertation Table 4.5 (rev/s): x corkscrew, y top/backspin, z sidespin.
  static constexpr double kSpin[3][3][3] = {
      {{2.6, 15.5, -5.0}, {3.2, 19.8, -2.5}, {3.1, 20.1, -2.4}},       // backspin low, medium, high
      {{2.6, -4.7, -15.2}, {9.2, -7.5, -30.1}, {12.4, -9.0, -31.5}},   // sidespin
      {{0.0, -19.2, -7.2}, {-0.5, -25.1, -6.9}, {-5.5, -28.9, -6.1}},  // topspin
  };
  static constexpr double kSpeed[3][3] = {{5.5, 6.3, 7.0}, {5.8, 6.8, 7.5}, {6.5, 7.5, 8.5}};
  const int t = static_cast<int>(s.type);
  const int l = static_cast<int>(s.level);
  SettingNominal n;
  n.spin = Eigen::Vector3d(rev_s_to_rad_s(kSpin[t][l][0]), rev_s_to_rad_s(kSpin[t][l][1]),
                           rev_s_to_rad_s(kSpin[t][l][2]));
  n.speed = kSpeed[t][l];
  return n;
}

BallMachine::BallMachine(const BallMachineOptions& options) : options_(options), rng_(options.seed) {
  auto bad = [](const std::string& what) { throw std::invalid_argument("BallMachineOptions: " + what); };
  const auto& o = options_;
  if (!o.head_position.allFinite()) bad("head_position must be finite");
  if (!o.target.allFinite()) bad("target must be finite");
  if (!(std::isfinite(o.start_time))) bad("start_time must be finite");
  if (!(std::isfinite(o.period) && o.period > 0)) bad("period must be > 0");
  if (o.max_balls < 0) bad("max_balls must be >= 0");
  if (!(std::isfinite(o.oscillation_half_width) && o.oscillation_half_width >= 0)) bad("oscillation_half_width must be >= 0");
  if (!(std::isfinite(o.oscillation_period) && o.oscillation_period > 0)) bad("oscillation_period must be > 0");
  for (double s : {o.speed_sigma, o.spin_sigma, o.spin_axis_sigma, o.direction_sigma, o.position_sigma}) {
    if (!(std::isfinite(s) && s >= 0)) bad("variation sigmas must be finite and >= 0");
  }
  nominal_ = machine_setting_nominal(o.setting);
  if (o.speed) {
    if (!(std::isfinite(*o.speed) && *o.speed > 0)) bad("speed must be > 0");
    nominal_.speed = *o.speed;
  }
  if (!(o.target.x() < o.scene.table.net_x)) bad("target must lie on the robot's half (x < net_x)");

  const Aimer aimer(o.physics, o.scene, o.aim);
  // The spin is fixed to the head: express it relative to the head direction (along -x).
  const SpinSpec spin_rel = SpinSpec::from_vector(nominal_.spin, Eigen::Vector3d(-1.0, 0.0, 0.0));
  auto solve = [&](const Eigen::Vector2d& target) {
    AimRequest req;
    req.start = o.head_position;
    req.speed = nominal_.speed;
    req.spin = spin_rel;
    req.target = target;
    req.plan = BouncePlan::kDirect;
    const AimResult res = aimer.aim(req);
    if (!res.ok) {
      bad("cannot aim the " + to_string(o.setting) + " ball at (" + std::to_string(target.x()) + ", " +
          std::to_string(target.y()) + "): " + res.reason);
    }
    return res;
  };
  const AimResult center = solve(o.target);
  elevation_ = std::asin(std::clamp(center.velocity.z() / center.velocity.norm(), -1.0, 1.0));
  yaw_center_ = yaw_of(center.velocity);
  yaw_left_ = yaw_right_ = yaw_center_;
  if (o.placement == MachinePlacement::kOscillating && o.oscillation_half_width > 0) {
    yaw_left_ = yaw_of(solve(o.target - Eigen::Vector2d(0.0, o.oscillation_half_width)).velocity);
    yaw_right_ = yaw_of(solve(o.target + Eigen::Vector2d(0.0, o.oscillation_half_width)).velocity);
  }
}

double BallMachine::yaw_at(double t) const {
  if (options_.placement != MachinePlacement::kOscillating) return yaw_center_;
  // Triangle wave: centre -> right -> centre -> left -> centre over one period.
  double phase = std::fmod((t - options_.start_time) / options_.oscillation_period, 1.0);
  if (phase < 0) phase += 1.0;
  double u;  // in [-1, 1]
  if (phase < 0.25) u = 4 * phase;
  else if (phase < 0.75) u = 2 - 4 * phase;
  else u = 4 * phase - 4;
  return u >= 0 ? yaw_center_ + u * (yaw_right_ - yaw_center_) : yaw_center_ + (-u) * (yaw_left_ - yaw_center_);
}

std::optional<LaunchEvent> BallMachine::next_ball(double earliest) {
  if (options_.max_balls > 0 && launched_ >= options_.max_balls) return std::nullopt;
  if (!std::isfinite(earliest)) return std::nullopt;
  // The machine fires on its own clock: the first slot at or after `earliest`.
  const double slots = std::ceil((earliest - options_.start_time) / options_.period - 1e-9);
  next_slot_ = std::max<long long>(next_slot_, static_cast<long long>(std::max(0.0, slots)));
  const double t = options_.start_time + static_cast<double>(next_slot_) * options_.period;
  ++next_slot_;

  std::normal_distribution<double> n01(0.0, 1.0);
  const auto& o = options_;
  const double yaw = yaw_at(t) + o.direction_sigma * n01(rng_);
  const double elevation = elevation_ + o.direction_sigma * n01(rng_);
  const double speed = nominal_.speed * std::max(0.2, 1.0 + o.speed_sigma * n01(rng_));
  const Eigen::Vector3d dir(-std::cos(elevation) * std::cos(yaw), std::cos(elevation) * std::sin(yaw),
                            std::sin(elevation));
  // Spin: the setting's vector (for a head along -x) scaled, tilted, then turned with the head.
  Eigen::Vector3d spin = nominal_.spin * std::max(0.0, 1.0 + o.spin_sigma * n01(rng_));
  const double w = spin.norm();
  if (w > 1e-9 && o.spin_axis_sigma > 0) {
    const Eigen::Vector3d axis = spin / w;
    const Eigen::Vector3d tilt_axis = any_perpendicular(axis, rng_);
    spin = Eigen::AngleAxisd(o.spin_axis_sigma * n01(rng_), tilt_axis) * spin;
  }
  // A rotation by -yaw about z turns -x into the head direction (-cos yaw, sin yaw, 0).
  spin = Eigen::AngleAxisd(-yaw, Eigen::Vector3d::UnitZ()) * spin;

  LaunchEvent e;
  e.t = t;
  e.position = o.head_position + o.position_sigma * Eigen::Vector3d(n01(rng_), n01(rng_), n01(rng_));
  e.velocity = speed * dir;
  e.spin = spin;
  e.kind = LaunchKind::kBallMachine;
  e.label = "ball_machine:" + to_string(o.setting);
  e.spin_class = to_string(o.setting);
  ++launched_;
  return e;
}

}  // namespace topspin::sim
