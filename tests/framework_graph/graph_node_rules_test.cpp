// Node rules (NodeSpec::rule): checked by validation over a node's parameters and the ports its
// edges connect, reported with the node's name at its params, after the edges and before the port
// types, never as a cascade of an error reported already.
#include "graph_test_util.h"

namespace topspin::graph_test {
namespace {

using ::testing::HasSubstr;
using ::testing::SizeIs;

// test/Arm: takes its hand's state from `robot` or from `racket`, one of the two (the rule sees
// the connections), and has a window [lo, hi] (a parameter rule in the params-only form).
// test/Pair: dynamic inputs named by `inputs`; the rule wants the last one connected.
// test/Nosy: a rule that asks about a port the type lacks (a programming error).
class RuleTypes final : public SpecRegistry {
 public:
  RuleTypes() {
    NodeSpec src("test/Src", "Publishes Scalars.");
    src.add_output(port("out", "topspin.Scalar"));
    add(std::move(src));
    NodeSpec arm("test/Arm", "Moves a racket.");
    arm.add_input(port("robot", "topspin.Scalar", true))
        .add_input(port("racket", "topspin.Scalar", true))
        .add_output(port("log", "topspin.Scalar"))
        .param(ParamSpec::real("lo", 0.0))
        .param(ParamSpec::real("hi", 1.0))
        .param(ParamSpec::boolean("log_required", false));
    arm.rule([](const Params& p) {
      if (p.real("lo") > p.real("hi")) throw std::invalid_argument("lo must not exceed hi");
    });
    arm.rule([](const RuleContext& c) {
      if (c.connected("robot") == c.connected("racket"))
        throw std::invalid_argument("connect either robot or racket, one of them");
    });
    arm.rule([](const RuleContext& c) {
      if (c.params().boolean("log_required") && !c.connected("log"))
        throw std::invalid_argument("log_required: true needs an edge from log");
    });
    add(std::move(arm));
    NodeSpec sink("test/Sink", "Consumes Scalars.");
    sink.add_input(port("in", "topspin.Scalar"));
    add(std::move(sink));
    NodeSpec pair("test/Pair", "Dynamic inputs.");
    pair.param(ParamSpec::texts("inputs", {"a", "b"}))
        .dynamic_ports([](const Params& p, NodeSpec& s) {
          for (const auto& n : p.texts("inputs")) s.add_input(port(n, "topspin.Scalar", true));
        })
        .rule([](const RuleContext& c) {
          const std::string& last = c.params().texts("inputs").back();
          if (!c.connected(last)) throw std::invalid_argument("input '" + last + "' must be connected");
        });
    add(std::move(pair));
    NodeSpec nosy("test/Nosy", "Asks about a port it lacks.");
    nosy.add_input(port("in", "topspin.Scalar")).rule([](const RuleContext& c) { (void)c.connected("nope"); });
    add(std::move(nosy));
  }
};

const RuleTypes& rule_types() {
  static const RuleTypes t;
  return t;
}

ResolvedGraph load(const std::string& yaml) { return validate_graph(parse_graph_text(yaml, "g.yaml"), rule_types()); }

std::vector<Diagnostic> errors_of(const std::string& yaml) {
  try {
    load(yaml);
  } catch (const GraphError& e) {
    return only_errors(e.diagnostics());
  }
  ADD_FAILURE() << "the graph validated, but errors were expected:\n" << yaml;
  return {};
}

TEST(GraphNodeRules, ARuleSeesWhichPortsAreConnected) {
  const std::string head =
      "nodes:\n"
      "  src: {type: test/Src}\n"
      "  arm: {type: test/Arm, params: {lo: 0}}\n"
      "edges:\n";
  EXPECT_NO_THROW(load(head + "  - {from: src.out, to: arm.robot}\n"));
  EXPECT_NO_THROW(load(head + "  - {from: src.out, to: arm.racket}\n"));
  auto both = errors_of(head + "  - {from: src.out, to: arm.robot}\n  - {from: src.out, to: arm.racket}\n");
  ASSERT_THAT(both, SizeIs(1));
  // At the node's params: key, naming the node and its type.
  EXPECT_DIAG(both[0], "g.yaml", 3, 25, "node 'arm' (test/Arm): connect either robot or racket, one of them");
  auto none = errors_of("nodes:\n  src: {type: test/Src}\n  arm: {type: test/Arm}\n  sink: {type: test/Sink}\n"
                        "edges:\n  - {from: src.out, to: sink.in}\n");
  ASSERT_THAT(none, SizeIs(1));
  EXPECT_DIAG(none[0], "g.yaml", 3, 3, "node 'arm' (test/Arm): connect either robot or racket");
}

TEST(GraphNodeRules, ARuleSeesOutputsAndParametersTogether) {
  const std::string graph =
      "nodes:\n"
      "  src: {type: test/Src}\n"
      "  arm: {type: test/Arm, params: {log_required: true}}\n"
      "  sink: {type: test/Sink}\n"
      "edges:\n"
      "  - {from: src.out, to: arm.robot}\n";
  auto e = errors_of(graph + "  - {from: src.out, to: sink.in}\n");
  ASSERT_THAT(e, SizeIs(1));
  EXPECT_THAT(e[0].message, HasSubstr("log_required: true needs an edge from log"));
  EXPECT_NO_THROW(load(graph + "  - {from: arm.log, to: sink.in}\n"));
}

TEST(GraphNodeRules, TheParamsOnlyFormIsCheckedToo) {
  auto e = errors_of(
      "nodes:\n"
      "  src: {type: test/Src}\n"
      "  arm: {type: test/Arm, params: {lo: 2, hi: 1}}\n"
      "edges:\n"
      "  - {from: src.out, to: arm.robot}\n");
  ASSERT_THAT(e, SizeIs(1));
  EXPECT_DIAG(e[0], "g.yaml", 3, 25, "node 'arm' (test/Arm): lo must not exceed hi");
}

TEST(GraphNodeRules, TheFirstFailingRuleOfANodeIsReportedAndEveryNodeIsChecked) {
  // arm1 breaks both of its rules (declared order: the window first); arm2 its connection rule.
  auto e = errors_of(
      "nodes:\n"
      "  src: {type: test/Src}\n"
      "  arm1: {type: test/Arm, params: {lo: 2, hi: 1}}\n"
      "  arm2: {type: test/Arm}\n"
      "edges:\n"
      "  - {from: src.out, to: arm1.robot}\n"
      "  - {from: src.out, to: arm1.racket}\n"
      "  - {from: src.out, to: arm2.robot}\n"
      "  - {from: src.out, to: arm2.racket}\n");
  ASSERT_THAT(e, SizeIs(2));
  EXPECT_THAT(e[0].message, HasSubstr("node 'arm1' (test/Arm): lo must not exceed hi"));
  EXPECT_THAT(e[1].message, HasSubstr("node 'arm2' (test/Arm): connect either robot or racket"));
}

TEST(GraphNodeRules, DynamicPortsAreKnownToTheRule) {
  const std::string head =
      "nodes:\n"
      "  src: {type: test/Src}\n"
      "  pair: {type: test/Pair, params: {inputs: [x, y]}}\n"
      "edges:\n";
  EXPECT_NO_THROW(load(head + "  - {from: src.out, to: pair.y}\n"));
  auto e = errors_of(head + "  - {from: src.out, to: pair.x}\n");
  ASSERT_THAT(e, SizeIs(1));
  EXPECT_THAT(e[0].message, HasSubstr("node 'pair' (test/Pair): input 'y' must be connected"));
}

TEST(GraphNodeRules, AnEdgeToAMissingPortIsOneErrorNotACascade) {
  // arm.robt is reported; the connection rule is not run on a guess (it would say "connect
  // either robot or racket" too), but the params-only rule still is.
  auto e = errors_of(
      "nodes:\n"
      "  src: {type: test/Src}\n"
      "  arm: {type: test/Arm, params: {lo: 2, hi: 1}}\n"
      "edges:\n"
      "  - {from: src.out, to: arm.robt}\n");
  ASSERT_THAT(e, SizeIs(2));
  EXPECT_THAT(e[0].message, HasSubstr("lo must not exceed hi"));
  EXPECT_THAT(e[1].message, HasSubstr("has no input 'robt'; did you mean 'robot'?"));
}

TEST(GraphNodeRules, BadParametersSkipTheRules) {
  // A value the ParamSpec refuses is the one error; the rules never see invalid parameters.
  auto e = errors_of(
      "nodes:\n"
      "  src: {type: test/Src}\n"
      "  arm: {type: test/Arm, params: {lo: x}}\n"
      "edges:\n"
      "  - {from: src.out, to: arm.robot}\n"
      "  - {from: src.out, to: arm.racket}\n");
  ASSERT_THAT(e, SizeIs(1));
  EXPECT_THAT(e[0].message, HasSubstr("parameter 'lo' must be a number"));
}

TEST(GraphNodeRules, AskingAboutAnUndeclaredPortIsReported) {
  auto e = errors_of(
      "nodes:\n"
      "  src: {type: test/Src}\n"
      "  nosy: {type: test/Nosy}\n"
      "edges:\n"
      "  - {from: src.out, to: nosy.in}\n");
  ASSERT_THAT(e, SizeIs(1));
  EXPECT_THAT(e[0].message, HasSubstr("asks whether port 'nope' is connected, but the type declares no such port"));
}

TEST(GraphNodeRules, RuleContextAnswersFromTheConnectedList) {
  NodeSpec spec("test/X", "x");
  spec.add_input(port("a", "topspin.Scalar", true)).add_output(port("b", "topspin.Scalar"));
  Params p;
  const std::vector<std::string> connected{"b"};
  const RuleContext known(spec, p, &connected);
  EXPECT_FALSE(known.connected("a"));
  EXPECT_TRUE(known.connected("b"));
  EXPECT_THROW((void)known.connected("c"), std::logic_error);
  const RuleContext unknown(spec, p, nullptr);
  EXPECT_THROW((void)unknown.connected("a"), RuleContext::Undetermined);
}

}  // namespace
}  // namespace topspin::graph_test
