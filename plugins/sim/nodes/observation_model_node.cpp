// sim/ObservationModel — what the stereo triangulation would output, made from the truth
// (plugins/sim/lib/include/topspin/sim/observation_model.h; dissertation ch. 3.1
// and 4.1: cameras at 150 Hz, a few mm of triangulation noise, missed detections, the player's
// hand or racket detected as the ball near the start of a flight).
//
//   consumes  truth         : topspin.BallState        sim/BallWorld's truth (any rate; it is
//                                                        interpolated to the exposure times)
//   produces  observations  : topspin.BallObservation  one per camera frame that saw the ball;
//                                                        stamp = the stamped exposure time (true
//                                                        exposure + timestamp jitter), published
//                                                        `latency` after the true exposure
//             exposure_truth: topspin.BallState        the true state at each published frame's
//                                                        true exposure time (stamp), field
//                                                        `outlier` true for a false detection;
//                                                        for evaluating noise, rate and outliers
//   params    rate, start_time, noise_sigma, dropout_probability, burst_start_probability,
//             burst_mean_length, hand_window, hand_outlier_probability, hand_offset_min/max,
//             random_outlier_probability, random_outlier_sigma, timestamp_jitter_sigma,
//             latency_mean, latency_sigma, latency_min, visible_min/max, camera_label
//
// It is a node of its own so that a graph switches between it and rendered cameras + detectors
// + triangulation by replacing this one node (both end in topspin.BallObservation; docs/sim.md).
// Every draw comes from ctx.seed(), frame by frame: the same graph and seed give the same
// observations. Hand outliers need to know that a human launched the flight: the truth's launch
// sample (sample kLaunch, event serve / rally_stroke: topspin/msg/ball.h) tells it. Flights are told apart
// by the truth's `flight` id: the model never interpolates across two flights.
// Ordering: publications never overtake each other (a camera pipeline is a FIFO): a frame whose
// latency draw would publish it before its predecessor waits for it, and a jittered stamp that
// would go backwards is held at the previous stamp (both counted). Truth that is not valid or
// not finite is ignored with a warning and counted; no NaN ever leaves this node.
#include <algorithm>
#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include <topspin/messages.h>
#include <topspin/plugin.h>

#include "topspin/sim/observation_model.h"
#include "world_params.h"

namespace topspin::sim::nodes {

namespace {

constexpr Input<msg::BallState> kTruth{"truth", "True ball state (sim/BallWorld.truth)."};
constexpr Output<msg::BallObservation> kObservations{"observations", "3D ball positions as triangulation would give them."};
constexpr Output<msg::BallState> kExposureTruth{"exposure_truth", "True state at each published frame's true exposure."};

class ObservationModelNode final : public Node {
 public:
  static NodeSpec spec() {
    const ObservationModelOptions d;
    return NodeSpec("sim/ObservationModel",
                    "Truth -> 3D ball observations: 150 Hz exposures, noise, dropouts and bursts, hand and random "
                    "outliers, timestamp jitter, latency.")
        .input(kTruth)
        .output(kObservations)
        .output(kExposureTruth)
        .param(ParamSpec::real("rate", d.rate).unit("Hz").positive().max(2000).doc("Camera frame rate."))
        .param(ParamSpec::real("start_time", d.start_time).unit("s").range(0, 1e6).doc("True exposure time of frame 0."))
        .param(ParamSpec::reals("noise_sigma", {d.noise_sigma.x(), d.noise_sigma.y(), d.noise_sigma.z()})
                   .size(3)
                   .unit("m")
                   .range(0, 0.1)
                   .doc("Gaussian triangulation noise, 1 sigma per axis (x, y, z)."))
        .param(ParamSpec::real("dropout_probability", d.dropout_probability).range(0, 1).doc("Independent frame loss probability."))
        .param(ParamSpec::real("burst_start_probability", d.burst_start_probability)
                   .range(0, 1)
                   .doc("Probability per frame that a burst of losses starts (Gilbert chain)."))
        .param(ParamSpec::real("burst_mean_length", d.burst_mean_length)
                   .unit("frames")
                   .range(1, 1000)
                   .doc("Mean length of a loss burst (geometric)."))
        .param(ParamSpec::real("hand_window", d.hand_window)
                   .unit("s")
                   .range(0, 1)
                   .doc("After a human launch (serve, rally stroke) the detector may pick the hand for this long."))
        .param(ParamSpec::real("hand_outlier_probability", d.hand_outlier_probability)
                   .range(0, 1)
                   .doc("Probability per frame inside the hand window of a false detection on the hand/racket."))
        .param(ParamSpec::real("hand_offset_min", d.hand_offset_min).unit("m").range(0, 2).doc("Distance of the hand detection from the ball, from ..."))
        .param(ParamSpec::real("hand_offset_max", d.hand_offset_max).unit("m").range(0, 2).doc("... to (on the player's side, +x)."))
        .param(ParamSpec::real("random_outlier_probability", d.random_outlier_probability)
                   .range(0, 1)
                   .doc("Probability per frame of a false detection anywhere."))
        .param(ParamSpec::real("random_outlier_sigma", d.random_outlier_sigma)
                   .unit("m")
                   .range(0, 5)
                   .doc("Offset of a random outlier from the ball, 1 sigma per axis."))
        .param(ParamSpec::real("timestamp_jitter_sigma", d.timestamp_jitter_sigma)
                   .unit("s")
                   .range(0, 0.01)
                   .doc("Gaussian jitter of the stamped exposure time."))
        .param(ParamSpec::real("latency_mean", d.latency_mean).unit("s").range(0, 1).doc("Mean delay from exposure to publication."))
        .param(ParamSpec::real("latency_sigma", d.latency_sigma).unit("s").range(0, 0.1).doc("Its Gaussian scatter."))
        .param(ParamSpec::real("latency_min", d.latency_min).unit("s").range(0, 1).doc("Lower bound of the latency."))
        .param(ParamSpec::reals("visible_min", {d.visible.min().x(), d.visible.min().y(), d.visible.min().z()})
                   .size(3)
                   .unit("m")
                   .range(-10, 10)
                   .doc("Corner of the box in which the cameras see the ball ..."))
        .param(ParamSpec::reals("visible_max", {d.visible.max().x(), d.visible.max().y(), d.visible.max().z()})
                   .size(3)
                   .unit("m")
                   .range(-10, 10)
                   .doc("... and the opposite corner."))
        .param(ParamSpec::text("camera_label", "observation_model")
                   .doc("Written into BallObservation.cameras (what triangulation would list as the cameras used)."))
        .doc("Replace this node by cameras + detectors + triangulation to get observations through image "
             "processing; see docs/sim.md.")
        .rule([](const Params& p) {
          if (p.real("hand_offset_max") < p.real("hand_offset_min"))
            throw std::invalid_argument("parameter 'hand_offset_max' must be >= 'hand_offset_min'");
          if (!(vector3_param(p, "visible_min").array() < vector3_param(p, "visible_max").array()).all())
            throw std::invalid_argument("parameters 'visible_min' and 'visible_max': every coordinate of visible_min "
                                        "must be below visible_max");
        });
  }

  void configure(NodeContext& ctx) override {
    const Params& p = ctx.params();
    ObservationModelOptions o;
    o.rate = p.real("rate");
    o.start_time = p.real("start_time");
    o.noise_sigma = vector3_param(p, "noise_sigma");
    o.dropout_probability = p.real("dropout_probability");
    o.burst_start_probability = p.real("burst_start_probability");
    o.burst_mean_length = p.real("burst_mean_length");
    o.hand_window = p.real("hand_window");
    o.hand_outlier_probability = p.real("hand_outlier_probability");
    o.hand_offset_min = p.real("hand_offset_min");
    o.hand_offset_max = p.real("hand_offset_max");
    o.random_outlier_probability = p.real("random_outlier_probability");
    o.random_outlier_sigma = p.real("random_outlier_sigma");
    o.timestamp_jitter_sigma = p.real("timestamp_jitter_sigma");
    o.latency_mean = p.real("latency_mean");
    o.latency_sigma = p.real("latency_sigma");
    o.latency_min = p.real("latency_min");
    const Eigen::Vector3d lo = vector3_param(p, "visible_min"), hi = vector3_param(p, "visible_max");
    o.visible = Eigen::AlignedBox3d(lo, hi);
    o.include_truth = true;
    o.seed = ctx.seed();
    model_.emplace(o);  // the ranges and the spec's rule leave nothing for it to refuse
    camera_label_ = p.text("camera_label");
    ctx.on(kTruth, [this, &ctx](const msg::BallState& m, Time stamp) { on_truth(ctx, m, stamp); });
  }

  void stop(NodeContext& ctx) override {
    if (!model_) return;
    ctx.report("frames", model_->frames_seen());
    ctx.report("frames_dropped", model_->frames_dropped());
    ctx.report("dropout_fraction",
               model_->frames_seen() > 0 ? static_cast<double>(model_->frames_dropped()) / model_->frames_seen() : 0.0);
    ctx.report("observations", published_);
    ctx.report("outliers", outliers_);
    ctx.report("late_publications", late_);
    ctx.report("stamps_held", stamps_held_);
    ctx.report("truth_ignored", ignored_);
  }

 private:
  void on_truth(NodeContext& ctx, const msg::BallState& m, Time stamp) {
    const double t = stamp.to_seconds();
    if (!m.valid || !m.position.allFinite() || !m.velocity.allFinite() || !m.spin.allFinite() || !std::isfinite(t)) {
      ++ignored_;
      if (ignored_ <= 3 || ignored_ % 1000 == 0) {
        ctx.log().warn("truth at {} ignored: {} ({} so far)", to_string(stamp), m.valid ? "not finite" : "not valid",
                       ignored_);
      }
      return;
    }
    if (m.sample == msg::BallState::Sample::kLaunch) {
      WorldEvent launch;
      launch.type = EventType::kLaunch;
      launch.t = t;
      launch.launch_kind = m.event == to_string(LaunchKind::kServe)         ? LaunchKind::kServe
                           : m.event == to_string(LaunchKind::kRallyStroke) ? LaunchKind::kRallyStroke
                                                                            : LaunchKind::kBallMachine;
      model_->on_event(launch);
    }
    TruthSample s;
    s.ball.t = t;
    s.ball.position = m.position;
    s.ball.velocity = m.velocity;
    s.ball.spin = m.spin;
    // One "rally" per flight for the model: it never interpolates across two flights.
    s.rally = static_cast<int>(m.flight);
    s.flight = static_cast<int>(m.flight);
    out_.clear();
    model_->on_sample(s, &out_);
    for (const Observation& o : out_) schedule(ctx, o, m.flight);
  }

  void schedule(NodeContext& ctx, const Observation& o, std::int64_t flight) {
    Time stamp = Time::from_seconds(o.exposure_time);
    if (have_stamp_ && stamp < last_stamp_) {
      stamp = last_stamp_;
      ++stamps_held_;
    }
    Time truth_stamp = Time::from_seconds(o.true_exposure_time);
    if (have_stamp_ && truth_stamp < last_truth_stamp_) truth_stamp = last_truth_stamp_;
    Time when = Time::from_seconds(o.publish_time);
    if (have_stamp_ && when < last_publish_) when = last_publish_;
    if (when < ctx.now()) {
      when = ctx.now();
      ++late_;
    }
    have_stamp_ = true;
    last_stamp_ = stamp;
    last_truth_stamp_ = truth_stamp;
    last_publish_ = when;

    msg::BallObservation obs;
    obs.position = o.position;
    obs.cameras = {camera_label_};
    obs.flight = flight;
    std::optional<msg::BallState> truth;
    if (o.truth && ctx.connected(kExposureTruth.name)) {
      msg::BallState b;
      b.valid = true;
      b.position = o.truth->position;
      b.velocity = o.truth->velocity;
      b.spin = o.truth->spin;
      b.flight = flight;
      b.outlier = o.outlier;
      truth = std::move(b);
    }
    ctx.call_at(when, [this, &ctx, stamp, truth_stamp, outlier = o.outlier, obs = std::move(obs),
                       truth = std::move(truth)]() mutable {
      if (truth) ctx.publish(kExposureTruth, truth_stamp, std::move(*truth));
      ctx.publish(kObservations, stamp, std::move(obs));
      ++published_;
      if (outlier) ++outliers_;
    });
  }

  std::optional<ObservationModel> model_;
  std::string camera_label_;
  std::vector<Observation> out_;
  bool have_stamp_ = false;
  Time last_stamp_, last_truth_stamp_, last_publish_;
  std::uint64_t published_ = 0, outliers_ = 0, late_ = 0, stamps_held_ = 0, ignored_ = 0;
};

}  // namespace

TOPSPIN_REGISTER_NODE(ObservationModelNode);

}  // namespace topspin::sim::nodes
