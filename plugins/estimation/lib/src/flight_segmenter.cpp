#include "topspin/estimation/flight_segmenter.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace topspin::estimation {

std::string_view to_string(SegmentEvent event) {
  switch (event) {
    case SegmentEvent::kNewFlight: return "new_flight";
    case SegmentEvent::kBounce: return "bounce";
    case SegmentEvent::kContinue: return "continue";
    case SegmentEvent::kRejected: return "rejected";
  }
  return "unknown";
}

std::string_view to_string(NewFlightReason reason) {
  switch (reason) {
    case NewFlightReason::kNone: return "none";
    case NewFlightReason::kFirst: return "first";
    case NewFlightReason::kGap: return "gap";
    case NewFlightReason::kJump: return "jump";
    case NewFlightReason::kReversal: return "reversal";
  }
  return "unknown";
}

FlightSegmenter::FlightSegmenter(const FlightSegmenterOptions& options) : options_(options) {
  const auto& o = options_;
  auto positive = [](double v) { return std::isfinite(v) && v > 0; };
  if (!positive(o.max_gap) || !positive(o.max_speed) || !positive(o.bounce_max_height) ||
      !(std::isfinite(o.min_vertical_speed) && o.min_vertical_speed >= 0) ||
      !(std::isfinite(o.reversal_min_speed) && o.reversal_min_speed >= 0) ||
      !(std::isfinite(o.table_margin) && o.table_margin >= 0))
    throw std::invalid_argument(
        "FlightSegmenterOptions: max_gap, max_speed, bounce_max_height must be > 0, the rest >= 0");
}

void FlightSegmenter::reset() {
  recent_.clear();
  flight_ = -1;
  bounces_ = 0;
}

SegmentInfo FlightSegmenter::add(const Observation& obs) {
  SegmentInfo info;
  const std::optional<double> last_t =
      recent_.empty() ? std::nullopt : std::optional<double>(recent_.back().t);
  const InputCheck check = check_observation(obs, last_t);
  info.flight_index = flight_;
  info.bounce_count = bounces_;
  if (!check.ok()) {
    info.event = SegmentEvent::kRejected;
    info.message = check.message;
    return info;
  }
  char buf[200];
  auto start_flight = [&](NewFlightReason reason, const std::string& why) {
    recent_.clear();
    recent_.push_back(obs);
    ++flight_;
    bounces_ = 0;
    info.event = SegmentEvent::kNewFlight;
    info.reason = reason;
    info.flight_index = flight_;
    info.bounce_count = 0;
    info.message = why;
    return info;
  };
  if (recent_.empty()) return start_flight(NewFlightReason::kFirst, "first observation");
  const Observation& prev = recent_.back();
  const double dt = obs.t - prev.t;
  if (dt > options_.max_gap) {
    std::snprintf(buf, sizeof(buf), "gap of %.3f s after t = %.6f s", dt, prev.t);
    return start_flight(NewFlightReason::kGap, buf);
  }
  const Eigen::Vector3d v_now = (obs.position - prev.position) / dt;
  if (v_now.norm() > options_.max_speed) {
    std::snprintf(buf, sizeof(buf), "jump of %.3f m in %.4f s (%.1f m/s)",
                  (obs.position - prev.position).norm(), dt, v_now.norm());
    return start_flight(NewFlightReason::kJump, buf);
  }
  if (recent_.size() >= 2) {
    const Observation& prev2 = recent_[recent_.size() - 2];
    const Eigen::Vector3d v_prev = (prev.position - prev2.position) / (prev.t - prev2.t);
    const double vmin = options_.reversal_min_speed;
    // Reference: the previous interval, or the one before it if the ball was nearly still along
    // x in between (a frame taken during the racket contact).
    double v_ref = v_prev.x();
    if (std::abs(v_ref) <= vmin && recent_.size() >= 3) {
      const Observation& prev3 = recent_[recent_.size() - 3];
      v_ref = (prev2.position.x() - prev3.position.x()) / (prev2.t - prev3.t);
    }
    if (v_ref * v_now.x() < 0 && std::abs(v_ref) > vmin && std::abs(v_now.x()) > vmin) {
      std::snprintf(buf, sizeof(buf), "direction reversal along x at t = %.6f s (%.2f -> %.2f m/s)",
                    obs.t, v_ref, v_now.x());
      return start_flight(NewFlightReason::kReversal, buf);
    }
    // Bounce: descending before, rising now, low point near the surface over the table.
    const double vz_min = options_.min_vertical_speed;
    bool descending = v_prev.z() < -vz_min;
    Eigen::Vector3d v_desc = v_prev;
    const Observation* desc_end = &prev;
    if (!descending && recent_.size() >= 3) {
      const Observation& prev3 = recent_[recent_.size() - 3];
      const Eigen::Vector3d v_prev2 = (prev2.position - prev3.position) / (prev2.t - prev3.t);
      if (v_prev2.z() < -vz_min) {
        descending = true;
        v_desc = v_prev2;
        desc_end = &prev2;
      }
    }
    if (descending && v_now.z() > vz_min) {
      const auto& t = options_.table;
      const double z_low = std::min(prev.position.z(), prev2.position.z()) - t.surface_z;
      const Eigen::Vector3d& low = prev.position.z() <= prev2.position.z() ? prev.position : prev2.position;
      const double m = options_.table_margin;
      const bool over_table = low.x() >= -m && low.x() <= t.length + m &&
                              std::abs(low.y()) <= t.half_width() + m;
      if (z_low < options_.bounce_max_height && over_table) {
        // Intersection of z_desc(t) = z_e + vd (t - t_e) and z_up(t) = z_o + vu (t - t_o).
        const double vd = v_desc.z(), vu = v_now.z();
        double tb = (obs.position.z() - desc_end->position.z() + vd * desc_end->t - vu * obs.t) / (vd - vu);
        if (!std::isfinite(tb)) tb = prev.t;
        tb = std::clamp(tb, recent_.front().t, obs.t);
        Eigen::Vector3d pb;
        if (tb <= desc_end->t) {
          pb = desc_end->position + v_desc * (tb - desc_end->t);
        } else {
          pb = obs.position + v_now * (tb - obs.t);
        }
        ++bounces_;
        recent_.clear();
        recent_.push_back(obs);
        info.event = SegmentEvent::kBounce;
        info.bounce_count = bounces_;
        info.bounce_time = tb;
        info.bounce_point = pb;
        return info;
      }
    }
  }
  recent_.push_back(obs);
  while (recent_.size() > 4) recent_.pop_front();
  info.event = SegmentEvent::kContinue;
  return info;
}

}  // namespace topspin::estimation
