// eval/TruthSpinAfterLead — a measurement tool for the closed loop: passes a spin source's
// estimates through until the predicted hit is `lead` seconds away, and from then on, for the
// rest of that flight, the world's true spin instead. Run at several leads it tells how early a
// consumer needs the right spin (docs/spin.md, "In the rally").
//   consumes  estimate   : topspin.SpinEstimate       the spin source's estimates (they drive the
//                                                     output: one per estimate, same stamp)
//             truth      : topspin.BallState          the simulator's truth (sim/BallWorld.truth)
//             trajectory : topspin.PredictedTrajectory the predictor's output, whose hitting time
//                                                     gives the lead (a cycle through the
//                                                     predictor: give this edge a delay)
//   produces  spin       : topspin.SpinEstimate       the estimate, or from the lead on the true
//                                                     spin at the estimate's stamp (valid,
//                                                     confidence 1, no fitted_k_m: not rescaled)
//   params    lead [s]: 0 never switches; a lead longer than any flight switches at the first
//             prediction that reaches the plane
// The switch is decided by the latest prediction that reaches the plane (status ok) with a
// hitting time after the estimate's stamp. It latches for the estimate's flight: the true spin
// moves the predicted hitting time, and a switch that undid itself would measure a mix.
// The truth spin is the latest truth state at or before the estimate's stamp (a state of the
// same ball: at a contact the state after it, as the truth stream orders them); the truth
// states of the last second are kept. Without a truth state yet, the estimate passes.
#include <algorithm>
#include <deque>
#include <optional>

#include <topspin/messages.h>
#include <topspin/plugin.h>

namespace topspin::eval::nodes {
namespace {

class TruthSpinAfterLeadNode final : public Node {
 public:
  static constexpr Input<msg::SpinEstimate> kSpin{"estimate", "Spin estimates (passed through before the lead)."};
  static constexpr Input<msg::BallState> kTruth{"truth", "The simulator's true ball state (its spin)."};
  static constexpr Input<msg::PredictedTrajectory> kTrajectory{
      "trajectory", "Predictions whose hitting time decides the switch (a delayed edge from the predictor)."};
  static constexpr Output<msg::SpinEstimate> kOut{"spin", "The estimate, or the true spin from the lead on."};

  static NodeSpec spec() {
    NodeSpec s("eval/TruthSpinAfterLead",
               "Spin estimates until the predicted hit is `lead` away, then the world's true spin (measurement tool).");
    s.input(kSpin).input(kTruth).input(kTrajectory).output(kOut);
    s.param(ParamSpec::real("lead", 0.3).unit("s").range(0, 100)
                .doc("From this long before the predicted hit on, the true spin replaces the estimate for the rest of "
                     "the flight; 0: never."));
    return s;
  }

  void configure(NodeContext& ctx) override {
    lead_ = Duration::seconds(ctx.params().real("lead"));
    ctx.on(kTruth, [this](const msg::BallState& m, Time stamp) {
      if (!m.valid || !m.spin.allFinite()) return;
      truth_.push_back({stamp, m.spin});
      while (!truth_.empty() && stamp - truth_.front().stamp > Duration::seconds(1.0)) truth_.pop_front();
    });
    ctx.on(kTrajectory, [this](const msg::PredictedTrajectory& m, Time) { trajectory_ = m; });
    ctx.on(kSpin, [this, &ctx](const msg::SpinEstimate& m, Time stamp) {
      if (latched_flight_ && *latched_flight_ != m.flight) latched_flight_.reset();
      if (!latched_flight_ && lead_.ns > 0 && trajectory_ && trajectory_->ok() && trajectory_->hitting_time > stamp &&
          trajectory_->hitting_time - stamp <= lead_) {
        latched_flight_ = m.flight;
        ++switched_flights_;
        lead_sum_s_ += (trajectory_->hitting_time - stamp).to_seconds();
      }
      const Eigen::Vector3d* truth = latched_flight_ ? truth_at(stamp) : nullptr;
      if (!truth) {
        ctx.publish(kOut, stamp, m);
        ++passed_;
        return;
      }
      msg::SpinEstimate out;
      out.valid = true;
      out.spin = *truth;
      out.confidence = 1.0;
      out.flight = m.flight;
      out.note = "true spin (eval/TruthSpinAfterLead)";
      ctx.publish(kOut, stamp, std::move(out));
      ++true_published_;
    });
  }

  void stop(NodeContext& ctx) override {
    ctx.report("estimates_passed", passed_);
    ctx.report("true_spins_published", true_published_);
    ctx.report("switched_flights", switched_flights_);
    ctx.report("lead_at_switch_mean_s", switched_flights_ > 0 ? lead_sum_s_ / static_cast<double>(switched_flights_) : 0.0);
  }

 private:
  struct TruthSpin {
    Time stamp;
    Eigen::Vector3d spin;
  };

  const Eigen::Vector3d* truth_at(Time stamp) const {
    auto it = std::upper_bound(truth_.begin(), truth_.end(), stamp,
                               [](Time t, const TruthSpin& s) { return t < s.stamp; });
    if (it == truth_.begin()) return nullptr;
    return &std::prev(it)->spin;
  }

  Duration lead_;
  std::deque<TruthSpin> truth_;
  std::optional<msg::PredictedTrajectory> trajectory_;
  std::optional<std::int64_t> latched_flight_;
  std::int64_t passed_ = 0, true_published_ = 0, switched_flights_ = 0;
  double lead_sum_s_ = 0;
};

TOPSPIN_REGISTER_NODE(TruthSpinAfterLeadNode);

}  // namespace
}  // namespace topspin::eval::nodes
