// The PC's model of how the KR C4 executes the EKI commands it was sent: a copy of the KRL
// program's PTP execution (ptp_program.h) fed with the same commands at the times the controller
// reads them, followed by the axes' lag (joint_follower.h). With EKI the controller plans every
// motion itself; this model is what lets the stroke strategy ask "if I send these targets now,
// where is the racket at the hitting time, and how fast?" (eki_stroke.h).
//
//   EkiMotionModel model(options);
//   model.reset(q_measured, now);            // standing, e.g. at the first state message
//   model.command(now, targets);             // every command actually sent, when it was sent
//   model.advance_to(now);                   // the controller cycles up to now
//   EkiMotionModel what_if = model;          // a copy predicts without disturbing the replica
//   what_if.command(now, candidate);
//   auto samples = what_if.run_until(hit_time);
//
// The parameters are the controller's: its cycle and cycle phase on the PC's clock, the delay
// until the program reads a message, the approximation fraction, the program overrides and the
// axes' lag. In simulation they are the simulator's (the model is then exact up to the wire's
// rounding); on a real KR C4 they are calibrated from logged motions (`calibrate_eki_model`).
#pragma once

#include <cstdint>
#include <deque>
#include <string>
#include <vector>

#include "topspin/kuka/joint_follower.h"
#include "topspin/kuka/ptp_program.h"

namespace topspin::kuka {

struct EkiMotionModelOptions {
  // Interpolation cycle (s) and where the controller's cycles lie on the PC's clock:
  // at cycle_phase_s + k * cycle_s.
  double cycle_s = 0.004;
  double cycle_phase_s = 0.0;
  // A command sent at t is read by the first cycle at or after t + read_latency_s (network,
  // EKI buffer and the KRL program's loop together). Default 0.008.
  double read_latency_s = 0.008;
  PtpProgramOptions program;
  JointTrackingOptions tracking;

  void validate() const;  // throws std::invalid_argument
};

// One controller cycle of the model.
struct EkiModelSample {
  double time_s = 0;
  JointVector commanded = JointVector::Zero();
  JointVector actual = JointVector::Zero();           // after the axes' lag
  JointVector actual_velocity = JointVector::Zero();
  bool moving = false;
};

class EkiMotionModel {
 public:
  explicit EkiMotionModel(EkiMotionModelOptions options);

  // Standing at q; the next cycle is the first one after time_s.
  void reset(const JointVector& q, double time_s);
  // A command sent at sent_s. A newer command read in the same cycle supersedes it, as on the
  // controller (the program reads only the newest visible message).
  void command(double sent_s, std::vector<PtpProgramTarget> targets);
  // Runs every cycle up to and including time_s.
  void advance_to(double time_s);
  // Runs up to time_s and returns every cycle it ran.
  std::vector<EkiModelSample> run_until(double time_s);

  // The last cycle run.
  const EkiModelSample& last() const { return last_; }
  bool idle() const { return pending_.empty() && !program_.moving() && program_.wants_command(); }
  const EkiMotionModelOptions& options() const { return options_; }

 private:
  std::int64_t cycle_time_ns(std::int64_t k) const { return phase_ns_ + k * cycle_ns_; }
  void run_cycle(std::vector<EkiModelSample>* out);

  struct Pending {
    std::int64_t visible_ns;
    std::vector<PtpProgramTarget> targets;
  };
  EkiMotionModelOptions options_;
  std::int64_t cycle_ns_ = 4'000'000, phase_ns_ = 0, latency_ns_ = 8'000'000;
  PtpProgram program_;
  JointFollower follower_;
  std::deque<Pending> pending_;
  std::int64_t next_cycle_ = 0;  // index of the next cycle to run
  EkiModelSample last_;
};

// Parameters of the model fitted from a logged run: every command with the time it was sent and
// the measured axes at the state messages. What a calibration run on a real KR C4 produces.
struct EkiLoggedCommand {
  double sent_s = 0;
  std::vector<PtpProgramTarget> targets;
};
struct EkiLoggedState {
  double time_s = 0;
  JointVector actual = JointVector::Zero();
};
struct EkiCalibrationResult {
  EkiMotionModelOptions options;       // the fitted model
  double rms_error_rad = 0;            // over every logged state, fitted model
  double max_error_rad = 0;
  double initial_rms_error_rad = 0;    // the model it started from
  int evaluations = 0;
  std::string message;                 // empty, or why nothing was fitted
};
// Fits read_latency_s, approximation_fraction, the overrides and the lag (delay cycles, natural
// frequency, damping) by coordinate search from `start`, replaying the log from its first state
// (the robot standing there). States before the first command are the reference pose.
EkiCalibrationResult calibrate_eki_model(const EkiMotionModelOptions& start, const std::vector<EkiLoggedCommand>& commands,
                                         const std::vector<EkiLoggedState>& states);
// The model's error replaying a log: RMS and largest joint deviation (rad) over the states.
void eki_model_error(const EkiMotionModelOptions& options, const std::vector<EkiLoggedCommand>& commands,
                     const std::vector<EkiLoggedState>& states, double* rms_rad, double* max_rad);

}  // namespace topspin::kuka
