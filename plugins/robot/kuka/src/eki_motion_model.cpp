#include "topspin/kuka/eki_motion_model.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace topspin::kuka {
namespace {

std::int64_t to_ns(double s) { return static_cast<std::int64_t>(std::llround(s * 1e9)); }

}  // namespace

void EkiMotionModelOptions::validate() const {
  auto bad = [](const std::string& m) { throw std::invalid_argument("EkiMotionModelOptions: " + m); };
  if (!(cycle_s > 0) || cycle_s > 1) bad("cycle_s must be in (0, 1]");
  if (!std::isfinite(cycle_phase_s)) bad("cycle_phase_s must be finite");
  if (!(read_latency_s >= 0) || read_latency_s > 1) bad("read_latency_s must be in [0, 1]");
  if (!(program.approximation_fraction > 0 && program.approximation_fraction < 1)) bad("approximation_fraction must be in (0, 1)");
  if (!(program.velocity_override > 0 && program.velocity_override <= 1)) bad("velocity_override must be in (0, 1]");
  if (!(program.acceleration_override > 0 && program.acceleration_override <= 1)) bad("acceleration_override must be in (0, 1]");
  domain::validate_joint_limits(program.limits);
  tracking.validate();
}

EkiMotionModel::EkiMotionModel(EkiMotionModelOptions options)
    : options_(std::move(options)), program_(options_.program), follower_(options_.tracking) {
  options_.validate();
  cycle_ns_ = to_ns(options_.cycle_s);
  phase_ns_ = to_ns(options_.cycle_phase_s);
  // The simulator and a KRL timer truncate the latency to whole nanoseconds the same way.
  latency_ns_ = static_cast<std::int64_t>(options_.read_latency_s * 1e9);
}

void EkiMotionModel::reset(const JointVector& q, double time_s) {
  program_.reset(q);
  follower_.reset(q);
  pending_.clear();
  const std::int64_t t = to_ns(time_s);
  // The first cycle strictly after t.
  std::int64_t k = (t - phase_ns_) / cycle_ns_;
  while (cycle_time_ns(k) <= t) ++k;
  while (k > 0 && cycle_time_ns(k - 1) > t) --k;
  next_cycle_ = k;
  last_ = EkiModelSample{};
  last_.time_s = time_s;
  last_.commanded = q;
  last_.actual = q;
}

void EkiMotionModel::command(double sent_s, std::vector<PtpProgramTarget> targets) {
  pending_.push_back(Pending{to_ns(sent_s) + latency_ns_, std::move(targets)});
}

void EkiMotionModel::run_cycle(std::vector<EkiModelSample>* out) {
  const std::int64_t now = cycle_time_ns(next_cycle_);
  if (program_.wants_command()) {
    // The newest visible command; older ones are superseded, as the controller reads them.
    const std::vector<PtpProgramTarget>* newest = nullptr;
    std::size_t taken = 0;
    for (std::size_t i = 0; i < pending_.size() && pending_[i].visible_ns <= now; ++i) {
      newest = &pending_[i].targets;
      taken = i + 1;
    }
    if (newest) {
      program_.load(*newest);
      pending_.erase(pending_.begin(), pending_.begin() + static_cast<std::ptrdiff_t>(taken));
    }
  }
  const JointVector& q = program_.cycle(now);
  follower_.step(q, options_.cycle_s);
  last_.time_s = static_cast<double>(now) * 1e-9;
  last_.commanded = q;
  last_.actual = follower_.position();
  last_.actual_velocity = follower_.velocity();
  last_.moving = program_.moving();
  ++next_cycle_;
  if (out) out->push_back(last_);
}

void EkiMotionModel::advance_to(double time_s) {
  const std::int64_t t = to_ns(time_s);
  while (cycle_time_ns(next_cycle_) <= t) run_cycle(nullptr);
}

std::vector<EkiModelSample> EkiMotionModel::run_until(double time_s) {
  std::vector<EkiModelSample> out;
  const std::int64_t t = to_ns(time_s);
  while (cycle_time_ns(next_cycle_) <= t) run_cycle(&out);
  return out;
}

void eki_model_error(const EkiMotionModelOptions& options, const std::vector<EkiLoggedCommand>& commands,
                     const std::vector<EkiLoggedState>& states, double* rms_rad, double* max_rad) {
  double sum = 0, worst = 0;
  std::size_t n = 0;
  if (!states.empty()) {
    EkiMotionModel model(options);
    model.reset(states.front().actual, states.front().time_s);
    std::size_t c = 0;
    for (const EkiLoggedState& s : states) {
      // Commands are handed over in the order they were sent, before the cycles that read them.
      while (c < commands.size() && commands[c].sent_s <= s.time_s) {
        model.command(commands[c].sent_s, commands[c].targets);
        ++c;
      }
      model.advance_to(s.time_s);
      const JointVector e = model.last().actual - s.actual;
      sum += e.squaredNorm();
      worst = std::max(worst, e.cwiseAbs().maxCoeff());
      n += 6;
    }
  }
  if (rms_rad) *rms_rad = n ? std::sqrt(sum / static_cast<double>(n)) : 0.0;
  if (max_rad) *max_rad = worst;
}

EkiCalibrationResult calibrate_eki_model(const EkiMotionModelOptions& start, const std::vector<EkiLoggedCommand>& commands,
                                         const std::vector<EkiLoggedState>& states) {
  EkiCalibrationResult r;
  r.options = start;
  start.validate();
  if (states.size() < 2 || commands.empty()) {
    r.message = "the log needs logged commands and at least two states";
    return r;
  }
  for (std::size_t i = 1; i < states.size(); ++i) {
    if (!(states[i].time_s >= states[i - 1].time_s)) {
      r.message = "state " + std::to_string(i) + " is older than the one before it";
      return r;
    }
  }
  for (const EkiLoggedState& s : states) {
    if (!s.actual.allFinite() || !std::isfinite(s.time_s)) {
      r.message = "a logged state is not finite";
      return r;
    }
  }
  auto cost = [&](const EkiMotionModelOptions& o) {
    ++r.evaluations;
    double rms = 0;
    eki_model_error(o, commands, states, &rms, nullptr);
    return rms;
  };
  // Each parameter: how to read and set it, its search step and bounds.
  struct Knob {
    double* value;
    double step, lo, hi, min_step;
  };
  EkiMotionModelOptions best = start;
  double delay = best.tracking.delay_cycles;
  std::vector<Knob> knobs = {
      {&best.program.approximation_fraction, 0.1, 0.02, 0.98, 0.005},
      {&best.program.acceleration_override, 0.1, 0.05, 1.0, 0.005},
      {&best.program.velocity_override, 0.1, 0.05, 1.0, 0.005},
      {&best.read_latency_s, 2 * best.cycle_s, 0.0, 0.2, best.cycle_s / 4},
      {&delay, 1.0, 0.0, 20.0, 1.0},
      {&best.tracking.natural_frequency_hz, 3.0, 1.0, 100.0, 0.1},
      {&best.tracking.damping, 0.15, 0.2, 3.0, 0.01},
  };
  auto sync = [&] { best.tracking.delay_cycles = static_cast<int>(std::lround(delay)); };
  sync();
  double f = cost(best);
  r.initial_rms_error_rad = f;
  // Two passes: the second starts its dead-time grid from the first's other parameters.
  const std::vector<Knob> initial_knobs = knobs;
  for (int pass = 0; pass < 2; ++pass) {
    for (std::size_t k = 0; k < knobs.size(); ++k) knobs[k].step = initial_knobs[k].step / (pass + 1);
    // The dead time first, jointly (the read latency and the axes' pure delay trade against each
    // other and dominate the error), then every parameter.
    {
      const double l0 = best.read_latency_s;
      const int d0 = best.tracking.delay_cycles;
      double bl = l0, bd = d0;
      for (int d = 0; d <= 8; ++d) {
        for (int c = 0; c <= 12; ++c) {
          best.read_latency_s = c * best.cycle_s;
          best.tracking.delay_cycles = d;
          const double ft = cost(best);
          if (ft < f - 1e-12) {
            f = ft;
            bl = best.read_latency_s;
            bd = d;
          }
        }
      }
      best.read_latency_s = bl;
      delay = bd;
      sync();
    }
    // Coordinate scans: each parameter over a grid across its range with the others fixed, the
    // best kept; then the grid narrows around it. A scan (not a gradient) because the controller's
    // decisions (which cycle reads a command, when a blend starts) make the error piecewise.
    for (int round = 0; round < 16; ++round) {
      for (Knob& k : knobs) {
        const double span = k.step * 4;
        const double centre = *k.value;
        double best_value = centre;
        for (int g = -4; g <= 4; ++g) {
          const double trial = std::clamp(centre + span * g / 4.0, k.lo, k.hi);
          if (g == 0 || trial == centre) continue;
          *k.value = trial;
          sync();
          const double ft = cost(best);
          if (ft < f - 1e-12) {
            f = ft;
            best_value = trial;
          }
        }
        *k.value = best_value;
        sync();
        k.step = std::max(k.min_step, k.step * 0.7);
      }
    }
  }
  r.options = best;
  eki_model_error(best, commands, states, &r.rms_error_rad, &r.max_error_rad);
  return r;
}

}  // namespace topspin::kuka
