// eval/FlightMerge — merges the streams of several simulated sessions (e.g. nine sim/BallWorld
// ball machines, one per Table 4.4 setting, each with its sim/ObservationModel) into one
// session whose flight ids stay unique, so one chain of estimators sees every setting's balls
// and one evaluator scores them in one run (graphs/estimators_ab.yaml).
//   consumes  observations  : topspin.BallObservation  fan-in (optional), one edge per session
//             truth         : topspin.BallState        fan-in (optional)
//             flight_labels : sim.FlightLabel          fan-in (optional)
//   produces  merged_observations, merged_truth, merged_flight_labels: the same messages, flight
//             id renumbered
//   params    sessions (node names, in order), id_stride
// Renumbering: a message from the k-th session (0-based, the session of a packet is the node
// that published it, matched against `sessions`) gets flight' = flight + k * id_stride (ids < 0
// stay). Every stream is renumbered the same way, so observations, truth and labels still join.
// The sessions must not overlap in time (stagger the worlds' first_ball_time and give them a
// period of n x the wanted one): a merged output never goes back in time. A packet whose stamp
// would go back on its output (overlapping sessions) is dropped with a warning and counted
// (summary `dropped_out_of_order`), as is a packet from a node not in `sessions`.
#include <algorithm>

#include <topspin/messages.h>
#include <topspin/plugin.h>


namespace topspin::eval::nodes {
namespace {

class FlightMergeNode final : public Node {
 public:
  static NodeSpec spec() {
    NodeSpec s("eval/FlightMerge",
               "Merges several simulated sessions into one stream with unique flight ids (id + k * id_stride).");
    s.add_input(PortSpec{"observations", "topspin.BallObservation", "Observations of each session.", true, true});
    s.add_input(PortSpec{"truth", "topspin.BallState", "Truth states of each session.", true, true});
    s.add_input(PortSpec{"flight_labels", "sim.FlightLabel", "Flight labels of each session.", true, true});
    s.add_output(PortSpec{"merged_observations", "topspin.BallObservation", "Merged observations."});
    s.add_output(PortSpec{"merged_truth", "topspin.BallState", "Merged truth states."});
    s.add_output(PortSpec{"merged_flight_labels", "sim.FlightLabel", "Merged flight labels."});
    s.param(ParamSpec::texts("sessions", {}).required()
                .doc("Node names of the sessions in order: the k-th one's flights get id + k * id_stride. Each "
                     "session's observation model and world are listed under one name each (any of them)."))
        .param(ParamSpec::texts("session_aliases", {})
                   .doc("'node=session' entries: other publishing nodes of a session (its world when `sessions` "
                        "names the observation models)."))
        .param(ParamSpec::integer("id_stride", 1000000).range(1, 1000000000000).doc("Flight id offset between sessions."));
    s.rule([](const Params& p) {
      const auto& names = p.texts("sessions");
      for (const auto& a : p.texts("session_aliases")) {
        const auto eq = a.find('=');
        if (eq == std::string::npos || std::find(names.begin(), names.end(), a.substr(eq + 1)) == names.end())
          throw std::invalid_argument("parameter 'session_aliases': entries are 'node=session' with a session of "
                                      "parameter 'sessions', not '" + a + "'");
      }
    });
    return s;
  }

  void configure(NodeContext& ctx) override {
    const auto& names = ctx.params().texts("sessions");
    for (std::size_t k = 0; k < names.size(); ++k) index_[names[k]] = static_cast<std::int64_t>(k);
    for (const auto& a : ctx.params().texts("session_aliases")) {
      const auto eq = a.find('=');  // 'node=session' with a listed session: a rule of the spec
      index_[a.substr(0, eq)] = index_.at(a.substr(eq + 1));
    }
    stride_ = ctx.params().integer("id_stride");
    ctx.on_packet_from("observations", [this, &ctx](const Packet& p, const std::string& from) {
      forward<msg::BallObservation>(ctx, p, from, "observations", last_obs_);
    });
    ctx.on_packet_from("truth", [this, &ctx](const Packet& p, const std::string& from) {
      forward<msg::BallState>(ctx, p, from, "truth", last_truth_);
    });
    ctx.on_packet_from("flight_labels", [this, &ctx](const Packet& p, const std::string& from) {
      forward<msg::SimFlightLabel>(ctx, p, from, "flight_labels", last_label_);
    });
  }

  void stop(NodeContext& ctx) override {
    ctx.report("forwarded", forwarded_);
    ctx.report("dropped_out_of_order", dropped_order_);
    ctx.report("dropped_unknown_session", dropped_unknown_);
  }

 private:
  template <class T>
  void forward(NodeContext& ctx, const Packet& p, const std::string& from, const char* port, std::optional<Time>& last) {
    const std::string node = from.substr(0, from.find('.'));
    auto it = index_.find(node);
    if (it == index_.end()) {
      if (++dropped_unknown_ <= 5) ctx.log().warn("{} is not a listed session; its {} are dropped", node, port);
      return;
    }
    if (last && p.stamp < *last) {
      if (++dropped_order_ <= 5)
        ctx.log().warn("{} from {} at {} is older than the last merged one ({}): sessions overlap; dropped", port, node,
                       to_string(p.stamp), to_string(*last));
      return;
    }
    last = p.stamp;
    T m = p.get<T>();
    if (m.flight >= 0) m.flight += it->second * stride_;
    ctx.publish_packet(std::string("merged_") + port, make_packet<T>(p.stamp, std::move(m)));
    ++forwarded_;
  }

  std::map<std::string, std::int64_t> index_;
  std::int64_t stride_ = 1000000;
  std::optional<Time> last_obs_, last_truth_, last_label_;
  std::int64_t forwarded_ = 0, dropped_order_ = 0, dropped_unknown_ = 0;
};

TOPSPIN_REGISTER_NODE(FlightMergeNode);

}  // namespace
}  // namespace topspin::eval::nodes
