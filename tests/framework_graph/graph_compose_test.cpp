// Phase 1 of graph loading: extends/include composition, removal and replacement, relative paths,
// --set overrides, with_fragment(), and the merged document.
#include "graph_test_util.h"

namespace topspin::graph_test {
namespace {

using ::testing::ElementsAre;
using ::testing::HasSubstr;
using ::testing::SizeIs;

const char* kBase =
    "settings: {clock: realtime, seed: 7, duration: 2.0, log_level: debug}\n"
    "nodes:\n"
    "  t: {type: test/Ticker, params: {period: 0.5, count: 10}, doc: the clock}\n"
    "  f: {type: test/Filter, params: {gain: 2}}\n"
    "  c: {type: test/Counter}\n"
    "edges:\n"
    "  - {from: t.out, to: f.in, name: tf}\n"
    "  - {from: f.out, to: c.in, name: fc, queue: 4, policy: drop_oldest}\n";

std::vector<std::string> node_names(const ResolvedGraph& g) {
  std::vector<std::string> out;
  for (const auto& n : g.nodes) out.push_back(n.name);
  return out;
}
std::vector<std::string> edge_names(const ResolvedGraph& g) {
  std::vector<std::string> out;
  for (const auto& e : g.edges) out.push_back(e.name);
  return out;
}

ResolvedGraph load_file(const std::string& path, const std::vector<std::string>& overrides = {}) {
  return validate_graph(parse_graph_file(path, overrides), fake_types());
}

std::vector<Diagnostic> file_errors(const std::string& path, const std::vector<std::string>& overrides = {}) {
  try {
    load_file(path, overrides);
  } catch (const GraphError& e) {
    return only_errors(e.diagnostics());
  }
  ADD_FAILURE() << path << " validated, but errors were expected";
  return {};
}

TEST(GraphCompose, BaseGraphAsWritten) {
  TempDir dir;
  const auto g = load_file(dir.write("base.yaml", kBase));
  EXPECT_EQ(g.file, (dir.path() / "base.yaml").string());
  EXPECT_EQ(g.settings.clock, ClockMode::kRealtime);
  EXPECT_EQ(g.settings.seed, 7u);
  ASSERT_TRUE(g.settings.duration.has_value());
  EXPECT_EQ(*g.settings.duration, Duration::seconds(2.0));
  EXPECT_EQ(g.settings.log_level, "debug");
  EXPECT_THAT(node_names(g), ElementsAre("t", "f", "c"));
  EXPECT_THAT(edge_names(g), ElementsAre("tf", "fc"));
  EXPECT_EQ(g.edges[1].queue_size, 4u);
  EXPECT_EQ(g.edges[1].policy, QueuePolicy::kDropOldest);
  EXPECT_EQ(g.edges[0].queue_size, 64u);
  EXPECT_EQ(g.edges[0].policy, QueuePolicy::kBlock);
  EXPECT_EQ(g.edges[0].type, "topspin.Scalar");
  EXPECT_EQ(g.nodes[0].params.real("period"), 0.5);
  EXPECT_EQ(g.nodes[0].params.integer("count"), 10);
  EXPECT_EQ(g.nodes[1].params.real("gain"), 2.0);  // written as an integer, stored as a real
  EXPECT_EQ(g.nodes[0].factory, fake_types().find("test/Ticker"));
  EXPECT_EQ(g.nodes[0].where.to_string(), (dir.path() / "base.yaml").string() + ":3:3");
  EXPECT_EQ(g.edges[0].where.to_string(), (dir.path() / "base.yaml").string() + ":7:5");
  EXPECT_TRUE(g.warnings.empty());
}

TEST(GraphCompose, ExtendsMergesSettingsAndParameters) {
  TempDir dir;
  dir.write("base.yaml", kBase);
  const auto g = load_file(dir.write("exp.yaml",
                                     "extends: base.yaml\n"
                                     "settings: {seed: 42, duration: ~}\n"
                                     "nodes:\n"
                                     "  t: {params: {count: 3}}\n"
                                     "  f: {params: {gain: ~}}\n"));
  EXPECT_EQ(g.settings.clock, ClockMode::kRealtime);  // from the base
  EXPECT_EQ(g.settings.seed, 42u);                    // overridden
  EXPECT_FALSE(g.settings.duration.has_value());      // ~ restores the default
  EXPECT_EQ(g.nodes[0].params.real("period"), 0.5);   // params merge key by key
  EXPECT_EQ(g.nodes[0].params.integer("count"), 3);
  EXPECT_EQ(g.nodes[1].params.real("gain"), 1.0);  // ~: back to the type's default
  EXPECT_EQ(g.nodes[0].type, "test/Ticker");
  EXPECT_EQ(g.file, (dir.path() / "exp.yaml").string());
  // The node is located where it was first defined.
  EXPECT_EQ(g.nodes[0].where.file, (dir.path() / "base.yaml").string());
}

TEST(GraphCompose, RemovingANodeRemovesItsEdges) {
  TempDir dir;
  dir.write("base.yaml", kBase);
  const auto g = load_file(dir.write("exp.yaml",
                                     "extends: base.yaml\n"
                                     "nodes:\n"
                                     "  f: ~\n"
                                     "edges:\n"
                                     "  - {from: t.out, to: c.in}\n"));
  EXPECT_THAT(node_names(g), ElementsAre("t", "c"));
  EXPECT_THAT(edge_names(g), ElementsAre("t.out->c.in"));

  const auto d = file_errors(dir.write("bad.yaml", "extends: base.yaml\nnodes:\n  ff: ~\n"));
  ASSERT_THAT(d, SizeIs(1));
  EXPECT_DIAG(d[0], (dir.path() / "bad.yaml").string(), 3, 3,
              "ff: ~ removes a node, but the base graph has no node 'ff'; did you mean 'f'?");
}

TEST(GraphCompose, NamedEdgesAreReplacedAndRemoved) {
  TempDir dir;
  dir.write("base.yaml", kBase);
  const auto g = load_file(dir.write("exp.yaml",
                                     "extends: base.yaml\n"
                                     "nodes:\n"
                                     "  g: {type: test/Filter}\n"
                                     "edges:\n"
                                     "  - {name: fc, from: g.out, to: c.in, delay: 0.25}\n"
                                     "  - {from: f.out, to: g.in}\n"));
  EXPECT_THAT(edge_names(g), ElementsAre("tf", "fc", "f.out->g.in"));
  EXPECT_EQ(g.edges[1].from_node, "g");
  EXPECT_EQ(g.edges[1].delay, Duration::milliseconds(250));
  EXPECT_EQ(g.edges[1].queue_size, 64u);  // replaced as a whole: the base's queue: 4 is gone

  const auto r = load_file(dir.write("remove.yaml",
                                     "extends: base.yaml\n"
                                     "edges:\n"
                                     "  - {name: fc, remove: true}\n"
                                     "  - {from: f.out, to: c.in, name: direct}\n"));
  EXPECT_THAT(edge_names(r), ElementsAre("tf", "direct"));

  const auto d = file_errors(dir.write("bad.yaml",
                                       "extends: base.yaml\n"
                                       "edges:\n"
                                       "  - {name: fcc, remove: true}\n"
                                       "  - {name: tf, remove: true, from: t.out}\n"
                                       "  - {name: fc, remove: maybe}\n"));
  ASSERT_THAT(d, SizeIs(3));
  const std::string bad = (dir.path() / "bad.yaml").string();
  EXPECT_DIAG(d[0], bad, 3, 12, "no edge named 'fcc' to remove; did you mean 'fc'?");
  EXPECT_DIAG(d[1], bad, 4, 30, "an edge removal holds only name and remove; 'from' is not allowed here");
  EXPECT_DIAG(d[2], bad, 5, 24, "remove: expects true or false, not the string 'maybe'");
}

TEST(GraphCompose, IncludesAddFragmentsAndPathsResolveWhereWritten) {
  TempDir dir;
  dir.write("sub/calib.yaml", "cameras: 4\n");
  const std::string sensors = dir.write("sub/sensors.yaml",
                                        "nodes:\n"
                                        "  l: {type: test/Loader, params: {calibration: calib.yaml}}\n"
                                        "  e: {type: test/EventSink}\n"
                                        "edges:\n"
                                        "  - {from: l.out, to: e.in}\n");
  const std::string main = dir.write("main.yaml",
                                     "include: [sub/sensors.yaml]\n"
                                     "settings: {plugin_path: [plugins, /opt/topspin/plugins]}\n"
                                     "nodes:\n"
                                     "  t: {type: test/Ticker}\n"
                                     "  c: {type: test/Counter}\n"
                                     "edges:\n"
                                     "  - {from: t.out, to: c.in}\n");
  const ParsedGraph parsed = parse_graph_file(main);
  ASSERT_THAT(parsed.plugin_path, SizeIs(2));
  EXPECT_EQ(parsed.plugin_path[0].first, (dir.path() / "plugins").string());
  EXPECT_EQ(parsed.plugin_path[0].second.to_string(), main + ":2:26");
  EXPECT_EQ(parsed.plugin_path[1].first, "/opt/topspin/plugins");

  const auto g = validate_graph(parsed, fake_types());
  EXPECT_THAT(node_names(g), ElementsAre("l", "e", "t", "c"));
  EXPECT_EQ(g.nodes[0].params.text("calibration"), (dir.path() / "sub" / "calib.yaml").string());
  // A default path resolves against the top-level graph file's folder.
  EXPECT_EQ(g.nodes[0].params.text("cache"), (dir.path() / "cache").string());
  EXPECT_EQ(g.nodes[0].where.file, sensors);
  EXPECT_THAT(g.settings.plugin_path, ElementsAre((dir.path() / "plugins").string(), "/opt/topspin/plugins"));
}

TEST(GraphCompose, FragmentsOnlyAddNodesAndEdges) {
  TempDir dir;
  const std::string frag = dir.write("frag.yaml",
                                     "settings: {seed: 1}\n"
                                     "extends: other.yaml\n"
                                     "nodes:\n"
                                     "  t: {type: test/Ticker}\n");
  const std::string frag2 = dir.write("frag2.yaml", "nodes:\n  t: {type: test/Ticker}\n");
  const std::string main = dir.write("main.yaml", "include: [frag.yaml, frag2.yaml, frag.yaml]\n");
  const auto d = file_errors(main);
  ASSERT_THAT(d, SizeIs(4));
  EXPECT_DIAG(d[0], main, 1, 34, "'" + frag + "' is already part of this graph (loaded at " + main + ":1:11)");
  EXPECT_DIAG(d[1], frag, 1, 1, "'settings' is not allowed in an included fragment: a fragment adds nodes and edges");
  EXPECT_DIAG(d[2], frag, 2, 1, "'extends' is not allowed in an included fragment");
  EXPECT_DIAG(d[3], frag2, 2, 3, "node 't' is defined twice: here and at " + frag + ":4:3");
}

TEST(GraphOverrides, SetValuesAfterMerging) {
  TempDir dir;
  dir.write("base.yaml", kBase);
  const auto g = load_file(dir.write("exp.yaml", "extends: base.yaml\n"),
                           {"nodes.t.params.count=12", "settings.seed=3", "settings.clock=virtual",
                            "nodes.p.type=test/Probe", "edges.fc.queue=16", "edges.0.delay=0.002",
                            "nodes.f.type=test/Relay", "nodes.f.params=~", "settings.plugin_path=[a, /b]"});
  EXPECT_EQ(g.nodes[0].params.integer("count"), 12);
  EXPECT_EQ(g.nodes[0].params.real("period"), 0.5);
  EXPECT_EQ(g.settings.seed, 3u);
  EXPECT_EQ(g.settings.clock, ClockMode::kVirtual);
  EXPECT_THAT(node_names(g), ElementsAre("t", "f", "c", "p"));
  EXPECT_EQ(g.nodes[1].type, "test/Relay");
  EXPECT_EQ(g.nodes[1].port_types.at("out"), "topspin.Scalar");
  EXPECT_EQ(g.edges[1].queue_size, 16u);
  EXPECT_EQ(g.edges[1].policy, QueuePolicy::kDropOldest);  // the rest of the edge stays
  EXPECT_EQ(g.edges[0].delay, Duration::milliseconds(2));
  const std::string cwd = std::filesystem::current_path().string();
  EXPECT_THAT(g.settings.plugin_path, ElementsAre((std::filesystem::path(cwd) / "a").string(), "/b"));
  ASSERT_THAT(g.warnings, SizeIs(1));  // the new probe has no edges
  EXPECT_EQ(g.warnings[0].where.to_string(), "<command line>:1:7");
}

TEST(GraphOverrides, ErrorsPointIntoTheOverrideText) {
  const std::string yaml =
      "nodes:\n  t: {type: test/Ticker}\n  c: {type: test/Counter}\nedges:\n  - {from: t.out, to: c.in}\n";
  const auto d = only_errors(load_errors(yaml, {"nodes.t.params.count=1.5", "nodes.t.params.cont=3"}));
  ASSERT_THAT(d, SizeIs(2));
  EXPECT_DIAG(d[0], "<command line>", 1, 22, "parameter 'count' must be an integer, not 1.5");
  EXPECT_EQ(d[0].source_line, "nodes.t.params.count=1.5");
  EXPECT_EQ(d[0].format(),
            "<command line>:1:22: error: node 't' (test/Ticker): parameter 'count' must be an integer, not 1.5\n"
            "  nodes.t.params.count=1.5\n"
            "                       ^");
  EXPECT_DIAG(d[1], "<command line>", 1, 16, "node 't' (test/Ticker) has no parameter 'cont'; did you mean 'count'?");

  const auto syntax = load_errors(yaml, {"nodes.t.params.count"});
  ASSERT_THAT(syntax, SizeIs(1));
  EXPECT_DIAG(syntax[0], "<command line>", 1, 1, "an override is path=value");

  const auto top = load_errors(yaml, {"setings.seed=1"});
  ASSERT_THAT(top, SizeIs(1));
  EXPECT_DIAG(top[0], "<command line>", 1, 1,
              "unknown top-level key 'setings' in an override; did you mean 'settings'?");

  const auto edge = load_errors(yaml, {"edges.nope.queue=1"});
  ASSERT_THAT(edge, SizeIs(1));
  EXPECT_DIAG(edge[0], "<command line>", 1, 7, "no edge named 'nope'");

  const auto value = load_errors(yaml, {"nodes.t.params.count=[1, 2"});
  ASSERT_THAT(value, SizeIs(1));
  EXPECT_EQ(value[0].where.file, "<command line>");
  EXPECT_THAT(value[0].message, HasSubstr("YAML syntax error"));

  const auto empty = load_errors(yaml, {"nodes..type=x"});
  ASSERT_THAT(empty, SizeIs(1));
  EXPECT_DIAG(empty[0], "<command line>", 1, 7, "empty name in the override path 'nodes..type'");
}

TEST(GraphOverrides, AnOverlayFileMergesLikeAnExtendingFile) {
  TempDir dir;
  dir.write("base.yaml", kBase);
  dir.write("probe.yaml", "nodes:\n  p: {type: test/Probe}\nedges:\n  - {from: f.out, to: p.in, name: fp}\n");
  const std::string overlay = dir.write("overlay.yaml",
                                        "include: [probe.yaml]\n"
                                        "settings: {seed: 9}\n"
                                        "nodes:\n"
                                        "  t: {params: {count: 4}}\n"
                                        "edges:\n"
                                        "  - {name: fc, from: f.out, to: c.in, queue: 2}\n");
  const auto g = load_file(dir.write("exp.yaml", "extends: base.yaml\n"), {"@" + overlay, "nodes.t.params.period=0.25"});
  EXPECT_EQ(g.settings.seed, 9u);
  EXPECT_EQ(g.nodes[0].params.integer("count"), 4);
  EXPECT_EQ(g.nodes[0].params.real("period"), 0.25);  // a later override still applies
  EXPECT_THAT(node_names(g), ElementsAre("t", "f", "c", "p"));
  EXPECT_THAT(edge_names(g), ElementsAre("tf", "fc", "fp"));
  EXPECT_EQ(g.edges[1].queue_size, 2u);
  EXPECT_EQ(g.edges[1].where.file, overlay);

  // An overlay brings no base; a missing one is named.
  const std::string based = dir.write("based.yaml", "extends: base.yaml\nnodes:\n  t: {params: {count: 2}}\n");
  const auto d = file_errors((dir.path() / "exp.yaml").string(), {"@" + based});
  ASSERT_THAT(d, SizeIs(1));
  EXPECT_DIAG(d[0], based, 1, 1, "an overlay (--set @FILE) is merged over the graph being run and brings no base");
  const auto missing = file_errors((dir.path() / "exp.yaml").string(), {"@" + (dir.path() / "nope.yaml").string()});
  ASSERT_THAT(missing, SizeIs(1));
  EXPECT_DIAG(missing[0], "<command line>", 1, 1, "cannot read");
}

TEST(GraphOverrides, RemoveANodeFromTheCommandLine) {
  const auto g = load_ok(
      "nodes:\n  t: {type: test/Ticker}\n  c: {type: test/Counter}\n  x: {type: test/Probe}\nedges:\n"
      "  - {from: t.out, to: c.in}\n  - {from: t.out, to: x.in}\n",
      {"nodes.x=~"});
  EXPECT_THAT(node_names(g), ElementsAre("t", "c"));
  EXPECT_THAT(edge_names(g), ElementsAre("t.out->c.in"));
}

TEST(GraphFragment, AddsNodesAndEdgesLikeAnInclude) {
  const ParsedGraph parsed = parse_graph_text(
      "nodes:\n  t: {type: test/Ticker}\n  c: {type: test/Counter}\nedges:\n  - {from: t.out, to: c.in}\n", "g.yaml");
  const Json fragment = {
      {"nodes", {{"rec", {{"type", "test/Recorder"}, {"params", {{"file", "/tmp/run.mcap"}, {"flush_s", 0.5}}}}}}},
      {"edges", {{{"from", "t.out"}, {"to", "rec.in"}}}}};
  const auto g = validate_graph(with_fragment(parsed, fragment, "<--record>"), fake_types());
  EXPECT_THAT(node_names(g), ElementsAre("t", "c", "rec"));
  EXPECT_EQ(g.nodes[2].params.text("file"), "/tmp/run.mcap");
  EXPECT_EQ(g.nodes[2].params.real("flush_s"), 0.5);
  EXPECT_EQ(g.edges[1].type, "topspin.Scalar");  // "*" input takes the output's type
  EXPECT_EQ(g.nodes[2].port_types.at("in"), "*");
  // The parsed graph itself is unchanged.
  EXPECT_THAT(node_names(validate_graph(parsed, fake_types())), ElementsAre("t", "c"));

  try {
    validate_graph(with_fragment(parsed, {{"nodes", {{"t", {{"type", "test/Probe"}}}}}}, "<--record>"), fake_types());
    FAIL() << "expected a GraphError";
  } catch (const GraphError& e) {
    const auto d = only_errors(e.diagnostics());
    ASSERT_THAT(d, SizeIs(1));
    EXPECT_DIAG(d[0], "<--record>", 0, 0, "node 't' is defined twice: here and at g.yaml:2:3");
    EXPECT_EQ(d[0].format(),
              "<--record>: error: node 't' is defined twice: here and at g.yaml:2:3 (an included "
              "fragment adds nodes; it cannot redefine one)");
  }
  EXPECT_THROW(with_fragment(parsed, Json::array(), "<x>"), GraphError);
  EXPECT_THROW(with_fragment(parsed, {{"settings", Json::object()}}, "<x>"), GraphError);
  EXPECT_THROW(with_fragment(ParsedGraph{}, Json::object(), "<x>"), std::invalid_argument);
}

TEST(GraphDocumentJson, MergedOverriddenDocumentWithResolvedPaths) {
  TempDir dir;
  dir.write("calib.yaml", "x: 1\n");
  dir.write("base.yaml", kBase);
  const auto g = load_file(dir.write("exp.yaml",
                                     "extends: base.yaml\n"
                                     "settings: {plugin_path: [p]}\n"
                                     "nodes:\n"
                                     "  l: {type: test/Loader, params: {calibration: calib.yaml, labels: [a, \"b\"]}}\n"
                                     "  e: {type: test/EventSink}\n"
                                     "edges:\n"
                                     "  - {from: l.out, to: e.in}\n"),
                           {"nodes.t.params.count=5"});
  const Json& doc = g.document;
  EXPECT_EQ(doc["settings"]["seed"], 7);
  EXPECT_EQ(doc["settings"]["clock"], "realtime");
  EXPECT_EQ(doc["settings"]["plugin_path"], Json::array({(dir.path() / "p").string()}));
  EXPECT_EQ(doc["nodes"]["t"]["type"], "test/Ticker");
  EXPECT_EQ(doc["nodes"]["t"]["doc"], "the clock");
  EXPECT_EQ(doc["nodes"]["t"]["params"], Json({{"period", 0.5}, {"count", 5}}));
  EXPECT_EQ(doc["nodes"]["l"]["params"]["calibration"], (dir.path() / "calib.yaml").string());
  EXPECT_EQ(doc["nodes"]["l"]["params"]["labels"], Json::array({"a", "b"}));
  EXPECT_FALSE(doc["nodes"]["l"]["params"].contains("mode"));  // only what was written
  ASSERT_EQ(doc["edges"].size(), 3u);
  EXPECT_EQ(doc["edges"][1],
            Json({{"from", "f.out"}, {"to", "c.in"}, {"name", "fc"}, {"queue", 4}, {"policy", "drop_oldest"}}));
  EXPECT_FALSE(doc.contains("extends"));
}

TEST(GraphYaml, AnchorsAndAliasesShareValues) {
  const auto g = load_ok(
      "nodes:\n"
      "  t1: {type: &tick test/Ticker, params: &p {period: 0.25}}\n"
      "  t2: {type: *tick, params: *p}\n"
      "  c: {type: test/Counter}\n"
      "  d: {type: test/Counter}\n"
      "edges:\n"
      "  - {from: t1.out, to: c.in}\n"
      "  - {from: t2.out, to: d.in}\n");
  EXPECT_EQ(g.nodes[1].type, "test/Ticker");
  EXPECT_EQ(g.nodes[1].params.real("period"), 0.25);
}

TEST(GraphYaml, ExponentialAliasesAreRefused) {
  std::string yaml = "nodes:\n  a: {type: test/Ticker, doc: &l0 [x, x, x, x, x, x, x, x, x, x]}\n";
  for (int i = 1; i <= 8; ++i)
    yaml += "  n" + std::to_string(i) + ": {type: test/Ticker, doc: &l" + std::to_string(i) + " [*l" +
            std::to_string(i - 1) + ", *l" + std::to_string(i - 1) + ", *l" + std::to_string(i - 1) + ", *l" +
            std::to_string(i - 1) + ", *l" + std::to_string(i - 1) + ", *l" + std::to_string(i - 1) + ", *l" +
            std::to_string(i - 1) + ", *l" + std::to_string(i - 1) + ", *l" + std::to_string(i - 1) + ", *l" +
            std::to_string(i - 1) + "]}\n";
  const auto d = load_errors(yaml);
  ASSERT_THAT(d, SizeIs(1));
  EXPECT_EQ(d[0].where.line, 7);  // 10^6 values after expansion at n5
  EXPECT_THAT(d[0].message, HasSubstr("more than 200000 values once its aliases are expanded"));
}

TEST(GraphYaml, StructuralLimitsAndShapes) {
  std::string deep = "nodes:\n  a: {type: test/Ticker, doc: ";
  for (int i = 0; i < 100; ++i) deep += "[";
  for (int i = 0; i < 100; ++i) deep += "]";
  deep += "}\n";
  const auto d = load_errors(deep);
  ASSERT_THAT(d, SizeIs(1));
  EXPECT_DIAG(d[0], "graph.yaml", 2, 92, "values nested deeper than 64 levels");

  const auto two = load_errors("nodes: {}\n---\nnodes: {}\n");
  ASSERT_THAT(two, SizeIs(1));
  EXPECT_DIAG(two[0], "graph.yaml", 2, 1, "a graph file holds one YAML document; a second one starts here");

  const auto list = load_errors("- a\n- b\n");
  ASSERT_THAT(list, SizeIs(1));
  EXPECT_DIAG(list[0], "graph.yaml", 1, 1, "a graph file is a mapping with the keys extends, include, settings");

  const auto tag = load_errors("nodes:\n  a: !custom {type: test/Ticker}\n");
  ASSERT_THAT(tag, SizeIs(1));
  EXPECT_DIAG(tag[0], "graph.yaml", 2, 6, "unsupported YAML tag '!custom'");

  const auto key = load_errors("nodes:\n  [a, b]: {type: test/Ticker}\n");
  ASSERT_THAT(key, SizeIs(1));
  EXPECT_DIAG(key[0], "graph.yaml", 2, 3, "a mapping key is a list or a mapping; keys must be names");

  const auto shapes = only_errors(load_errors(
      "settings: [1]\nnodes:\n  a: core/Ticker\n  b:\n    type: test/Ticker\n    params: [1]\nedges:\n  - t.out\n"));
  ASSERT_THAT(shapes, SizeIs(4));
  EXPECT_DIAG(shapes[0], "graph.yaml", 1, 11, "settings: expects a mapping");
  EXPECT_DIAG(shapes[1], "graph.yaml", 3, 6,
              "node 'a' must be a mapping (type, params, doc), or ~ to remove it; found the string 'core/Ticker'");
  EXPECT_DIAG(shapes[2], "graph.yaml", 6, 13, "params: expects a mapping of parameter names to values, not a list");
  EXPECT_DIAG(shapes[3], "graph.yaml", 8, 5, "an edge is a mapping with from and to");

  // An empty file is an empty graph: valid, with a warning.
  const auto empty = load_ok("# nothing yet\n");
  EXPECT_TRUE(empty.nodes.empty());
  ASSERT_THAT(empty.warnings, SizeIs(1));
  EXPECT_EQ(empty.warnings[0].message, "the graph has no nodes");
}

TEST(GraphYaml, TextMustBeUtf8) {
  const auto raw = load_errors("nodes:\n  t: {type: test/Ticker, doc: caf\xe9}\n");
  ASSERT_THAT(raw, SizeIs(1));
  EXPECT_DIAG(raw[0], "graph.yaml", 2, 34, "the file is not valid UTF-8");
  // Valid text, but an escape sequence that decodes to a lone surrogate (yaml-cpp refuses it).
  const auto escaped = load_errors("nodes:\n  t: {type: test/Ticker, doc: \"\\ud800\"}\n");
  ASSERT_THAT(escaped, SizeIs(1));
  EXPECT_DIAG(escaped[0], "graph.yaml", 2, 38, "YAML syntax error: invalid unicode: 55296");
  const auto g = load_ok("nodes:\n  t: {type: test/Ticker, doc: \"caf\\u00e9 \xe2\x9c\x93\"}\n");
  EXPECT_EQ(g.document["nodes"]["t"]["doc"], "caf\xc3\xa9 \xe2\x9c\x93");
  EXPECT_NO_THROW((void)g.document.dump());
}

TEST(GraphYaml, QuotedScalarsAreStrings) {
  const auto d =
      only_errors(load_errors("nodes:\n"
                              "  t: {type: test/Ticker, params: {count: \"3\", period: !!str 0.5}}\n"
                              "  l: {type: test/Loader, params: {calibration: /, title: 42, enabled: \"true\"}}\n"));
  ASSERT_THAT(d, SizeIs(3));
  EXPECT_DIAG(d[0], "graph.yaml", 2, 42, "parameter 'count' must be an integer, not the string '3'");
  EXPECT_DIAG(d[1], "graph.yaml", 2, 55, "parameter 'period' must be a number, not the string '0.5'");
  EXPECT_DIAG(d[2], "graph.yaml", 3, 71, "parameter 'enabled' must be true or false, not the string 'true'");
}

}  // namespace
}  // namespace topspin::graph_test
