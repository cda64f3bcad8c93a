// core/Relay, core/Ticker, core/Delay, core/Counter, core/NullSink, core/Synchronizer.
//
//   Relay         in: $T                  -> out: $T            passes every message on unchanged
//   Ticker        (source)                -> out: topspin.Scalar  period, count, phase, label
//   Delay         in: $T                  -> out: $T            delay (s), restamp
//   Counter       in: * (fan-in)                                counts per source; reports counts
//   NullSink      in: * (fan-in)                                discards
//   Synchronizer  <inputs...>: $T         -> out: topspin.Bundle[$T]
//                 groups messages of several inputs whose stamps lie within `tolerance`
#include <algorithm>
#include <map>

#include "topspin/plugin.h"

namespace topspin::core {
namespace {

PortSpec generic_in(std::string name, std::string doc, bool fan_in = false, std::string type = "$T") {
  PortSpec p{std::move(name), std::move(type), std::move(doc)};
  p.fan_in = fan_in;
  return p;
}

class Relay final : public Node {
 public:
  static NodeSpec spec() {
    return NodeSpec("core/Relay", "Passes every message on unchanged.")
        .add_input(generic_in("in", "Any message."))
        .add_output(PortSpec{"out", "$T", "The same messages, same stamps."});
  }
  void configure(NodeContext& ctx) override {
    ctx.on_packet("in", [&ctx](const Packet& p) { ctx.publish_packet("out", p); });
  }
};

class Ticker final : public Node {
 public:
  static NodeSpec spec() {
    return NodeSpec("core/Ticker", "Publishes a numbered tick every period.")
        .add_output(PortSpec{"out", std::string(Scalar::kTypeName), "value = tick number (0, 1, ...)"})
        .param(ParamSpec::real("period", 0.01).unit("s").positive().doc("Time between ticks."))
        .param(ParamSpec::integer("count", 0).min(0).doc("Ticks to publish; 0 = until the run ends."))
        .param(ParamSpec::real("phase", 0.0).unit("s").min(0).doc("Time of the first tick."))
        .param(ParamSpec::text("label", "tick").doc("Label of every tick."));
  }
  void configure(NodeContext& ctx) override {
    count_ = ctx.params().integer("count");
    label_ = ctx.params().text("label");
    ctx.add_timer(Duration::seconds(ctx.params().real("period")), [this, &ctx] { tick(ctx); },
                  Duration::seconds(ctx.params().real("phase")));
  }

 private:
  void tick(NodeContext& ctx) {
    ctx.publish_packet("out", make_packet(ctx.now(), Scalar{static_cast<double>(n_), label_}));
    ++n_;
    if (count_ > 0 && n_ >= count_) ctx.finish();
  }
  std::int64_t count_ = 0, n_ = 0;
  std::string label_;
};

class Delay final : public Node {
 public:
  static NodeSpec spec() {
    return NodeSpec("core/Delay", "Re-publishes every message after a fixed delay (models latency).")
        .add_input(generic_in("in", "Any message."))
        .add_output(PortSpec{"out", "$T", "The same messages, `delay` later."})
        .param(ParamSpec::real("delay", 0.001).unit("s").min(0).doc("Added delay."))
        .param(ParamSpec::boolean("restamp", false).doc("Also add the delay to the message stamp."));
  }
  void configure(NodeContext& ctx) override {
    delay_ = Duration::seconds(ctx.params().real("delay"));
    restamp_ = ctx.params().boolean("restamp");
    ctx.on_packet("in", [this, &ctx](const Packet& p) {
      Packet out = p;
      if (restamp_) out.stamp = out.stamp + delay_;
      ctx.call_at(ctx.now() + delay_, [&ctx, out] { ctx.publish_packet("out", out); });
    });
  }

 private:
  Duration delay_{};
  bool restamp_ = false;
};

class Counter final : public Node {
 public:
  static NodeSpec spec() {
    return NodeSpec("core/Counter", "Counts the messages it receives, per source; reports them in the summary.")
        .add_input(generic_in("in", "Any messages, from any number of edges.", true, "*"));
  }
  void configure(NodeContext& ctx) override {
    ctx.on_packet_from("in", [this](const Packet& p, const std::string& source) {
      ++total_;
      ++per_source_[source];
      if (!first_) first_ = p.stamp;
      last_ = p.stamp;
    });
  }
  void stop(NodeContext& ctx) override {
    ctx.report("count", total_);
    Json sources = Json::object();
    for (const auto& [s, n] : per_source_) sources[s] = n;
    ctx.report("per_source", sources);
    if (first_) {
      ctx.report("first_stamp_s", first_->to_seconds());
      ctx.report("last_stamp_s", last_.to_seconds());
    }
  }

 private:
  std::uint64_t total_ = 0;
  std::map<std::string, std::uint64_t> per_source_;
  std::optional<Time> first_;
  Time last_;
};

class NullSink final : public Node {
 public:
  static NodeSpec spec() {
    return NodeSpec("core/NullSink", "Discards every message (terminates outputs nobody needs).")
        .add_input(generic_in("in", "Any messages.", true, "*"));
  }
  void configure(NodeContext& ctx) override {
    ctx.on_packet("in", [](const Packet&) {});
  }
};

// Groups messages whose stamps lie within `tolerance` of a group's first stamp, one per input.
// A group is published (stamped with the stamp that opened it, so bundles leave in stamp order) once it has every input, or once it can no
// longer grow — every missing input has already delivered a later stamp (stamps are monotonic per
// edge), or `timeout` passed since the group's stamp — if it then has at least `min_inputs`
// members; otherwise it is dropped and counted. Groups are published in stamp order.
class Synchronizer final : public Node {
 public:
  static NodeSpec spec() {
    return NodeSpec("core/Synchronizer", "Groups messages of several inputs that lie within a time tolerance.")
        .add_output(PortSpec{"out", "topspin.Bundle[$T]", "One bundle per group, stamped with the stamp that opened the group."})
        .param(ParamSpec::texts("inputs", {}).required().doc("Input port names, e.g. [cam0, cam1, cam2, cam3]."))
        .param(ParamSpec::real("tolerance", 0.001).unit("s").min(0).doc("Largest stamp difference within a group."))
        .param(ParamSpec::integer("min_inputs", 0).min(0).doc("Smallest group published; 0 = all inputs."))
        .param(ParamSpec::real("timeout", 0.05).unit("s").positive().doc("Close an incomplete group this long after its stamp."))
        .dynamic_ports([](const Params& params, NodeSpec& spec) {
          const auto& names = params.texts("inputs");
          if (names.size() < 2) throw std::invalid_argument("'inputs' needs at least two port names");
          if (params.integer("min_inputs") > static_cast<std::int64_t>(names.size()))
            throw std::invalid_argument("'min_inputs' exceeds the number of inputs");
          for (const auto& n : names) {
            if (n == "out") throw std::invalid_argument("an input may not be called 'out'");
            spec.add_input(generic_in(n, "Messages to group."));
          }
        });
  }

  void configure(NodeContext& ctx) override {
    names_ = ctx.params().texts("inputs");
    tolerance_ = Duration::seconds(ctx.params().real("tolerance"));
    timeout_ = Duration::seconds(ctx.params().real("timeout"));
    const auto min_inputs = ctx.params().integer("min_inputs");
    min_inputs_ = min_inputs == 0 ? names_.size() : static_cast<std::size_t>(min_inputs);
    latest_.assign(names_.size(), std::nullopt);
    for (std::size_t i = 0; i < names_.size(); ++i) {
      if (!ctx.connected(names_[i])) continue;
      connected_.push_back(i);
      ctx.on_packet(names_[i], [this, i, &ctx](const Packet& p) { arrive(ctx, i, p); });
    }
    if (min_inputs_ > connected_.size()) min_inputs_ = connected_.size();
  }

  void stop(NodeContext& ctx) override {
    ctx.report("groups", published_);
    ctx.report("dropped_groups", dropped_);
    ctx.report("dropped_messages", dropped_messages_);
  }

 private:
  struct Group {
    Time anchor;
    std::vector<std::optional<Packet>> members;
    std::size_t size = 0;
  };

  void arrive(NodeContext& ctx, std::size_t input, const Packet& p) {
    latest_[input] = p.stamp;
    Group* home = nullptr;
    for (auto& g : groups_) {
      if (!g.members[input] && p.stamp >= g.anchor - tolerance_ && p.stamp <= g.anchor + tolerance_) {
        home = &g;
        break;
      }
    }
    if (!home) {
      if (!groups_.empty() && p.stamp < groups_.back().anchor - tolerance_) {
        ++dropped_messages_;  // older than every open group it could join: it can only be late
      } else {
        Group g;
        g.anchor = p.stamp;
        g.members.resize(names_.size());
        groups_.push_back(std::move(g));
        std::sort(groups_.begin(), groups_.end(), [](const Group& a, const Group& b) { return a.anchor < b.anchor; });
        for (auto& gg : groups_)
          if (gg.anchor == p.stamp && !gg.members[input]) home = &gg;
        const Time deadline = p.stamp + timeout_;
        ctx.call_at(std::max(deadline, ctx.now()), [this, &ctx] { flush(ctx); });
      }
    }
    if (home) {
      home->members[input] = p;
      ++home->size;
    }
    flush(ctx);
  }

  bool closed(const Group& g, Time now) const {
    if (g.size == connected_.size()) return true;
    if (now >= g.anchor + timeout_) return true;
    for (std::size_t i : connected_) {
      if (g.members[i]) continue;
      if (!latest_[i] || *latest_[i] <= g.anchor + tolerance_) return false;
    }
    return true;
  }

  void flush(NodeContext& ctx) {
    while (!groups_.empty() && closed(groups_.front(), ctx.now())) {
      Group g = std::move(groups_.front());
      groups_.erase(groups_.begin());
      if (g.size < min_inputs_ || g.size == 0) {
        ++dropped_;
        dropped_messages_ += g.size;
        continue;
      }
      Bundle b;
      for (std::size_t i = 0; i < names_.size(); ++i) {
        if (!g.members[i]) continue;
        b.sources.push_back(names_[i]);
        b.items.push_back(std::move(*g.members[i]));
      }
      ++published_;
      ctx.publish_packet("out", make_packet(g.anchor, std::move(b)));
    }
  }

  std::vector<std::string> names_;
  std::vector<std::size_t> connected_;
  Duration tolerance_{}, timeout_{};
  std::size_t min_inputs_ = 0;
  std::vector<std::optional<Time>> latest_;
  std::vector<Group> groups_;
  std::uint64_t published_ = 0, dropped_ = 0, dropped_messages_ = 0;
};

TOPSPIN_REGISTER_NODE(Relay);
TOPSPIN_REGISTER_NODE(Ticker);
TOPSPIN_REGISTER_NODE(Delay);
TOPSPIN_REGISTER_NODE(Counter);
TOPSPIN_REGISTER_NODE(NullSink);
TOPSPIN_REGISTER_NODE(Synchronizer);

}  // namespace

}  // namespace topspin::core
