// What the policy plugin's nodes share: the rule-based strokes' ports and wiring.
#pragma once

#include <topspin/plugin.h>

#include <cstdint>
#include <string>

#include "stroke_messages.h"

namespace topspin::policy {

// The ports of the rule-based stroke nodes (policy/HeuristicStroke, policy/ModelStroke).
inline constexpr Input<msg::PredictedTrajectory> kRuleStrokeTrajectory{"trajectory", "Predicted flight to the hitting plane."};
inline constexpr Input<msg::StrokeOutcome> kRuleStrokeOutcome{
    "outcome", "Ignored (for interchangeability with policy/LearnedStroke): the referee's verdicts.", true};
inline constexpr Output<msg::StrokeTarget> kRuleStrokeTarget{"target", "Racket pose and velocity at hitting time."};

// The wiring the rule-based stroke nodes share (policy/HeuristicStroke, policy/ModelStroke): the
// outcome input is only counted (it is there so that the nodes swap with policy/LearnedStroke by
// one YAML line), and each prediction gets `stroke(prediction, state)`'s target, or an invalid
// target naming why when the prediction carries no usable ball state. Counters for stop().
struct StrokeCounters {
  std::int64_t targets = 0, invalid = 0, outcomes_ignored = 0;
  void report(NodeContext& ctx) const {
    ctx.report("targets", targets);
    ctx.report("invalid", invalid);
    ctx.report("outcomes_ignored", outcomes_ignored);
  }
};

template <class Stroke>
void publish_stroke_per_prediction(NodeContext& ctx, const Input<msg::PredictedTrajectory>& trajectory,
                                   const Input<msg::StrokeOutcome>& outcome, const Output<msg::StrokeTarget>& target,
                                   StrokeCounters& counters, Stroke stroke) {
  ctx.on(outcome, [&counters](const msg::StrokeOutcome&, Time) { ++counters.outcomes_ignored; });
  ctx.on(trajectory, [&ctx, &target, &counters, stroke](const msg::PredictedTrajectory& pred, Time stamp) {
    std::string why;
    const auto state = state_from_prediction(pred, &why);
    if (!state) {
      ++counters.invalid;
      ctx.publish(target, stamp, invalid_stroke_target(pred, why));
      return;
    }
    ctx.publish(target, stamp, stroke(pred, *state));
    ++counters.targets;
  });
}

}  // namespace topspin::policy
