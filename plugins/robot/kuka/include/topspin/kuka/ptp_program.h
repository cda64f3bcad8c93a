// How a KR C4 executes a KRL program's PTP motions, cycle by cycle: the advance run prepares the
// next motion as soon as its target is known, the main run interpolates the current one, and an
// approximated target (C_PTP) hands over to the next motion once the leading axis has covered
// `approximation_fraction` of its way, from the current position and velocity. Without a next
// target at that moment the motion is executed exactly, to a stop at its target.
//
// One class for both sides of EKI: the controller simulator (kuka_sim.cpp) runs it as the robot,
// and the PC's EKI model (eki_motion_model.h) runs a copy of it to predict where a command takes
// the robot. On a real KR C4 the model's parameters are calibrated from logged motions.
//
// Times are integer nanoseconds on the controller's clock, so that two copies fed the same cycles
// take exactly the same decisions.
#pragma once

#include <cstdint>
#include <deque>
#include <optional>
#include <vector>

#include "topspin/domain/robot_model.h"
#include "topspin/kuka/ptp_motion.h"
#include "topspin/kuka/types.h"

namespace topspin::kuka {

// One target of a command as the program executes it.
struct PtpProgramTarget {
  JointVector q = JointVector::Zero();  // rad
  bool approximate = false;             // C_PTP: blend into the next target
  double velocity_fraction = 1.0;       // of the axis velocity limits, (0, 1]
  double acceleration_fraction = 1.0;   // of the axis acceleration limits, (0, 1]
  std::uint64_t seq = 0;                // the command it belongs to
  bool last_of_command = false;         // reaching (or blending past) it completes the command
};

struct PtpProgramOptions {
  domain::JointLimits limits = domain::kr6r900sixx_joint_limits();
  // C_PTP: fraction of the leading axis' motion after which the next target is blended in.
  double approximation_fraction = 0.5;
  // Program overrides on the axis limits ($OV_PRO), (0, 1].
  double velocity_override = 1.0;
  double acceleration_override = 1.0;
};

class PtpProgram {
 public:
  explicit PtpProgram(PtpProgramOptions options);

  // Standing at q, nothing queued.
  void reset(const JointVector& q);

  // True when the program reads the next command: the advance run has nothing prepared and the
  // current command's targets are all started.
  bool wants_command() const { return !planned_ && queue_.empty(); }
  // The targets of the next command (call when wants_command()).
  void load(const std::vector<PtpProgramTarget>& targets);
  // Where the next command's inverse kinematics should start from: the target of the running
  // motion, or the commanded position when standing.
  JointVector ik_seed() const { return moving_ ? motion_.target() : commanded_; }

  // One interpolation cycle at `now_ns`: moves the advance run and the main run on and returns
  // the commanded axes.
  const JointVector& cycle(std::int64_t now_ns);

  const JointVector& commanded() const { return commanded_; }
  bool moving() const { return moving_; }
  std::uint64_t done_seq() const { return done_seq_; }
  std::uint64_t motions() const { return motions_; }
  std::uint64_t blends() const { return blends_; }

 private:
  void start_motion(const PtpProgramTarget& target, const JointVector& q0, const JointVector& v0, std::int64_t now_ns);

  PtpProgramOptions options_;
  std::deque<PtpProgramTarget> queue_;         // targets of the command being executed, not yet started
  std::optional<PtpProgramTarget> planned_;    // next motion prepared by the advance run
  std::optional<PtpProgramTarget> current_;    // target of the running motion
  PtpMotion motion_;
  bool moving_ = false;
  bool blend_window_missed_ = false;
  std::int64_t motion_start_ns_ = 0;
  JointVector commanded_ = JointVector::Zero();
  std::uint64_t done_seq_ = 0, motions_ = 0, blends_ = 0;
};

}  // namespace topspin::kuka
