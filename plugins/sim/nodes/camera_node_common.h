// Shared parts of the simulated camera nodes sim/Camera (camera_node.cpp) and sim/PixelCamera
// (pixel_camera_node.cpp): their common parameters (which camera of which rig, the frame range, the
// publication latency and how long to wait for the truth), the truth buffer that interpolates sim/BallWorld's truth to any
// instant, the robot-state buffer, the camera's frame clock, and loading one camera of a rig.
//
// Truth (sim/BallWorld.truth, docs/sim.md): topspin.BallState on the 1 kHz grid while a ball is
// in play, plus exact samples at contacts (sample kBeforeContact then kAfterContact, same stamp),
// at a launch (kLaunch) and at the ball's death (kEnd); nothing while no ball is in play.
// TruthBuffer::at(t) is the ball at t: cubic Hermite between the two samples around t
// (sim::interpolate; never across a jump: a zero-length before/after pair is skipped, a segment
// that ends at a launch is extrapolated from its start, a segment that starts at a kEnd sample
// has no ball), or nothing when no ball is in play.
//
// Waiting for the truth: truth reaches a camera up to one world update (1 ms) after the time it
// describes, later when the world waits for a robot. A frame exposed over [t0, t1] is therefore
// made once the truth covers t1 (a sample stamped >= t1 arrived), or — because nothing is
// published while no ball is in play — `truth_wait` after t1 when the newest sample ended the
// ball's life or there is none, or at the latest `truth_timeout` after t1 while a ball is in
// play (the frame is then made from what arrived, extrapolated, and counted as late).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <deque>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <topspin/messages.h>
#include <topspin/node.h>
#include <topspin/param_struct.h>

#include "topspin/domain/ball_logo.h"
#include "topspin/domain/ball_state.h"
#include "topspin/domain/camera_model.h"
#include "topspin/sim/observation_model.h"

namespace topspin::sim::nodes::camera {

// ---- parameters ------------------------------------------------------------------------------

// The parameters both camera nodes have, declared once (add_params<CameraStream>).
struct CameraStream {
  std::string camera = "cam0";
  std::string rig;  // empty: the built-in default lab rig
  double start_time = 0;
  std::int64_t frames = 0;
  double latency = 0.004;
  double truth_wait = 0.003;
  double input_timeout = 0.1;
  template <class Self, class V>
  static void params(Self& o, V& v) {
    v("camera", o.camera).doc("Camera id in the calibration file.");
    v("rig", o.rig)
        .path()
        .doc("Calibration YAML (docs/calibration-format.md); empty = the built-in default lab rig (the same as "
             "graphs/vision_rig.yaml).");
    v("start_time", o.start_time).unit("s").range(0, 1e6).doc("Exposure start of frame 0.");
    v("frames", o.frames).min(0).doc("Frames to make (render, or detect in); 0 = until the run ends.");
    v("latency", o.latency)
        .unit("s")
        .range(0, 1)
        .doc("A frame (detection) is published no earlier than this after the end of its exposure (readout, "
             "transfer), nor before the truth covering it is complete.");
    v("truth_wait", o.truth_wait)
        .unit("s")
        .range(0, 1)
        .doc("With no ball in play, wait this long after the exposure for a launch to be reported (longer than the "
             "world's update period).");
    v("input_timeout", o.input_timeout)
        .unit("s")
        .range(0, 10)
        .doc("Make the frame at the latest this long after the exposure even if the truth (or robot states) covering "
             "it have not arrived (counted as late frames).");
  }
};

// ---- truth ----------------------------------------------------------------------------------

class TruthBuffer {
 public:
  enum class Push { kAccepted, kInvalid, kOutOfOrder };

  // Appends one truth sample. Samples that are not valid or not finite, and samples older than
  // the newest, are refused (the caller counts and logs them).
  Push push(const msg::BallState& m, Time stamp) {
    if (!m.valid || !m.position.allFinite() || !m.velocity.allFinite() || !m.spin.allFinite()) return Push::kInvalid;
    if (!samples_.empty() && stamp < samples_.back().t) return Push::kOutOfOrder;
    Sample s;
    s.t = stamp;
    s.state.t = stamp.to_seconds();
    s.state.position = m.position;
    s.state.velocity = m.velocity;
    s.state.spin = m.spin;
    s.flight = m.flight;
    if (m.orientation && m.orientation->coeffs().allFinite() && m.orientation->norm() > 0.5)
      s.orientation = m.orientation->normalized();
    s.launch = m.sample == msg::BallState::Sample::kLaunch;
    s.end = m.sample == msg::BallState::Sample::kEnd;
    samples_.push_back(std::move(s));
    return Push::kAccepted;
  }

  bool empty() const { return samples_.empty(); }
  std::optional<Time> newest() const {
    if (samples_.empty()) return std::nullopt;
    return samples_.back().t;
  }
  // True if a sample stamped at or after t has arrived.
  bool covers(Time t) const { return !samples_.empty() && samples_.back().t >= t; }
  // True if a ball is in play after the newest sample (it did not end the ball's life).
  bool in_play() const { return !samples_.empty() && !samples_.back().end; }

  struct Ball {
    domain::BallState state;
    std::int64_t flight = -1;
    bool extrapolated = false;  // past the newest sample or across a launch
    // table_from_ball at t (the truth's, turned on by the spin), where the truth has it.
    std::optional<Eigen::Quaterniond> orientation;
  };
  // The ball at t, or nothing if no ball is in play at t. Past the newest sample the ball is
  // extrapolated with its velocity for at most max_extrapolation_s.
  std::optional<Ball> at(Time t, double max_extrapolation_s = 0.02) const {
    if (samples_.empty() || t < samples_.front().t) return std::nullopt;
    // Last sample with stamp <= t (the "after" one of a contact pair).
    auto it = std::upper_bound(samples_.begin(), samples_.end(), t,
                               [](Time v, const Sample& s) { return v < s.t; });
    const Sample& a = *std::prev(it);
    if (a.end) return std::nullopt;
    const double ts = t.to_seconds();
    auto turned = [&](double spin_dt, const Eigen::Vector3d& spin) -> std::optional<Eigen::Quaterniond> {
      if (!a.orientation) return std::nullopt;
      return domain::rotate_by_spin(*a.orientation, spin, spin_dt);
    };
    if (it == samples_.end() || it->launch) {
      const double dt = ts - a.state.t;
      if (dt > max_extrapolation_s) return std::nullopt;
      Ball b{a.state, a.flight, dt > 0, turned(dt, a.state.spin)};
      b.state.t = ts;
      b.state.position = a.state.position + a.state.velocity * dt;
      return b;
    }
    const Sample& c = *it;
    if (a.t == t) return Ball{a.state, a.flight, false, a.orientation};
    const double dt = ts - a.state.t;
    return Ball{interpolate(a.state, c.state, ts), a.flight, false, turned(dt, 0.5 * (a.state.spin + c.state.spin))};
  }

  // Forgets samples that are no longer needed for times >= t (keeps the one at or before t).
  void drop_before(Time t) {
    while (samples_.size() >= 2 && samples_[1].t <= t) samples_.pop_front();
  }
  std::size_t size() const { return samples_.size(); }

 private:
  struct Sample {
    Time t;
    domain::BallState state;
    std::int64_t flight = -1;
    std::optional<Eigen::Quaterniond> orientation;
    bool launch = false, end = false;
  };
  std::deque<Sample> samples_;
};

// ---- robot state ------------------------------------------------------------------------------

// The robot's joints and racket at any time: linear in the joints, linear in the racket centre
// and slerp in its orientation between the two states around t; the newest state is held after
// it, the oldest before it.
struct RobotPose {
  Eigen::Matrix<double, 6, 1> joints = Eigen::Matrix<double, 6, 1>::Zero();
  Eigen::Vector3d racket_position = Eigen::Vector3d::Zero();
  Eigen::Quaterniond racket_orientation = Eigen::Quaterniond::Identity();  // racket -> table, z = red normal
};

class RobotBuffer {
 public:
  // Refuses (returns false) states with non-finite fields, a zero quaternion, or an older stamp.
  bool push(Time stamp, const Eigen::Matrix<double, 6, 1>& joints, const Eigen::Vector3d& racket_position,
            const Eigen::Quaterniond& racket_orientation) {
    if (!joints.allFinite() || !racket_position.allFinite() || !racket_orientation.coeffs().allFinite() ||
        racket_orientation.norm() < 1e-9)
      return false;
    if (!states_.empty() && stamp < states_.back().first) return false;
    RobotPose p;
    p.joints = joints;
    p.racket_position = racket_position;
    p.racket_orientation = racket_orientation.normalized();
    states_.emplace_back(stamp, p);
    return true;
  }
  bool empty() const { return states_.empty(); }
  bool covers(Time t) const { return !states_.empty() && states_.back().first >= t; }
  std::optional<RobotPose> at(Time t) const {
    if (states_.empty()) return std::nullopt;
    if (t <= states_.front().first) return states_.front().second;
    if (t >= states_.back().first) return states_.back().second;
    auto it = std::upper_bound(states_.begin(), states_.end(), t,
                               [](Time v, const std::pair<Time, RobotPose>& s) { return v < s.first; });
    const auto& [tb, b] = *it;
    const auto& [ta, a] = *std::prev(it);
    if (tb == ta) return b;
    const double s = (t - ta).to_seconds() / (tb - ta).to_seconds();
    RobotPose p;
    p.joints = a.joints + s * (b.joints - a.joints);
    p.racket_position = a.racket_position + s * (b.racket_position - a.racket_position);
    p.racket_orientation = a.racket_orientation.slerp(s, b.racket_orientation);
    return p;
  }
  void drop_before(Time t) {
    while (states_.size() >= 2 && states_[1].first <= t) states_.pop_front();
  }

 private:
  std::deque<std::pair<Time, RobotPose>> states_;
};

// ---- frame clock ------------------------------------------------------------------------------

// Frame k of a camera triggered at start_time + k / fps with exposure e: exposure [t0, t1] with
// t0 = start_time + k / fps, t1 = t0 + e; stamp = t0 + e / 2 (the middle of the exposure,
// topspin/msg/vision.h). Computed from k, so stamps never drift.
struct FrameClock {
  double start_time = 0;  // s
  double fps = 150;       // Hz
  double exposure = 0.002;  // s
  double exposure_start(std::int64_t k) const { return start_time + static_cast<double>(k) / fps; }
  Time start(std::int64_t k) const { return Time::from_seconds(exposure_start(k)); }
  Time end(std::int64_t k) const { return Time::from_seconds(exposure_start(k) + exposure); }
  Time stamp(std::int64_t k) const { return Time::from_seconds(exposure_start(k) + exposure / 2); }
};

// ---- the camera of a rig ----------------------------------------------------------------------

// One camera of a calibration file (docs/calibration-format.md), or of the built-in default lab
// rig when `rig_path` is empty. Throws std::runtime_error naming the file, line and field for a
// bad file (load_camera_rig), or the file and the ids it has when `camera_id` is not in it.
inline domain::CameraModel camera_from_rig(const std::string& rig_path, const std::string& camera_id) {
  const domain::CameraRig rig = rig_path.empty() ? domain::default_camera_rig() : domain::load_camera_rig(rig_path);
  const domain::CameraModel* cam = rig.find(camera_id);
  if (!cam) {
    std::string ids;
    for (const auto& c : rig.cameras) ids += (ids.empty() ? "" : ", ") + c.id;
    throw std::runtime_error((rig_path.empty() ? std::string("the default rig") : rig_path) + ": no camera '" +
                             camera_id + "' (it has: " + ids + ")");
  }
  if (const std::string problem = cam->validate(); !problem.empty()) {
    throw std::runtime_error((rig_path.empty() ? std::string("the default rig") : rig_path) + ": camera '" +
                             camera_id + "': " + problem);
  }
  return *cam;
}

// True if the segment from the camera centre to the ball centre passes through the table top
// (the playing surface, 0 < x < length, |y| < width / 2 at z = 0): the ball is hidden below the
// table. Used by sim/PixelCamera, which has no image to find occlusions in.
inline bool hidden_by_table(const Eigen::Vector3d& camera_center, const Eigen::Vector3d& ball,
                            double table_length = 2.74, double table_half_width = 0.7625) {
  const double za = camera_center.z(), zb = ball.z();
  if ((za > 0) == (zb > 0) || za == zb) return false;
  const double s = za / (za - zb);
  const Eigen::Vector3d p = camera_center + s * (ball - camera_center);
  return p.x() > 0 && p.x() < table_length && std::abs(p.y()) < table_half_width;
}

}  // namespace topspin::sim::nodes::camera
