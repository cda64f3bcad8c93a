#include "estimator_node.h"

#include <cmath>
#include <cstdio>

namespace topspin::estimation::nodes {

NodeSpec EstimatorNode::base_spec(std::string type, std::string summary) {
  NodeSpec s(std::move(type), std::move(summary));
  s.input(kObservations).input(kSpin).output(kState).output(kTiming);
  s.param(ParamSpec::reals("default_spin", {0.0, 0.0, 0.0}).size(3).unit("rad/s").range(-2000, 2000)
              .doc("Spin input when no valid spin estimate of the current flight has arrived (table frame; topspin "
                   "on an incoming ball has w_y < 0)."));
  add_params<SpinInputFilter>(s);
  add_segmenter_params(s);
  s.doc(
      "Same ports for every estimator: switch estimators by changing `type:` only. One state per observation "
      "(same stamp); `valid: false` with a note is the explicit no-estimate state (too few observations, rejected "
      "input). Flights are segmented inside the node (observation flight ids honoured; gaps, jumps, reversals; the "
      "estimator restarts after each table bounce). See docs/estimation.md.");
  return s;
}

void EstimatorNode::configure(NodeContext& ctx) {
  const Params& p = ctx.params();
  estimator_ = make_estimator(p);
  book_.emplace(segmenter_from_params(p));
  const auto& ds = p.reals("default_spin");
  default_spin_ = Eigen::Vector3d(ds[0], ds[1], ds[2]);
  const SpinInputFilter spin_filter = params_as<SpinInputFilter>(p);
  min_spin_confidence_ = spin_filter.min_confidence;
  max_spin_ = spin_filter.max_spin;
  estimator_->set_spin(default_spin_);
  ctx.on(kObservations, [this, &ctx](const msg::BallObservation& o, Time stamp) { on_observation(ctx, o, stamp); });
  ctx.on(kSpin, [this](const msg::SpinEstimate& s, Time stamp) {
    // Keep only usable estimates; an invalid one does not replace a valid one of the same flight.
    if (!s.valid || !s.spin.allFinite() || !std::isfinite(s.confidence) || s.confidence < min_spin_confidence_) return;
    if (!plausible_spin(s.spin, max_spin_)) {
      ++implausible_spin_;
      return;
    }
    spin_ = s;
    spin_stamp_ = stamp;
  });
}

void EstimatorNode::publish_invalid(NodeContext& ctx, Time stamp, msg::BallState::Invalid why, std::string note,
                                    double seconds) {
  msg::BallState out;
  out.valid = false;
  out.invalid = why;
  out.after_bounce = book_->post_bounce();
  out.flight = book_->flight();
  out.spin = estimator_->spin();
  out.note = std::move(note);
  ctx.publish(kState, stamp, std::move(out));
  if (ctx.connected(kTiming.name)) ctx.publish(kTiming, stamp, Scalar{seconds, ctx.name()});
}

void EstimatorNode::on_observation(NodeContext& ctx, const msg::BallObservation& o, Time stamp) {
  if (!o.position.allFinite()) {
    ++rejected_nonfinite_;
    std::string why = "rejected " + describe_observation(o, stamp) + ": non-finite position; no estimate";
    warnings_.warn(ctx, why);
    publish_invalid(ctx, stamp, msg::BallState::Invalid::kNonFinitePosition, std::move(why), 0.0);
    return;
  }
  if (last_stamp_ && !(stamp > *last_stamp_)) {
    ++rejected_time_;
    std::string why = "rejected " + describe_observation(o, stamp) + ": time not after the previous observation (" +
                      to_string(*last_stamp_) + "); no estimate";
    warnings_.warn(ctx, why);
    publish_invalid(ctx, stamp, msg::BallState::Invalid::kTimeNotAfter, std::move(why), 0.0);
    return;
  }
  last_stamp_ = stamp;
  timer_.begin();
  const FlightSplitter::Step step = book_->add(o, stamp);
  if (step.new_flight) {
    ++flights_;
    estimator_->reset();
  } else if (step.bounce) {
    ++bounces_;
    estimator_->reset();
  }
  Eigen::Vector3d spin = default_spin_;
  if (spin_ && spin_stamp_ >= step.flight_start) {
    bool rescaled = false;
    spin = spin_for_model(*spin_, model_k_m(), &rescaled);
    ++spin_used_;
    if (rescaled && !warned_rescale_) {
      warned_rescale_ = true;
      ctx.log().warn("spin estimates were fitted with another k_M ({}); rescaled to this node's k_M = {:.6g} so that "
                     "the Magnus acceleration is the fitted one. Set the same ball.k_m in the spin source and here (settings.ball.k_m).",
                     spin_->note, model_k_m());
    }
  }
  estimator_->set_spin(spin);
  const StateEstimate est = estimator_->update(to_observation(o, stamp));
  const double seconds = timer_.end();

  msg::BallState out;
  out.flight = step.flight;
  out.observations = est.observations_used;
  out.spin = est.state.spin;
  out.after_bounce = book_->post_bounce();
  char note[200];
  if (est.has_estimate()) {
    ++estimates_;
    out.valid = true;
    out.position = est.state.position;
    out.velocity = est.state.velocity;
    fill_state(out);
    std::snprintf(note, sizeof(note), "%s: %d observations, %s", std::string(estimator_->name()).c_str(),
                  est.observations_used, book_->post_bounce() ? "after a bounce" : "before the bounce");
    out.note = note;
  } else {
    ++no_estimates_;
    out.valid = false;
    if (!est.warning.empty()) {
      out.invalid = msg::BallState::Invalid::kEstimatorFailed;
      out.note = est.warning;
      warnings_.warn(ctx, est.warning);
    } else {
      out.invalid = msg::BallState::Invalid::kTooFewObservations;
      std::snprintf(note, sizeof(note), "%s: no estimate yet (%d observation(s) in this %s)",
                    std::string(estimator_->name()).c_str(), estimator_->accepted_count(),
                    book_->post_bounce() ? "post-bounce segment" : "flight");
      out.note = note;
    }
  }
  ctx.publish(kState, stamp, std::move(out));
  if (ctx.connected(kTiming.name)) ctx.publish(kTiming, stamp, Scalar{seconds, ctx.name()});
  after_update(ctx, est, stamp, step.flight, book_->bounced_on_robot_half());
}

void EstimatorNode::stop(NodeContext& ctx) {
  ctx.report("estimator", std::string(estimator_ ? estimator_->name() : ""));
  ctx.report("estimates", estimates_);
  ctx.report("no_estimates", no_estimates_);
  ctx.report("rejected_non_finite", rejected_nonfinite_);
  ctx.report("rejected_time", rejected_time_);
  ctx.report("flights", flights_);
  ctx.report("bounces", bounces_);
  ctx.report("updates_with_spin_input", spin_used_);
  ctx.report("implausible_spin_inputs", implausible_spin_);
  ctx.report("warnings", warnings_.count());
  timer_.report(ctx);
}

}  // namespace topspin::estimation::nodes
