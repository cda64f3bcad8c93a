// Parameters declared once by their options struct (topspin/param_struct.h): the ParamSpecs come
// from the describer and the struct's defaults, the struct is read back from validated Params,
// the graph validator refuses what the describer's ranges refuse, and the same describer serves
// a shared group (settings.<group>).
#include <topspin/param_struct.h>

#include "graph_test_util.h"

namespace topspin::graph_test {
namespace {

using ::testing::ElementsAre;
using ::testing::HasSubstr;

enum class Mode { kFast, kExact };

struct FilterOptions {
  double window_s = 0.1;
  int order = 2;
  std::size_t taps = 7;
  bool enabled = true;
  Mode mode = Mode::kExact;
  std::string label = "f";
  std::string shape = "box";
  std::string file;
  std::vector<double> weights{1.0, 2.0};
  std::vector<std::string> tags{"a"};
  Eigen::Vector3d offset{0.1, -0.2, 0.3};
  std::optional<double> k_m;  // empty: derived
  double not_a_parameter = 42;
};

struct FilterParams {
  using Options = FilterOptions;
  template <class Self, class V>
  static void params(Self& o, V& v) {
    v("window_s", o.window_s).unit("s").range(0.01, 1).doc("Fit window length.");
    v("order", o.order).range(1, 5).doc("Polynomial order.");
    v("taps", o.taps).doc("Taps.");
    v("enabled", o.enabled).doc("On.");
    v("mode", o.mode).choices(enum_choices<Mode>({{Mode::kFast, "fast"}, {Mode::kExact, "exact"}})).doc("Mode.");
    v("label", o.label).doc("Label.");
    v("shape", o.shape).choices({"box", "gauss"}).doc("Shape.");
    v("file", o.file).path().doc("A file.");
    v("weights", o.weights).min(0).doc("Weights.");
    v("tags", o.tags).doc("Tags.");
    v("offset", o.offset).unit("m").range(-1, 1).doc("Offset.");
    v("k_m", o.k_m).unset_value(0).range(0, 1).doc("0 = derived.");
  }
};

// A struct that is its own describer, like a message with `fields`.
struct Plate {
  double width = 1.0;
  double height = 0.5;
  template <class Self, class V>
  static void params(Self& o, V& v) {
    v("width", o.width).unit("m").positive().doc("Plate width.");
    v("height", o.height).unit("m").range(0, 2).doc("Plate height; 0: flat.");
  }
};

const ParamSpec& named(const std::vector<ParamSpec>& specs, const std::string& name) {
  for (const auto& s : specs)
    if (s.name() == name) return s;
  throw std::logic_error("no parameter " + name);
}

TEST(ParamStruct, SpecsTakeNameTypeDefaultAndMetadataFromTheStruct) {
  const auto specs = param_specs<FilterParams>();
  ASSERT_EQ(specs.size(), 12u);  // not_a_parameter is not declared
  const ParamSpec& w = named(specs, "window_s");
  EXPECT_EQ(w.type(), ParamType::kReal);
  EXPECT_EQ(std::get<double>(*w.default_value()), 0.1);
  EXPECT_EQ(w.unit_text(), "s");
  EXPECT_EQ(w.doc_text(), "Fit window length.");
  EXPECT_EQ(*w.lower(), 0.01);
  EXPECT_EQ(*w.upper(), 1.0);
  EXPECT_EQ(named(specs, "order").type(), ParamType::kInt);
  EXPECT_EQ(std::get<std::int64_t>(*named(specs, "order").default_value()), 2);
  EXPECT_EQ(*named(specs, "taps").lower(), 0.0);  // unsigned: never negative
  EXPECT_EQ(named(specs, "enabled").type(), ParamType::kBool);
  const ParamSpec& m = named(specs, "mode");
  EXPECT_EQ(m.type(), ParamType::kChoice);
  EXPECT_THAT(m.choices(), ElementsAre("fast", "exact"));
  EXPECT_EQ(std::get<std::string>(*m.default_value()), "exact");
  EXPECT_EQ(named(specs, "label").type(), ParamType::kText);
  EXPECT_EQ(named(specs, "shape").type(), ParamType::kChoice);
  EXPECT_EQ(named(specs, "file").type(), ParamType::kPath);
  EXPECT_EQ(named(specs, "weights").type(), ParamType::kReals);
  EXPECT_EQ(named(specs, "tags").type(), ParamType::kTexts);
  const ParamSpec& off = named(specs, "offset");
  EXPECT_EQ(off.type(), ParamType::kReals);
  EXPECT_EQ(*off.exact_size(), 3u);
  EXPECT_THAT(std::get<std::vector<double>>(*off.default_value()), ElementsAre(0.1, -0.2, 0.3));
  EXPECT_EQ(std::get<double>(*named(specs, "k_m").default_value()), 0.0);  // empty optional = its unset value
}

TEST(ParamStruct, DefaultsComeFromTheValuesGivenAndAPrefixNamesThem) {
  FilterOptions d;
  d.window_s = 0.25;
  d.mode = Mode::kFast;
  d.k_m = 0.003;
  const auto specs = param_specs<FilterParams>(d, "model_");
  EXPECT_EQ(std::get<double>(*named(specs, "model_window_s").default_value()), 0.25);
  EXPECT_EQ(std::get<std::string>(*named(specs, "model_mode").default_value()), "fast");
  EXPECT_EQ(std::get<double>(*named(specs, "model_k_m").default_value()), 0.003);
}

class FilterTypes final : public SpecRegistry {
 public:
  FilterTypes() {
    NodeSpec f("test/StructFilter", "Options from a struct.");
    f.add_output(port("out", "topspin.Scalar"));
    add_params<FilterParams>(f);
    add(std::move(f));
    NodeSpec a("test/PlateA", "A plate group.");
    a.add_output(port("out", "topspin.Scalar"));
    add_param_group<Plate>(a, "plate");
    add(std::move(a));
    NodeSpec b("test/PlateB", "The same plate group.");
    b.add_input(port("in", "topspin.Scalar"));
    add_param_group<Plate>(b, "plate");
    add(std::move(b));
  }
};

ResolvedGraph load(const std::string& yaml) {
  static const FilterTypes types;
  return validate_graph(parse_graph_text(yaml, "g.yaml", {}), types);
}

const Params& params_of(const ResolvedGraph& g, const std::string& node) {
  for (const auto& n : g.nodes)
    if (n.name == node) return n.params;
  throw std::logic_error("no node " + node);
}

TEST(ParamStruct, ReadsTheStructBackFromValidatedParams) {
  const auto g = load(
      "nodes:\n"
      "  f:\n"
      "    type: test/StructFilter\n"
      "    params: {window_s: 0.5, order: 4, taps: 9, enabled: false, mode: fast, label: x, shape: gauss,\n"
      "             weights: [3, 4, 5], tags: [p, q], offset: [0.5, 0, -0.5], k_m: 0.004}\n");
  FilterOptions base;
  base.not_a_parameter = 7;
  const FilterOptions o = params_as<FilterParams>(params_of(g, "f"), {}, base);
  EXPECT_EQ(o.window_s, 0.5);
  EXPECT_EQ(o.order, 4);
  EXPECT_EQ(o.taps, 9u);
  EXPECT_FALSE(o.enabled);
  EXPECT_EQ(o.mode, Mode::kFast);
  EXPECT_EQ(o.label, "x");
  EXPECT_EQ(o.shape, "gauss");
  EXPECT_THAT(o.weights, ElementsAre(3.0, 4.0, 5.0));
  EXPECT_THAT(o.tags, ElementsAre("p", "q"));
  EXPECT_EQ(o.offset, Eigen::Vector3d(0.5, 0, -0.5));
  ASSERT_TRUE(o.k_m.has_value());
  EXPECT_EQ(*o.k_m, 0.004);
  EXPECT_EQ(o.not_a_parameter, 7);  // undeclared fields keep the base's value
}

TEST(ParamStruct, AGraphThatSetsNothingGivesTheStructsDefaults) {
  const auto g = load("nodes:\n  f: {type: test/StructFilter}\n");
  const FilterOptions o = params_as<FilterParams>(params_of(g, "f"));
  const FilterOptions d;
  EXPECT_EQ(o.window_s, d.window_s);
  EXPECT_EQ(o.mode, d.mode);
  EXPECT_EQ(o.offset, d.offset);
  EXPECT_FALSE(o.k_m.has_value());  // 0 = unset
  EXPECT_EQ(o.weights, d.weights);
}

TEST(ParamStruct, TheValidatorRefusesWhatTheDescriberRefuses) {
  auto error_of = [](const std::string& params) -> std::string {
    try {
      load("nodes:\n  f: {type: test/StructFilter, params: " + params + "}\n");
    } catch (const GraphError& e) {
      std::string messages;  // the messages only: the quoted source line names every parameter
      for (const Diagnostic& d : only_errors(e.diagnostics())) messages += d.message + "\n";
      return messages;
    }
    return "";
  };
  EXPECT_THAT(error_of("{window_s: 2}"), HasSubstr("window_s"));
  EXPECT_THAT(error_of("{order: 0}"), HasSubstr("order"));
  EXPECT_THAT(error_of("{taps: -1}"), HasSubstr("taps"));
  EXPECT_THAT(error_of("{mode: slow}"), HasSubstr("mode"));
  EXPECT_THAT(error_of("{shape: round}"), HasSubstr("shape"));
  EXPECT_THAT(error_of("{offset: [0, 0]}"), HasSubstr("offset"));
  EXPECT_THAT(error_of("{offset: [0, 0, 2]}"), HasSubstr("offset"));
  EXPECT_THAT(error_of("{weights: [1, -1]}"), HasSubstr("weights"));
  EXPECT_THAT(error_of("{k_m: 1.5}"), HasSubstr("k_m"));
  EXPECT_EQ(error_of("{window_s: 1, order: 5}"), "");
}

TEST(ParamStruct, CheckParamsValidatesOptionsBuiltInCode) {
  FilterOptions o;
  EXPECT_EQ(check_params<FilterParams>(o), "");
  o.window_s = 5;
  EXPECT_THAT(check_params<FilterParams>(o), HasSubstr("window_s"));
  o.window_s = 0.1;
  o.k_m = -1;
  EXPECT_THAT(check_params<FilterParams>(o), HasSubstr("k_m"));
}

TEST(ParamStruct, AnEnumValueWithoutANameIsAProgrammingError) {
  FilterOptions o;
  o.mode = static_cast<Mode>(9);
  EXPECT_THROW(param_specs<FilterParams>(o), std::logic_error);
}

TEST(ParamStruct, AGroupIsSetOnceInSettingsAndANodeOverridesIt) {
  const char* edges = "edges:\n  - {from: a.out, to: b.in}\n";
  {
    const auto g = load(std::string("nodes:\n  a: {type: test/PlateA}\n  b: {type: test/PlateB}\n") + edges);
    const Plate pa = param_group_as<Plate>(params_of(g, "a"), "plate");
    EXPECT_EQ(pa.width, 1.0);
    EXPECT_EQ(pa.height, 0.5);
  }
  const auto g = load(std::string("settings: {plate: {width: 3}}\n"
                                  "nodes:\n  a: {type: test/PlateA}\n"
                                  "  b: {type: test/PlateB, params: {plate.height: 1.5}}\n") +
                      edges);
  const Plate pa = param_group_as<Plate>(params_of(g, "a"), "plate");
  const Plate pb = param_group_as<Plate>(params_of(g, "b"), "plate");
  EXPECT_EQ(pa.width, 3.0);
  EXPECT_EQ(pa.height, 0.5);
  EXPECT_EQ(pb.width, 3.0);
  EXPECT_EQ(pb.height, 1.5);
  try {
    load(std::string("settings: {plate: {height: 3}}\nnodes:\n  a: {type: test/PlateA}\n  b: {type: test/PlateB}\n") +
         edges);
    ADD_FAILURE() << "plate.height 3 is out of its range";
  } catch (const GraphError& e) {
    ASSERT_EQ(only_errors(e.diagnostics()).size(), 1u);
    EXPECT_THAT(only_errors(e.diagnostics())[0].message, HasSubstr("plate.height"));
  }
}

}  // namespace
}  // namespace topspin::graph_test
