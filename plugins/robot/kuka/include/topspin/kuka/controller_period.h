// The RSI controller's period, measured from the arrival times of its datagrams, and the step a
// client may key its trajectory to (robot/KukaRsi's time mapping, docs/kuka.md section 7).
//
// Consumes: (IPOC, arrival time in seconds) of each datagram of a session, in order.
// Produces: step(): the cycle, or - for a controller faster than the cycle by more than the
//           measurement's uncertainty - its period reduced by that uncertainty. A step too short
//           only leaves the robot a little behind the planner; one too long makes the setpoints
//           late while the robot moves, so every error is kept on the short side.
//
// The period is the slope between the median arrival offsets of the oldest and the newest quarter
// of the window (up to `window` datagrams), not between its two end points: on a loaded host a few
// datagrams arrive milliseconds late (the controller's thread or the client's was not run), and
// one such arrival at an end would lengthen the estimate past the controller's period. The
// uncertainty is one cycle over the time between the quarters' centres (arrival times that are
// only seen at a caller's own ticks, as in virtual time, are off by up to one cycle), at least
// 1e-3. Parameters: the nominal cycle (s), the IPOC increment per cycle, the window.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <utility>
#include <vector>

namespace topspin::kuka {

class ControllerPeriodEstimator {
 public:
  ControllerPeriodEstimator(double cycle_s, std::uint64_t ipoc_increment, std::size_t window = 512)
      : cycle_(cycle_s), increment_(ipoc_increment == 0 ? 1 : ipoc_increment), window_(std::max<std::size_t>(window, 16)) {}

  void reset() { arrivals_.clear(); }

  // One datagram; an IPOC that does not increase starts a new measurement (a new session).
  void add(std::uint64_t ipoc, double t) {
    if (!arrivals_.empty() && ipoc <= arrivals_.back().first) arrivals_.clear();
    arrivals_.emplace_back(ipoc, t);
    if (arrivals_.size() > window_) arrivals_.pop_front();
  }

  std::size_t size() const { return arrivals_.size(); }

  // The measured period (s) and its relative uncertainty; false before 16 datagrams.
  bool period(double& period_s, double& uncertainty) const {
    if (arrivals_.size() < 16) return false;
    const std::size_t quarter = arrivals_.size() / 4;
    double n_old = 0, n_new = 0;
    const double r_old = offset(0, quarter, n_old), r_new = offset(arrivals_.size() - quarter, quarter, n_new);
    const double cycles = n_new - n_old;
    if (!(cycles > 0)) return false;
    period_s = cycle_ + (r_new - r_old) / cycles;
    uncertainty = std::max(1e-3, 1.0 / cycles);
    return period_s > 0;
  }

  // The step (see above), never below 3/4 of the cycle.
  double step() const {
    double p = 0, u = 0;
    if (!period(p, u) || !(p < cycle_ * (1 - u))) return cycle_;
    return std::max(p * (1 - u), 0.75 * cycle_);
  }

 private:
  // Median of (arrival - n * cycle) over arrivals [from, from + count), n counted in cycles from
  // the window's first datagram; n_mean: their mean n.
  double offset(std::size_t from, std::size_t count, double& n_mean) const {
    scratch_.clear();
    n_mean = 0;
    const std::uint64_t ipoc0 = arrivals_.front().first;
    const double t0 = arrivals_.front().second;
    for (std::size_t i = from; i < from + count; ++i) {
      const double n = static_cast<double>(arrivals_[i].first - ipoc0) / static_cast<double>(increment_);
      scratch_.push_back(arrivals_[i].second - t0 - n * cycle_);
      n_mean += n;
    }
    n_mean /= static_cast<double>(count);
    const auto mid = scratch_.begin() + static_cast<std::ptrdiff_t>(count / 2);
    std::nth_element(scratch_.begin(), mid, scratch_.end());
    return *mid;
  }

  double cycle_;
  std::uint64_t increment_;
  std::size_t window_;
  std::deque<std::pair<std::uint64_t, double>> arrivals_;
  mutable std::vector<double> scratch_;
};

}  // namespace topspin::kuka
