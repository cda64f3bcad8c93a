// estimation/OutlierFilter — removes observations that do not belong to the ball's trajectory
// (dissertation Appendix B section IV-B), in front of any estimator or spin source.
//   consumes  observations : topspin.BallObservation (raw, any number of flights)
//   produces  filtered : topspin.BallObservation (the accepted ones, unchanged, with their
//             own stamps, in time order), timing : topspin.Scalar (compute time per input)
//   params    startup_count, queue_size, degree, threshold, confirm_count, confirm_threshold,
//             confirm_window, old_confirm_count, max_speed, gravity, startup_bounce_consensus, max_gap, ball_radius,
//             normal_restitution (OutlierFilterOptions), flush_after
// Latency: the first `startup_count` observations of a flight are checked backwards together and
// then released at once (so estimators start that many frames late); afterwards each accepted
// observation is released as it comes, except after a rejected one: then the next observations
// are held back until the old trajectory is confirmed (old_confirm_count of them fit it: one
// frame of delay) or a new piece is (confirm_count mutually consistent ones, RANSAC). A flight's held-back start-up buffer is also released
// `flush_after` seconds after the last input (the end of a short flight), by a one-shot call.
// Non-finite positions and repeated stamps are rejected (counted, warned, never released).
// Library: plugins/estimation/lib/include/topspin/estimation/outlier_filter.h.
#include <map>

#include <topspin/plugin.h>

#include "node_common.h"
#include "topspin/estimation/outlier_filter.h"

namespace topspin::estimation::nodes {
namespace {

class OutlierFilterNode final : public Node {
 public:
  static constexpr Input<msg::BallObservation> kIn{"observations", "Raw 3D ball positions."};
  static constexpr Output<msg::BallObservation> kOut{"filtered", "Accepted 3D ball positions (same messages)."};
  static constexpr Output<Scalar> kTiming{"timing", "Compute time of each input [s] (label: node name)."};

  static NodeSpec spec() {
    const OutlierFilterOptions d;
    NodeSpec s("estimation/OutlierFilter",
               "Outlier filter of Appendix B IV-B (backward start-up check, then forward check); usable in front of "
               "any estimator.");
    s.input(kIn).output(kOut).output(kTiming);
    s.param(ParamSpec::integer("startup_count", d.startup_count).range(3, 1000)
                .doc("Observations buffered for the backward start-up check (>= queue_size + 1); the paper uses 20."))
        .param(ParamSpec::integer("queue_size", d.queue_size).range(2, 1000)
                   .doc("Observations in the fitted queue (>= degree + 1); the paper uses 5."))
        .param(ParamSpec::integer("degree", d.degree).range(1, 3).doc("Degree of the queue polynomial."))
        .param(ParamSpec::real("threshold", d.threshold).unit("m").range(1e-4, 10)
                   .doc("Largest distance between prediction and observation for an inlier."))
        .param(ParamSpec::integer("confirm_count", d.confirm_count).range(2, 1000)
                   .doc("Smallest consensus of held-back observations (ballistic line) that starts a new trajectory piece."))
        .param(ParamSpec::real("confirm_threshold", d.confirm_threshold).unit("m").range(1e-4, 10)
                   .doc("Largest distance of a new-piece consensus member from the consensus' ballistic line fit."))
        .param(ParamSpec::integer("confirm_window", d.confirm_window).range(2, 1000)
                   .doc("Held-back observations searched for a new piece (>= confirm_count); older ones are rejected."))
        .param(ParamSpec::integer("old_confirm_count", d.old_confirm_count).range(1, 1000)
                   .doc("Consecutive observations fitting the old trajectory, after a rejected one, before it is trusted "
                        "again (1: at once; 2 holds back a single stray detection, such as the hand, that happens to lie on the old trajectory)."))
        .param(ParamSpec::real("max_speed", d.max_speed).unit("m/s").range(0.1, 1000)
                   .doc("Largest speed of a new-piece hypothesis."))
        .param(ParamSpec::boolean("startup_bounce_consensus", d.startup_bounce_consensus)
                   .doc("Start-up: decide the observations before a bounce by the consensus search (false: by the "
                        "mirrored prediction, the paper's walk)."))
        .param(ParamSpec::real("gravity", d.gravity).unit("m/s^2").range(0, 100)
                   .doc("Gravity subtracted along -z before every fit (ballistic prior); 0: plain polynomials."))
        .param(ParamSpec::real("max_gap", d.max_gap).unit("s").range(1e-3, 100).doc("A time gap longer than this starts a new flight."))
        .param(ParamSpec::real("ball_radius", d.ball_radius).unit("m").range(0, 0.1)
                   .doc("Ball radius of the bounce-aware prediction."))
        .param(ParamSpec::real("normal_restitution", d.normal_restitution).range(0, 1.5)
                   .doc("Normal restitution of the bounce-aware prediction."))
        .param(ParamSpec::real("flush_after", d.max_gap).unit("s").range(1e-3, 100)
                   .doc("Release what is buffered this long (run clock) after the last input."));
    domain_params::add_table_params(s);  // only surface_z matters here: the bounce-aware prediction's surface
    s.rule([](const Params& p) { (void)OutlierFilter(options_from(p)); });
    return s;
  }

  // The filter's options for validated parameters; the spec's rule builds the filter once, so an
  // option it refuses (queue_size against degree, startup_count against queue_size, ...) is a
  // validation error.
  static OutlierFilterOptions options_from(const Params& p) {
    OutlierFilterOptions o;
    o.startup_count = static_cast<int>(p.integer("startup_count"));
    o.queue_size = static_cast<int>(p.integer("queue_size"));
    o.degree = static_cast<int>(p.integer("degree"));
    o.threshold = p.real("threshold");
    o.confirm_count = static_cast<int>(p.integer("confirm_count"));
    o.confirm_threshold = p.real("confirm_threshold");
    o.confirm_window = static_cast<int>(p.integer("confirm_window"));
    o.old_confirm_count = static_cast<int>(p.integer("old_confirm_count"));
    o.max_speed = p.real("max_speed");
    o.gravity = p.real("gravity");
    o.startup_bounce_consensus = p.boolean("startup_bounce_consensus");
    o.max_gap = p.real("max_gap");
    o.ball_radius = p.real("ball_radius");
    o.surface_z = domain_params::table_from_params(p).surface_z;
    o.normal_restitution = p.real("normal_restitution");
    return o;
  }

  void configure(NodeContext& ctx) override {
    const Params& p = ctx.params();
    const OutlierFilterOptions o = options_from(p);
    flush_after_ = Duration::seconds(p.real("flush_after"));
    filter_.emplace(o);  // the spec's rule built it once: nothing left to refuse
    ctx.on(kIn, [this, &ctx](const msg::BallObservation& o, Time stamp) { on_input(ctx, o, stamp); });
  }

  void stop(NodeContext& ctx) override {
    ctx.report("inputs", inputs_);
    ctx.report("released", released_);
    ctx.report("rejected", static_cast<std::int64_t>(filter_->rejected_count()));
    ctx.report("rejected_non_finite", nonfinite_);
    ctx.report("rejected_time", bad_time_);
    ctx.report("still_buffered", static_cast<std::int64_t>(pending_.size()));
    ctx.report("warnings", warnings_.count());
    timer_.report(ctx);
  }

 private:
  void on_input(NodeContext& ctx, const msg::BallObservation& o, Time stamp) {
    ++inputs_;
    if (!o.position.allFinite()) {
      ++nonfinite_;
      warnings_.warn(ctx, "rejected " + describe_observation(o, stamp) + ": non-finite position");
      filter_->add(to_observation(o, stamp));  // counted as rejected there
      return;
    }
    if (last_stamp_ && !(stamp > *last_stamp_)) {
      ++bad_time_;
      warnings_.warn(ctx, "rejected " + describe_observation(o, stamp) + ": time not after the previous input (" +
                              to_string(*last_stamp_) + ")");
      filter_->add(to_observation(o, stamp));
      return;
    }
    last_stamp_ = stamp;
    pending_.emplace(stamp.ns, o);
    timer_.begin();
    const std::vector<Observation> out = filter_->add(to_observation(o, stamp));
    const double seconds = timer_.end();
    release(ctx, out);
    if (ctx.connected(kTiming.name)) ctx.publish(kTiming, stamp, Scalar{seconds, ctx.name()});
    const std::uint64_t generation = ++generation_;
    ctx.call_at(ctx.now() + flush_after_, [this, &ctx, generation] {
      if (generation != generation_) return;  // a newer input came meanwhile
      release(ctx, filter_->flush());
      pending_.clear();
    });
  }

  void release(NodeContext& ctx, const std::vector<Observation>& out) {
    for (const auto& r : out) {
      const Time t = Time::from_seconds(r.t);
      auto it = pending_.find(t.ns);
      if (it == pending_.end()) continue;  // cannot happen: every released observation was an input
      ctx.publish(kOut, t, it->second);
      ++released_;
      pending_.erase(pending_.begin(), std::next(it));  // older ones were rejected
    }
  }

  std::optional<OutlierFilter> filter_;
  Duration flush_after_;
  std::map<std::int64_t, msg::BallObservation> pending_;  // inputs not yet released or rejected
  std::optional<Time> last_stamp_;
  std::uint64_t generation_ = 0;
  UpdateTimer timer_;
  WarningLog warnings_;
  std::int64_t inputs_ = 0, released_ = 0, nonfinite_ = 0, bad_time_ = 0;
};

TOPSPIN_REGISTER_NODE(OutlierFilterNode);

}  // namespace
}  // namespace topspin::estimation::nodes
