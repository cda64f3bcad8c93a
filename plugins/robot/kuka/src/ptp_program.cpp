#include "topspin/kuka/ptp_program.h"

#include <algorithm>
#include <cmath>

namespace topspin::kuka {

PtpProgram::PtpProgram(PtpProgramOptions options) : options_(std::move(options)) {}

void PtpProgram::reset(const JointVector& q) {
  queue_.clear();
  planned_.reset();
  current_.reset();
  moving_ = false;
  blend_window_missed_ = false;
  commanded_ = q;
}

void PtpProgram::load(const std::vector<PtpProgramTarget>& targets) {
  for (const PtpProgramTarget& t : targets) queue_.push_back(t);
}

void PtpProgram::start_motion(const PtpProgramTarget& target, const JointVector& q0, const JointVector& v0, std::int64_t now_ns) {
  JointVector vmax = options_.limits.velocity_max * target.velocity_fraction * options_.velocity_override;
  const JointVector amax = options_.limits.acceleration_max * target.acceleration_fraction * options_.acceleration_override;
  // A motion blended in at speed may not have to brake first only because its own limit is lower.
  for (int i = 0; i < 6; ++i) vmax[i] = std::max(vmax[i], std::min(std::abs(v0[i]), options_.limits.velocity_max[i]));
  motion_ = PtpMotion::plan(q0, v0, target.q, vmax, amax);
  motion_start_ns_ = now_ns;
  moving_ = true;
  blend_window_missed_ = false;
  current_ = target;
  ++motions_;
}

const JointVector& PtpProgram::cycle(std::int64_t now_ns) {
  // Advance run: prepare the next motion as soon as its target is known.
  if (!planned_ && !queue_.empty()) {
    planned_ = queue_.front();
    queue_.pop_front();
  }
  // Main run.
  if (moving_) {
    const double elapsed = static_cast<double>(now_ns - motion_start_ns_) * 1e-9;
    const bool at_approx = current_->approximate && motion_.progress(elapsed) >= options_.approximation_fraction;
    if (at_approx && planned_ && !blend_window_missed_) {
      JointVector qn, vn;
      motion_.evaluate(elapsed, qn, vn);
      // Blending past the final target of a command counts as reaching it (the KRL program's
      // TRIGGER fires on the approximation contour).
      if (current_->last_of_command) done_seq_ = current_->seq;
      const PtpProgramTarget next = *planned_;
      planned_.reset();
      start_motion(next, qn, vn, now_ns);
      ++blends_;
    } else {
      if (at_approx && !planned_) blend_window_missed_ = true;  // executed exactly from here on
      if (elapsed >= motion_.duration()) {
        moving_ = false;
        commanded_ = motion_.target();  // exact stop at the target
        if (current_->last_of_command) done_seq_ = current_->seq;
      }
    }
  }
  if (!moving_ && planned_) {
    const PtpProgramTarget next = *planned_;
    planned_.reset();
    start_motion(next, commanded_, JointVector::Zero(), now_ns);
  }
  if (moving_) {
    JointVector qn, vn;
    motion_.evaluate(static_cast<double>(now_ns - motion_start_ns_) * 1e-9, qn, vn);
    commanded_ = qn;
  }
  return commanded_;
}

}  // namespace topspin::kuka
