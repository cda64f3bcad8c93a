// Shared parameter groups (NodeSpec::shared_params): set once as settings.<group>, read by every
// node type that declares the group, overridden by a node's own params.<group>.<name>; and
// parameter rules (NodeSpec::rule) checked by validation.
#include "graph_test_util.h"

namespace topspin::graph_test {
namespace {

using ::testing::HasSubstr;
using ::testing::SizeIs;

std::vector<ParamSpec> plate_group(double width_default = 1.0) {
  return {ParamSpec::real("width", width_default).unit("m").positive().doc("Plate width."),
          ParamSpec::real("height", 0.5).unit("m").range(0, 2).doc("Plate height; 0: flat.")};
}

// Two node types that share the "plate" group; a third declares it with another default.
class SharedTypes final : public SpecRegistry {
 public:
  SharedTypes() {
    NodeSpec a("test/PlateSource", "Publishes Scalars.");
    a.add_output(port("out", "topspin.Scalar")).param(ParamSpec::real("rate", 10).positive());
    a.shared_params("plate", plate_group());
    a.rule([](const Params& p) {
      if (p.real("plate.height") > p.real("plate.width"))
        throw std::invalid_argument("plate.height must not exceed plate.width");
    });
    add(std::move(a));
    NodeSpec b("test/PlateSink", "Consumes Scalars.");
    b.add_input(port("in", "topspin.Scalar"));
    b.shared_params("plate", plate_group());
    add(std::move(b));
    NodeSpec c("test/OtherPlate", "Consumes Scalars, its own idea of a plate.");
    c.add_input(port("in", "topspin.Scalar"));
    c.shared_params("plate", plate_group(2.0));
    add(std::move(c));
  }
};

const SharedTypes& shared_types() {
  static const SharedTypes t;
  return t;
}

ResolvedGraph load(const std::string& yaml, const std::vector<std::string>& overrides = {}) {
  return validate_graph(parse_graph_text(yaml, "g.yaml", overrides), shared_types());
}

std::vector<Diagnostic> errors_of(const std::string& yaml, const std::vector<std::string>& overrides = {}) {
  try {
    load(yaml, overrides);
  } catch (const GraphError& e) {
    return only_errors(e.diagnostics());
  }
  ADD_FAILURE() << "the graph validated, but errors were expected:\n" << yaml;
  return {};
}

const Params& params_of(const ResolvedGraph& g, const std::string& node) {
  for (const auto& n : g.nodes)
    if (n.name == node) return n.params;
  throw std::logic_error("no node " + node);
}

const char* kTwoNodes =
    "nodes:\n"
    "  src: {type: test/PlateSource}\n"
    "  sink: {type: test/PlateSink}\n"
    "edges:\n"
    "  - {from: src.out, to: sink.in}\n";

TEST(GraphSharedParams, DefaultsWhenTheGraphSetsNothing) {
  const auto g = load(kTwoNodes);
  EXPECT_DOUBLE_EQ(params_of(g, "src").real("plate.width"), 1.0);
  EXPECT_DOUBLE_EQ(params_of(g, "sink").real("plate.height"), 0.5);
}

TEST(GraphSharedParams, SettingsSetTheGroupForEveryNodeAndANodeOverridesIt) {
  const auto g = load(std::string("settings: {plate: {height: 0}}\n") + kTwoNodes,
                      {"nodes.sink.params.plate.width=3"});
  EXPECT_DOUBLE_EQ(params_of(g, "src").real("plate.height"), 0.0);
  EXPECT_DOUBLE_EQ(params_of(g, "sink").real("plate.height"), 0.0);
  EXPECT_DOUBLE_EQ(params_of(g, "src").real("plate.width"), 1.0);
  EXPECT_DOUBLE_EQ(params_of(g, "sink").real("plate.width"), 3.0);  // its own value wins
}

TEST(GraphSharedParams, TheCommandLineSetsOneSettingOfTheGroup) {
  const auto g = load(std::string("settings: {plate: {width: 1.5}}\n") + kTwoNodes, {"settings.plate.height=0.25"});
  EXPECT_DOUBLE_EQ(params_of(g, "src").real("plate.width"), 1.5);  // the file's setting is kept (deep merge)
  EXPECT_DOUBLE_EQ(params_of(g, "sink").real("plate.height"), 0.25);
}

TEST(GraphSharedParams, AnUnknownGroupOrParameterIsNamedWithASuggestion) {
  auto e = errors_of(std::string("settings: {plat: {height: 0}}\n") + kTwoNodes);
  ASSERT_THAT(e, SizeIs(1));
  EXPECT_DIAG(e[0], "g.yaml", 1, 12, "unknown key 'plat' in settings; did you mean 'plate'?");
  e = errors_of(std::string("settings: {plate: {hieght: 0}}\n") + kTwoNodes);
  ASSERT_THAT(e, SizeIs(1));
  EXPECT_THAT(e[0].message, HasSubstr("settings.plate has no parameter 'hieght'"));
  EXPECT_THAT(e[0].message, HasSubstr("did you mean 'height'?"));
}

TEST(GraphSharedParams, ABadSettingIsReportedOnceAtTheSetting) {
  const auto e = errors_of(std::string("settings: {plate: {height: 7}}\n") + kTwoNodes);
  ASSERT_THAT(e, SizeIs(1));  // two nodes read it; one error
  EXPECT_EQ(e[0].where.line, 1);
  EXPECT_THAT(e[0].message, HasSubstr("plate.height"));
  EXPECT_THAT(e[0].message, HasSubstr("out of range"));
}

TEST(GraphSharedParams, TwoTypesThatDeclareTheGroupDifferentlyAreRefused) {
  const auto e = errors_of(
      "nodes:\n"
      "  src: {type: test/PlateSource}\n"
      "  other: {type: test/OtherPlate}\n"
      "edges:\n"
      "  - {from: src.out, to: other.in}\n");
  ASSERT_THAT(e, SizeIs(1));
  EXPECT_THAT(e[0].message, HasSubstr("test/PlateSource and test/OtherPlate declare the shared parameter group 'plate'"));
}

TEST(GraphSharedParams, RulesOverSeveralParametersFailValidationNamingTheNode) {
  const auto e = errors_of(kTwoNodes, {"settings.plate.height=1.5"});
  ASSERT_THAT(e, SizeIs(1));
  EXPECT_THAT(e[0].message, HasSubstr("node 'src' (test/PlateSource)"));
  EXPECT_THAT(e[0].message, HasSubstr("plate.height must not exceed plate.width"));
  // The sink has no such rule: the same setting is fine for it alone.
  EXPECT_NO_THROW(load(
      "settings: {plate: {height: 1.5}}\n"
      "nodes:\n"
      "  sink: {type: test/PlateSink}\n"
      "  src2: {type: test/PlateSource, params: {plate.height: 0.1}}\n"
      "edges:\n"
      "  - {from: src2.out, to: sink.in}\n"));
}

TEST(GraphSharedParams, TheSpecListsItsGroups) {
  const NodeSpec& s = shared_types().find("test/PlateSink")->spec();
  EXPECT_THAT(s.shared_groups(), ::testing::ElementsAre("plate"));
  EXPECT_EQ(s.shared_group_of("plate.width"), "plate");
  EXPECT_EQ(s.shared_group_of("plate"), "");
  ASSERT_NE(s.find_param("plate.height"), nullptr);
  EXPECT_EQ(s.to_json()["shared_groups"][0], "plate");
  NodeSpec bad("test/Bad", "");
  EXPECT_THROW(bad.shared_params("a.b", plate_group()), std::logic_error);
  bad.shared_params("p", plate_group());
  EXPECT_THROW(bad.shared_params("p", plate_group()), std::logic_error);
}

}  // namespace
}  // namespace topspin::graph_test
