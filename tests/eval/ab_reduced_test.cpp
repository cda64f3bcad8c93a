// The reduced A/B run: graphs/estimators_ab.yaml itself — nine simulated
// ball-machine settings through the observation model (2 mm noise), one stream into the outlier
// filter, the Magnus spin fit and the four estimators with and without spin, the evaluator —
// with 2 balls per setting instead of 50, asserting that the numbers stay within bounds set
// from the full run (docs/estimation.md has the full tables and how long they take), and that a
// second run gives the same numbers.
#include <filesystem>

#include <gtest/gtest.h>

#include "topspin/graph.h"
#include "topspin/plugin_loader.h"
#include "topspin/runtime.h"

namespace {

namespace fs = std::filesystem;
using topspin::Json;

topspin::PluginSet& plugins() {
  static topspin::PluginSet* set = [] {
    auto* s = new topspin::PluginSet();
    for (const char* name : {"core", "sim", "estimation", "eval"})
      s->load_file(std::string(TOPSPIN_TEST_PLUGIN_DIR) + "/libtopspin-" + name + ".so");
    return s;
  }();
  return *set;
}

TEST(EstimatorsAb, ReducedRunStaysWithinBounds) {
  const fs::path d = fs::temp_directory_path() / "topspin_eval_ab_test";
  fs::remove_all(d);
  fs::create_directories(d);
  const std::vector<std::string> set = {
      "nodes.w_topspin_high.params.balls=2",
      "nodes.evaluator.params.table_file=" + (d / "ab.md").string(),
      "nodes.evaluator.params.flights_csv=" + (d / "ab.csv").string(),
      "nodes.evaluator.params.spin_csv=" + (d / "ab_spin.csv").string(),
      "nodes.evaluator.params.print_table=false"};
  const auto g = topspin::validate_graph(
      topspin::parse_graph_file(std::string(TOPSPIN_SOURCE_DIR) + "/graphs/estimators_ab.yaml", set), plugins());
  const topspin::RunResult r = topspin::run_graph(g);
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_EQ(r.summary.at("merge").at("dropped_out_of_order").get<int>(), 0);
  const Json& s = r.summary.at("evaluator");
  ASSERT_EQ(s.at("flights").get<int>(), 18);
  EXPECT_EQ(s.at("flights_with_bounce").get<int>(), 18);
  EXPECT_EQ(s.at("flights_with_plane").get<int>(), 18);
  const Json& e = s.at("errors");
  for (const char* src : {"pred_ekf", "pred_poly", "pred_lm", "pred_cf"}) {
    SCOPED_TRACE(src);
    const Json& net = e.at(src).at("net").at("all");
    EXPECT_EQ(net.at("flights").get<int>(), 18);
    EXPECT_EQ(net.at("no_prediction").get<int>(), 0);
    EXPECT_LE(net.at("hit_failed").get<int>(), 1);
    EXPECT_LT(net.at("hit_pos_mean_mm").get<double>(), 50.0);
    EXPECT_LT(net.at("hit_time_mean_ms").get<double>(), 15.0);
    EXPECT_LT(net.at("bounce_pos_mean_mm").get<double>(), 60.0);
    // The first quarter is much worse than the net: the estimate improves with the observations.
    EXPECT_GT(e.at(src).at("quarter").at("all").at("hit_pos_mean_mm").get<double>(),
              net.at("hit_pos_mean_mm").get<double>());
  }
  // Table III: the fitted spin makes the model-based estimators' bounce prediction better.
  for (const char* src : {"pred_ekf", "pred_lm"}) {
    const double with = e.at(src).at("net").at("all").at("bounce_pos_mean_mm").get<double>();
    const double without =
        e.at(std::string(src) + "_nospin").at("net").at("all").at("bounce_pos_mean_mm").get<double>();
    EXPECT_LT(with, 0.7 * without) << src;
  }
  EXPECT_GT(s.at("spin").at("spin").at("all").at("accuracy").get<double>(), 0.5);
  EXPECT_GT(s.at("timing_us").at("est_lm").at("count").get<int>(), 500);
  EXPECT_TRUE(fs::file_size(d / "ab.md") > 2000);
  EXPECT_TRUE(fs::file_size(d / "ab.csv") > 2000);
  // Virtual time and seeded sources: the same graph gives the same numbers.
  const topspin::RunResult again = topspin::run_graph(g);
  ASSERT_TRUE(again.ok) << again.error;
  EXPECT_EQ(again.summary.at("evaluator").at("errors"), s.at("errors"));
  EXPECT_EQ(again.summary.at("evaluator").at("spin"), s.at("spin"));
}

}  // namespace
