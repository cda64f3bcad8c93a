// The repository's sim graphs (graphs/sim_ball_machine.yaml, graphs/sim_scripted_rally.yaml):
// they validate against the build's plugins, run shortened with --set overrides, and give the
// numbers they promise (observation count = CSV rows = counter, determinism of the CSV bytes).
#include <algorithm>

#include "sim_nodes_test_util.h"

namespace topspin::sim::test {
namespace {

TEST(SimGraphs, BothValidate) {
  for (const char* g : {"sim_ball_machine.yaml", "sim_scripted_rally.yaml"}) {
    const ResolvedGraph r = validate_graph(parse_graph_file(repo_graph(g)), registry());
    EXPECT_TRUE(r.warnings.empty()) << g;
    EXPECT_NE(r.find_node("world"), nullptr) << g;
  }
}

TEST(SimGraphs, BallMachineGraphWritesEveryObservationToTheCsv) {
  auto run = [](const std::string& name) {
    const auto csv = bench().temp_dir(name) / "obs.csv";
    const RunResult r = bench().run_file(repo_graph("sim_ball_machine.yaml"),
                                 {"nodes.world.params.balls=4", "nodes.csv.params.file=" + csv.string()});
    EXPECT_TRUE(r.ok) << r.error;
    return std::make_pair(r, read_file(csv));
  };
  const auto [r, csv] = run("bm_a");
  ASSERT_TRUE(r.ok);
  EXPECT_NE(r.stop_reason.find("no more balls"), std::string::npos);
  const Json& count = r.summary["count"]["per_source"];
  const int observations = count["observe.observations"];
  EXPECT_EQ(count["world.labels"], 4);
  EXPECT_EQ(r.summary["csv"]["rows"], observations);
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), observations + 1);
  EXPECT_TRUE(csv.starts_with("stamp_s,position.x,position.y,position.z,")) << csv.substr(0, 80);
  // Four balls of ~0.7 s visible at 150 Hz, minus ~4 % dropouts (2 % i.i.d. + bursts).
  const int frames = r.summary["observe"]["frames"];
  EXPECT_GT(frames, 4 * 80);
  EXPECT_NEAR(static_cast<double>(observations) / frames, 1.0 - 0.039, 0.04);
  // Same graph, same bytes.
  const auto [r2, csv2] = run("bm_b");
  EXPECT_EQ(csv, csv2);
}

TEST(SimGraphs, BallMachineGraphObservationsHaveTheConfiguredRateNoiseAndLosses) {
  // The graph as it is (10 balls, 150 Hz, 2.5 mm, 2 % i.i.d. losses + bursts q = 0.005, L = 4),
  // with a probe on the observation model's two outputs.
  const Json probe = Json::parse(R"({
    "nodes": {"obs": {"type": "test/Probe"}, "truth": {"type": "test/Probe"}},
    "edges": [{"from": "observe.observations", "to": "obs.in"},
              {"from": "observe.exposure_truth", "to": "truth.in"}]})");
  const RunResult r = bench().run_file_with(repo_graph("sim_ball_machine.yaml"),
                                    {"nodes.csv.params.file=" + (bench().temp_dir("bm_stats") / "obs.csv").string()}, probe);
  ASSERT_TRUE(r.ok) << r.error;
  const auto obs = from("obs", "observe.observations");
  const auto truth = from("truth", "observe.exposure_truth");
  ASSERT_EQ(obs.size(), truth.size());
  ASSERT_GT(obs.size(), 800u);
  std::vector<double> e[3];
  int outliers = 0;
  for (std::size_t i = 0; i < obs.size(); ++i) {
    const double k = truth[i]->stamp.to_seconds() * 150.0;
    EXPECT_NEAR(k, std::round(k), 1e-6);  // on the 150 Hz exposure grid
    if (truth[i]->as<msg::BallState>().outlier) {
      ++outliers;
      continue;
    }
    const Eigen::Vector3d d = obs[i]->as<msg::BallObservation>().position - truth[i]->as<msg::BallState>().position;
    for (int a = 0; a < 3; ++a) e[a].push_back(d(a));
  }
  for (int a = 0; a < 3; ++a) {
    EXPECT_NEAR(stddev(e[a]), 0.0025, 0.1 * 0.0025) << "axis " << a;
    EXPECT_LT(std::abs(mean(e[a])), 4 * 0.0025 / std::sqrt(static_cast<double>(e[a].size())));
  }
  // Random outliers at 0.2 % per frame, no hand (a machine).
  EXPECT_LE(outliers, 8);
  // Losses: 2 % + the burst chain's stationary q / (q + 1/L) = 1.96 % of the rest: 3.92 %.
  const double expected = 0.0196 + (1 - 0.0196) * 0.02;
  EXPECT_NEAR(r.summary["observe"]["dropout_fraction"].get<double>(), expected, 0.02);
  std::cout << "sim_ball_machine.yaml: " << obs.size() << " observations, noise sigma " << 1e3 * stddev(e[0]) << " / "
            << 1e3 * stddev(e[1]) << " / " << 1e3 * stddev(e[2]) << " mm, losses "
            << r.summary["observe"]["dropout_fraction"] << " (expected " << expected << ")\n";
}

TEST(SimDocs, EveryParameterAndPortIsDocumented) {
  const std::string doc = read_file(std::filesystem::path(TOPSPIN_SOURCE_DIR) / "docs" / "sim.md");
  ASSERT_FALSE(doc.empty());
  for (const char* type : {"sim/BallWorld", "sim/ObservationModel", "sim/ScriptedRacket"}) {
    const NodeFactory* f = plugins().find(type);
    ASSERT_NE(f, nullptr) << type;
    for (const ParamSpec& p : f->spec().params())
      EXPECT_NE(doc.find("| `" + p.name() + "` |"), std::string::npos) << type << " parameter " << p.name();
    for (const PortSpec& p : f->spec().inputs()) EXPECT_NE(doc.find("`" + p.name + "`"), std::string::npos) << p.name;
    for (const PortSpec& p : f->spec().outputs()) EXPECT_NE(doc.find("`" + p.name + "`"), std::string::npos) << p.name;
  }
}

}  // namespace
}  // namespace topspin::sim::test
