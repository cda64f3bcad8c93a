// The node API: what a node declares, and what the runtime guarantees it.
//
// A node type is a class derived from topspin::Node with a static `spec()` that declares its
// contract: typed input and output ports and a parameter schema. The runtime builds the node,
// then drives its lifecycle:
//
//   configure(ctx)  read parameters, register input handlers and timers   (once, before any data)
//   start(ctx)      the run begins (virtual or real time 0); sources may publish from here on
//   handlers        input handlers and timer callbacks, as data and time arrive
//   stop(ctx)       the run ends (duration reached, every source finished, stop requested, safety
//                   stop requested, interrupted, or a node failed); flush and close files here
//
// Guarantees the runtime gives every node:
//   * Callbacks of one node never run concurrently (configure, start, handlers, timers and stop
//     are serialised per node), in both virtual-time and real-time execution. A node needs no
//     locks for its own state.
//   * Per edge, message timestamps are monotonic (non-decreasing): a node publishing on an output
//     port a stamp older than its previous one on that port fails with an error naming both.
//     An input port accepts one edge unless it is declared fan-in (then each edge is in order).
//   * A node never sees an unvalidated parameter: every value it reads through ctx.params() was
//     checked against its ParamSpec (type, range, choices, size, path existence) before any node
//     of the graph was constructed.
//   * Every message delivered to a typed handler has the port's declared type.
//   * In virtual time, delivery is in (delivery time, publication order) order, deterministically:
//     the same graph and seed give the same message streams bit for bit.
//   * If a callback throws, the graph stops cleanly: stop() is called on every started node (so
//     recordings close) and the run fails with the node's name and the exception text.
#pragma once

#include <spdlog/logger.h>

#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "topspin/message.h"
#include "topspin/params.h"
#include "topspin/time.h"

namespace topspin {

// Port type descriptions. `T` is a message type, or BundleOf<T> for a synchroniser's output.
template <class T>
struct BundleOf {};

template <class T>
struct PortTraits {
  using Payload = T;
  static std::string type_name() { return std::string(T::kTypeName); }
  // Registers the payload's type with the registry (see NodeSpec::input).
  static void register_type() { (void)message_type<T>(); }
};
template <class T>
struct PortTraits<BundleOf<T>> {
  using Payload = Bundle;
  static std::string type_name() { return bundle_type_name(T::kTypeName); }
  static void register_type() { (void)message_type<T>(); }
};

// Declared as static constexpr members of a node class:
//   static constexpr Input<msg::BallObservation> kObservations{"observations", "3D ball positions"};
template <class T>
struct Input {
  std::string_view name;
  std::string_view doc;
  bool optional = false;  // may stay unconnected
};
template <class T>
struct Output {
  std::string_view name;
  std::string_view doc;
};

// A port in a node type's contract. `type` is a message type name, or a type expression for
// generic nodes: "$T" (a type variable bound by the connected edges; every port of the node
// that names $T has the same type), "topspin.Bundle[$T]", or "*" (any type, unconstrained).
struct PortSpec {
  std::string name;
  std::string type;
  std::string doc;
  bool optional = false;  // inputs: may stay unconnected
  bool fan_in = false;    // inputs: accepts several edges
  Json to_json() const;
};

class NodeSpec;
// Ports that depend on parameter values (a synchroniser's inputs, a replay's recorded topics).
using DynamicPorts = std::function<void(const Params&, NodeSpec&)>;

// What a node rule sees of a graph: the node's validated parameters, and which of its ports
// (inputs and outputs, dynamic ones included) have at least one edge.
class RuleContext {
 public:
  // `connected`: the ports with an edge; nullptr when the validator could not tell (an edge of
  // the node names a port it lacks: reported already, so a rule that asks is skipped, not run on
  // a guess). `spec`: the node type, resolved for `params`.
  RuleContext(const NodeSpec& spec, const Params& params, const std::vector<std::string>* connected);
  const Params& params() const { return params_; }
  // Whether the input or output `port` has an edge. Asking for a port the node type does not
  // declare is a programming error (std::logic_error).
  bool connected(std::string_view port) const;

  // Thrown by connected() when the validator could not tell; only the validator catches it.
  struct Undetermined {};

 private:
  const NodeSpec& spec_;
  const Params& params_;
  const std::vector<std::string>* connected_;
};

// A rule over a node's parameters and its connections that no single ParamSpec can express
// (a < b, a choice that needs another parameter set, "connect robot_state or racket, not both").
// It throws std::invalid_argument with a message that names the parameters (or ports); the
// validator reports it with the node's name and location, so configure() never has to. Every rule
// of a node type that depends only on parameter values and connections belongs here: a graph that
// validates never fails at configure for it.
using NodeRule = std::function<void(const RuleContext&)>;
// The same for a rule that reads only parameters.
using ParamRule = std::function<void(const Params&)>;

class NodeSpec {
 public:
  NodeSpec() = default;
  // `type` is "plugin/Name" (e.g. "estimation/Ekf"); `summary` is one line.
  NodeSpec(std::string type, std::string summary);

  // A typed port registers its message type when the spec is built, i.e. while its plugin
  // registers, so the registry compares the plugin's definition with every other plugin's
  // before any packet flows (MessageRegistry::add).
  template <class T>
  NodeSpec& input(const Input<T>& port) {
    PortTraits<T>::register_type();
    return add_input(PortSpec{std::string(port.name), PortTraits<T>::type_name(), std::string(port.doc),
                              port.optional, false});
  }
  template <class T>
  NodeSpec& output(const Output<T>& port) {
    PortTraits<T>::register_type();
    return add_output(PortSpec{std::string(port.name), PortTraits<T>::type_name(), std::string(port.doc)});
  }
  NodeSpec& add_input(PortSpec port);
  NodeSpec& add_output(PortSpec port);
  NodeSpec& param(ParamSpec p);
  // A group of parameters that a graph sets once for all of its nodes: each parameter is declared
  // here as "<group>.<name>" and takes its value from the node's own params.<group>.<name>, else
  // from settings.<group>.<name>, else its default. Every node type that declares the same group
  // must declare it identically (the validator refuses a graph where two differ), so share one
  // definition function per group.
  NodeSpec& shared_params(const std::string& group, const std::vector<ParamSpec>& params);
  NodeSpec& doc(std::string text);          // longer description (markdown)
  NodeSpec& dynamic_ports(DynamicPorts fn);
  // Rules checked by validation once every parameter is valid and the edges are known (after the
  // ports and edges, before the port types), in the order declared; the first one that throws
  // is reported.
  NodeSpec& rule(NodeRule fn);
  NodeSpec& rule(ParamRule fn);

  const std::string& type() const { return type_; }
  const std::string& summary() const { return summary_; }
  const std::string& doc_text() const { return doc_; }
  const std::vector<PortSpec>& inputs() const { return inputs_; }
  const std::vector<PortSpec>& outputs() const { return outputs_; }
  const std::vector<ParamSpec>& params() const { return params_; }
  const ParamSpec* find_param(std::string_view name) const;
  const std::vector<std::string>& shared_groups() const { return shared_groups_; }
  // The group a parameter was declared in by shared_params(), or empty.
  std::string shared_group_of(std::string_view param) const;
  const PortSpec* find_input(std::string_view name) const;
  const PortSpec* find_output(std::string_view name) const;
  bool has_dynamic_ports() const { return static_cast<bool>(dynamic_ports_); }
  // Runs every rule(); throws the first rule's exception.
  void check_rules(const RuleContext& context) const;
  std::size_t rule_count() const { return rules_.size(); }
  // The spec with its dynamic ports added for these parameter values (throws on bad values).
  NodeSpec resolved(const Params& params) const;
  Json to_json() const;

 private:
  std::string type_, summary_, doc_;
  std::vector<PortSpec> inputs_, outputs_;
  std::vector<ParamSpec> params_;
  std::vector<std::string> shared_groups_;
  std::vector<NodeRule> rules_;
  DynamicPorts dynamic_ports_;
};

// What a node sees of the runtime. Valid from configure() to the end of stop().
class NodeContext {
 public:
  virtual ~NodeContext() = default;

  virtual const std::string& name() const = 0;  // the node's name in the graph
  virtual const Params& params() const = 0;
  virtual spdlog::logger& log() = 0;            // a logger named after the node
  virtual Time now() const = 0;                 // virtual time, or monotonic time since start
  virtual bool realtime() const = 0;
  // A seed derived from the graph seed and the node's name: stable across runs and graphs.
  virtual std::uint64_t seed() const = 0;

  // Inputs. Register in configure(). Handler: void(const T& message, Time stamp).
  template <class T, class F>
  void on(const Input<T>& port, F&& handler) {
    using Payload = typename PortTraits<T>::Payload;
    on_packet(port.name, [h = std::forward<F>(handler)](const Packet& p) {
      h(p.template get<Payload>(), p.stamp);
    });
  }
  virtual void on_packet(std::string_view input, std::function<void(const Packet&)> handler) = 0;
  // The same, also telling which output the packet was published on ("node.port"); for fan-in
  // inputs that need to tell their edges apart (recorders).
  virtual void on_packet_from(std::string_view input,
                              std::function<void(const Packet&, const std::string& source)> handler) = 0;

  // Outputs.
  template <class T>
  void publish(const Output<T>& port, Time stamp, typename PortTraits<T>::Payload message) {
    using Payload = typename PortTraits<T>::Payload;
    publish_packet(port.name, make_packet<Payload>(stamp, std::move(message)));
  }
  template <class T>
  void publish(const Output<T>& port, Time stamp, std::shared_ptr<const typename PortTraits<T>::Payload> m) {
    using Payload = typename PortTraits<T>::Payload;
    publish_packet(port.name, make_packet<Payload>(stamp, std::move(m)));
  }
  virtual void publish_packet(std::string_view output, Packet packet) = 0;
  virtual bool connected(std::string_view port) const = 0;  // has at least one edge

  // Time. Callbacks run serialised with the node's handlers.
  // A periodic timer: first call at start + phase, then every period.
  virtual void add_timer(Duration period, std::function<void()> callback, Duration phase = {}) = 0;
  // A one-shot call at time t (now or later).
  virtual void call_at(Time t, std::function<void()> callback) = 0;

  // Flow. finish(): this node's timers and pending calls are cancelled and it starts no new ones
  // (a source that has played all its data calls it; its input handlers keep working). A run ends
  // when nothing is left to do — no timer, pending call, queued or delayed message — or at the
  // graph's duration, or on request_stop(): end the whole run now (e.g. a referee counted enough
  // strokes).
  virtual void finish() = 0;
  virtual void request_stop(std::string reason) = 0;
  // A safety stop: end the whole run now because it must not go on (a controller refused a
  // command, a robot stopped), where request_stop() says the graph is done. Every started node is
  // stopped cleanly as on any end; the run's status is "stopped" with this reason, and
  // `topspin run` exits 1.
  virtual void request_safety_stop(std::string reason) = 0;

  // Metrics for `topspin run --summary FILE.json`, keyed by node name, then by key.
  virtual void report(std::string_view key, Json value) = 0;

  // The run's manifest (resolved graph, every parameter, plugins and versions, seed, git commit);
  // recorders store it with the data.
  virtual const Json& run_manifest() const = 0;
};

class Node {
 public:
  virtual ~Node() = default;
  virtual void configure(NodeContext& ctx) = 0;
  virtual void start(NodeContext&) {}
  virtual void stop(NodeContext&) {}
};

// Creates nodes of one type. PluginRegistry::add_node<N>() makes one for a class with a static
// spec() and a default constructor.
class NodeFactory {
 public:
  virtual ~NodeFactory() = default;
  virtual const NodeSpec& spec() const = 0;
  virtual std::unique_ptr<Node> create() const = 0;
};

}  // namespace topspin
