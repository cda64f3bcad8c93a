// Shared pieces of the estimation nodes: parameter groups declared once (physics of eq. 3.1,
// bounce model of eq. 3.8, flight segmentation), their conversion into the library's options,
// message <-> library conversions at the node boundary (topspin::Time <-> double seconds), the
// per-update compute-time statistics every node reports, and a rate-limited warning log.
//
// Parameter groups (every name, unit, default and range is in the NodeSpec, `topspin describe`):
//   physics    the shared group `ball`: ball.{mass, gravity, drag_coefficient, air_density,
//              lift_coefficient, radius, k_d, k_m}, set once for a graph as settings.ball
//              (one definition for every flight model: domain_params/ball_physics_params.h;
//              k_d / k_m = 0: derived from the coefficients, eqs. 3.2-3.3; > 0: a calibrated
//              value). The MagnusSpin node and the Predictor must use the same k_m so that the
//              scaling cancels (Appendix B IV); the spin node sets its k_m in every
//              SpinEstimate (fitted_k_m), and every consumer of spin rescales a spin fitted
//              with another k_m (spin_for_model) and warns once.
//   bounce     bounce_tangential, bounce_restitution, bounce_spin_to_v, bounce_v_to_spin_x/_y,
//              bounce_spin_keep (eq. 3.8 with the corrected signs of ball_bounce.h)
//   bounce model  bounce_model (linear | friction), bounce_friction, bounce_restitution_slope,
//              bounce_inertia_factor: which model a node puts a ball through a table contact
//              with (the linear matrix above, or friction_bounce.h with restitution
//              bounce_restitution); the Predictor and MagnusSpin must use the same one
//   segmenter  segment_max_gap, segment_max_speed, segment_bounce_max_height,
//              segment_min_vertical_speed, segment_reversal_min_speed, segment_table_margin
//              (FlightSegmenter: new flights at gaps, jumps and direction reversals, bounces)
#pragma once

#include <chrono>
#include <cstdint>
#include <optional>
#include <string>

#include <Eigen/Core>

#include <topspin/histogram.h>
#include <topspin/messages.h>
#include <topspin/node.h>
#include <topspin/domain_params/ball_physics_params.h>
#include <topspin/domain_params/table_params.h>

#include "topspin/domain/ball_flight_id.h"
#include "topspin/domain/ball_physics.h"
#include "topspin/estimation/flight_segmenter.h"
#include "topspin/domain/friction_bounce.h"
#include "topspin/estimation/observation.h"

namespace topspin::estimation::nodes {

// ---- parameter groups ---------------------------------------------------------------------
void add_physics_params(NodeSpec& spec);
domain::BallPhysicsOptions physics_from_params(const Params& p);
// The flight model; the parameters' ranges leave nothing for it to refuse.
domain::BallFlightModel model_from_params(const Params& p);

void add_bounce_params(NodeSpec& spec);
domain::BounceOptions bounce_from_params(const Params& p);

// The model of a table contact: the linear matrix (eq. 3.8) or restitution + Coulomb friction.
struct TableBounceModel {
  domain::BounceOptions linear;
  bool friction = false;
  domain::FrictionBounceOptions friction_options;
  // The ball just after the contact (same t and position).
  domain::BallState apply(const domain::BallState& before) const;
};
void add_bounce_model_params(NodeSpec& spec);
// Also reads the bounce group; radius: the ball radius of the node's physics.
TableBounceModel bounce_model_from_params(const Params& p, double radius);

void add_segmenter_params(NodeSpec& spec);
FlightSegmenterOptions segmenter_from_params(const Params& p);

domain::Integrator integrator_from_text(const std::string& name);

// ---- conversions --------------------------------------------------------------------------
inline double to_seconds(Time t) { return t.to_seconds(); }
inline Observation to_observation(const msg::BallObservation& o, Time stamp) {
  return Observation{stamp.to_seconds(), o.position};
}
std::string describe_observation(const msg::BallObservation& o, Time stamp);

// The spin to use in a model with k_m = `model_k_m`: a Magnus-fit spin is proportional to
// 1/k_m of the fit, so a spin fitted with another k_m is rescaled by k_m_fit / model_k_m (the
// product k_M w, the Magnus acceleration, is what the fit measured). `rescaled` tells whether
// the two differed.
Eigen::Vector3d spin_for_model(const msg::SpinEstimate& s, double model_k_m, bool* rescaled);

// ---- plausibility ---------------------------------------------------------------------------
// Bound on |w| [rad/s] of any spin used or published (the max_spin parameters): a table-tennis
// ball rarely exceeds ~150 rev/s = 940 rad/s. Larger values are fit or prediction failures.
inline constexpr double kDefaultMaxSpin = 1000.0;
// Which SpinEstimates on a spin input are used (the estimators and the Predictor): confident
// enough and plausible. Declared once for both (add_params<SpinInputFilter>).
struct SpinInputFilter {
  double min_confidence = 0.0;
  double max_spin = kDefaultMaxSpin;
  template <class Self, class V>
  static void params(Self& o, V& v) {
    v("min_spin_confidence", o.min_confidence).range(0, 1).doc("Smallest confidence of a SpinEstimate on the spin input for it to be used.");
    v("max_spin", o.max_spin)
        .unit("rad/s")
        .range(1, 1e5)
        .doc("Plausibility bound on |w|: a SpinEstimate with a larger |w| is ignored (counted as implausible_spin_inputs); "
             "the Predictor also replaces a larger state spin by zero and publishes a prediction whose hitting spin "
             "exceeds it as no_estimate.");
  }
};
// True when w is finite and |w| <= max_spin.
inline bool plausible_spin(const Eigen::Vector3d& w, double max_spin) { return w.allFinite() && w.norm() <= max_spin; }

// ---- flight bookkeeping ---------------------------------------------------------------------
// Splits a stream into flights and segments. A flight id set in the observation (>= 0, from
// the simulator's observation model or a CSV flight source) is honoured: a change of id starts
// a new flight; otherwise the library's FlightSegmenter decides (gap, jump, reversal) and the
// flight gets the node's own number kEstimatorFlightIdBase + 0, 1, ... (ball_flight_id.h), which
// cannot clash with a source's ids. Bounces always come from the FlightSegmenter.
class FlightSplitter {
 public:
  explicit FlightSplitter(const FlightSegmenterOptions& options) : segmenter_(options), table_(options.table) {}
  struct Step {
    SegmentInfo segment;       // the segmenter's verdict
    bool new_flight = false;   // reset everything
    bool bounce = false;       // restart the segment (post-bounce)
    std::int64_t flight = -1;  // id to publish
    Time flight_start;         // stamp of the flight's first observation
  };
  // `o` must be finite and later than the previous accepted observation.
  Step add(const msg::BallObservation& o, Time stamp);
  std::int64_t flight() const { return flight_; }
  Time flight_start() const { return flight_start_; }
  bool post_bounce() const { return post_bounce_; }
  // A bounce of this flight was detected on the robot's half (x < net_x).
  bool bounced_on_robot_half() const { return bounced_on_robot_half_; }

 private:
  FlightSegmenter segmenter_;
  domain::TableGeometry table_;
  std::int64_t flight_ = -1;
  std::int64_t own_count_ = -1;
  std::int64_t last_input_id_ = -1;
  bool post_bounce_ = false;
  bool bounced_on_robot_half_ = false;
  Time flight_start_;
};

// ---- compute time ---------------------------------------------------------------------------
// Per-update compute time of a node (steady clock around the library call). Reported in the
// summary as update_us_{mean,p50,p99,max} and `updates`, and optionally published per update
// on a `timing` output (topspin.Scalar: value = seconds, label = node name).
class UpdateTimer {
 public:
  void begin() { t0_ = std::chrono::steady_clock::now(); }
  // Ends the measurement; returns the elapsed seconds.
  double end();
  // Records a time measured elsewhere [s].
  void record(double seconds);
  void report(NodeContext& ctx) const;
  std::uint64_t count() const { return hist_.count(); }

 private:
  std::chrono::steady_clock::time_point t0_;
  Histogram hist_;
};

// ---- warnings -------------------------------------------------------------------------------
// Logs the first `limit` warnings of a kind and then every 1000th, counting all of them.
class WarningLog {
 public:
  void warn(NodeContext& ctx, const std::string& text);
  std::int64_t count() const { return count_; }

 private:
  std::int64_t count_ = 0;
  static constexpr std::int64_t kLimit = 20;
};

}  // namespace topspin::estimation::nodes
