// The eval plugin's nodes in graphs: eval/CsvFlightSource (index and folder labels, units,
// transform, timeline, malformed and empty files with file and line, skipped rows),
// eval/FlightMerge (unique flight ids), eval/PredictionEvaluator on real launcher flights
// (a quarter of the 88 MPI flights through graphs/real_flights.yaml with a reduced index).
#include <cstdio>
#include <filesystem>
#include <fstream>

#include <fmt/format.h>
#include <gtest/gtest.h>

#include "../estimation_nodes/node_test_support.h"
#include "topspin/messages.h"
#include "topspin/domain/ball_flight_id.h"

namespace topspin::est_test {
namespace {

namespace fs = std::filesystem;

fs::path temp_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("topspin_eval_test_" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

void write(const fs::path& p, const std::string& text) {
  fs::create_directories(p.parent_path());
  std::ofstream(p) << text;
}

std::string source_graph(const fs::path& folder, const std::string& params) {
  return "settings: {clock: virtual}\nnodes:\n  src:\n    type: eval/CsvFlightSource\n    params: {folder: " +
         folder.string() + (params.empty() ? "" : ", " + params) +
         "}\n  sink: {type: core/NullSink}\nedges:\n  - {from: src.observations, to: sink.in}\n"
         "  - {from: src.labels, to: sink.in}\n";
}

TEST(CsvFlightSource, IndexLabelsUnitsTransformAndTimeline) {
  const fs::path d = temp_dir("source");
  // Millimetres, milliseconds, semicolons, columns in another order.
  write(d / "top/a.csv", "# recorded\nz;time;x;y\n900;0;100;10\n910;10;150;10\n920;20;200;10\n");
  write(d / "back/b.csv", "z;time;x;y\n800;100;0;0\n790;110;60;-5\n");
  write(d / "index.csv", "path,spin\ntop/a.csv,topspin\nback/b.csv,backspin\n");
  const std::string params =
      "index: index.csv, index_file_column: path, label: index_column, label_column: spin, delimiter: ';', "
      "time_column: time, time_unit: ms, position_unit: mm, rotation: [-1, 0, 0, 0, -1, 0, 0, 0, 1], "
      "translation: [2.74, 0, -0.76], start_time: 1.0, flight_gap: 0.25, first_flight_id: 5";
  Captured cap;
  const RunResult r = run_yaml(source_graph(d, params), &cap);
  ASSERT_TRUE(r.ok) << r.error;
  const auto obs = cap.of<msg::BallObservation>("src.observations");
  const auto labels = cap.of<msg::RecordedFlightLabel>("src.labels");
  ASSERT_EQ(obs.size(), 5u);
  ASSERT_EQ(labels.size(), 2u);
  EXPECT_EQ(obs[0].first, Time::from_seconds(1.0));
  EXPECT_EQ(obs[2].first, Time::from_seconds(1.02));
  EXPECT_EQ(obs[3].first, Time::from_seconds(1.02 + 0.25));  // the next flight starts flight_gap later
  EXPECT_EQ(obs[4].first, Time::from_seconds(1.28));
  EXPECT_TRUE(obs[1].second.position.isApprox(Eigen::Vector3d(2.74 - 0.15, -0.01, 0.91 - 0.76)));
  EXPECT_EQ(obs[0].second.flight, 5);
  EXPECT_EQ(obs[4].second.flight, 6);
  EXPECT_EQ(labels[0].second.label, "topspin");
  EXPECT_EQ(labels[1].second.label, "backspin");
  EXPECT_EQ(labels[1].second.file, "back/b.csv");
  EXPECT_EQ(labels[1].second.samples, 2);
  EXPECT_EQ(labels[0].second.end_time, Time::from_seconds(1.02));
  EXPECT_EQ(r.summary.at("src").at("observations").get<std::int64_t>(), 5);
  // Without an index: every *.csv under the folder (sorted), labels from the parent folder.
  Captured cap2;
  const RunResult r2 = run_yaml(
      source_graph(d, "label: parent_folder, delimiter: semicolon, time_column: time, time_unit: ms, position_unit: mm, "
                      "extension: a.csv"),
      &cap2);
  ASSERT_TRUE(r2.ok) << r2.error;
  const auto l2 = cap2.of<msg::RecordedFlightLabel>("src.labels");
  ASSERT_EQ(l2.size(), 1u);
  EXPECT_EQ(l2[0].second.label, "top");
}

TEST(CsvFlightSource, EmptyOrMalformedFilesStopTheGraphNamingFileAndLine) {
  const fs::path d = temp_dir("bad");
  write(d / "1.csv", "t,x,y,z\n0,1,0,0.2\n0.01,1.1,0,0.2\n");
  write(d / "2.csv", "t,x,y,z\n0,1,0,0.2\n0.01,1.1,zero,0.2\n");
  write(d / "3.csv", "");
  write(d / "4.csv", "t,x,y,z\n0,1,0,0.2\n0.01,nan,0,0.2\n0.02,1.2,0,0.2\n0.015,1.3,0,0.2\n0.03,1.3,0,0.2\n");
  RunResult r = run_yaml(source_graph(d, ""));
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.failed_node, "src");
  EXPECT_NE(r.error.find((d / "2.csv").string() + ":3: y field 'zero' is not a number"), std::string::npos) << r.error;
  // Skipping bad files instead: the empty one and the malformed one are reported and left out.
  Captured cap;
  r = run_yaml(source_graph(d, "on_error: skip"), &cap);
  ASSERT_TRUE(r.ok) << r.error;
  const Json& s = r.summary.at("src");
  EXPECT_EQ(s.at("skipped_files").get<std::int64_t>(), 2);
  EXPECT_EQ(s.at("flights").get<std::int64_t>(), 2);
  EXPECT_EQ(s.at("skipped_rows_non_finite").get<std::int64_t>(), 1);
  EXPECT_EQ(s.at("skipped_rows_time").get<std::int64_t>(), 1);
  EXPECT_EQ(cap.of<msg::BallObservation>("src.observations").size(), 2u + 3u);
  // Only an empty file.
  const fs::path e = temp_dir("empty");
  write(e / "only.csv", "t,x,y,z\n");
  r = run_yaml(source_graph(e, ""));
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.error.find((e / "only.csv").string() + ":1: no data rows after the header"), std::string::npos) << r.error;
  // A bad transform is refused by validation (a rule of the node type), before anything runs.
  try {
    (void)run_yaml(source_graph(d, "rotation: [1, 0, 0, 0, 1, 0, 0, 0, -1]"));
    ADD_FAILURE() << "a reflection validated as the rotation";
  } catch (const GraphError& e) {
    EXPECT_NE(std::string(e.what()).find("node 'src' (eval/CsvFlightSource): CsvFlightFormat: rotation must be "
                                         "orthonormal with determinant +1 (a rigid transform)"),
              std::string::npos)
        << e.what();
  }
}

// Two bouncing flights in a dataset frame whose surface lies 30 mm above z = 0, with times of
// their own recording clock.
fs::path raised_surface_folder(const std::string& name) {
  const fs::path d = temp_dir(name);
  for (int k = 0; k < 2; ++k) {
    const SyntheticFlight f = synthetic_flight(incoming(Eigen::Vector3d(0, -60.0 * k, 0)), 0.0005, 40 + k);
    std::string text = "t,x,y,z\n";
    for (const auto& o : f.observations)
      text += fmt::format("{:.6f},{:.6f},{:.6f},{:.6f}\n", 100.0 + o.t, o.position.x(), o.position.y(),
                          o.position.z() + 0.03);
    write(d / fmt::format("f{}.csv", k), text);
  }
  write(d / "index.txt", "file,offset\nf0.csv,-99.5\nf1.csv,-97.0\n");
  return d;
}

TEST(CsvFlightSource, TheBouncesTellTheTableHeightAndZOffsetMovesIt) {
  const fs::path d = raised_surface_folder("surface");
  RunResult r = run_yaml(source_graph(d, ""));
  ASSERT_TRUE(r.ok) << r.error;
  const Json& s = r.summary.at("src").at("surface_from_bounces");
  EXPECT_EQ(s.at("flights_with_bounce").get<std::int64_t>(), 2);
  EXPECT_NEAR(s.at("median_m").get<double>(), 0.03, 0.003);
  r = run_yaml(source_graph(d, "z_offset: -0.03"));
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_NEAR(r.summary.at("src").at("surface_from_bounces").at("median_m").get<double>(), 0.0, 0.003);
}

TEST(CsvFlightSource, RecordedTimelineKeepsTheFilesTimesWithGlobalAndPerFileOffsets) {
  const fs::path d = raised_surface_folder("recorded");
  Captured cap;
  RunResult r = run_yaml(
      source_graph(d, "index: index.txt, timeline: recorded, time_offset: -0.2, time_offset_column: offset"), &cap);
  ASSERT_TRUE(r.ok) << r.error;
  const auto labels = cap.of<msg::RecordedFlightLabel>("src.labels");
  ASSERT_EQ(labels.size(), 2u);
  // File time 100.1 s (the synthetic flights start at 0.1 s), minus 0.2, minus the file's offset.
  EXPECT_NEAR(labels[0].second.start_time.to_seconds(), 100.1 - 0.2 - 99.5, 1e-6);
  EXPECT_NEAR(labels[1].second.start_time.to_seconds(), 100.1 - 0.2 - 97.0, 1e-6);
  // Offsets that make the flights overlap, or start before 0, are refused naming the files.
  write(d / "index2.txt", "file,offset\nf0.csv,-99.5\nf1.csv,-99.6\n");
  r = run_yaml(source_graph(d, "index: index2.txt, timeline: recorded, time_offset_column: offset"));
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.error.find("flights f1.csv and f0.csv overlap"), std::string::npos) << r.error;
  r = run_yaml(source_graph(d, "timeline: recorded, time_offset: -200"));
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.error.find("f0.csv: the flight starts at"), std::string::npos) << r.error;
  write(d / "index3.txt", "file,offset\nf0.csv,soon\n");
  r = run_yaml(source_graph(d, "index: index3.txt, timeline: recorded, time_offset_column: offset"));
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.error.find("index3.txt:2: offset 'soon' is not a time offset"), std::string::npos) << r.error;
}

TEST(CsvFlightSource, TimeOffsetsWithoutTheRecordedTimelineFailValidation) {
  const fs::path d = raised_surface_folder("offset_rule");
  try {
    validate_graph(parse_graph_text(source_graph(d, "time_offset: 1.5"), "g.yaml"), registry());
    FAIL() << "validated";
  } catch (const GraphError& e) {
    EXPECT_NE(std::string(e.what()).find("time_offset and time_offset_column need timeline: recorded"),
              std::string::npos)
        << e.what();
  }
}

TEST(FlightMerge, SessionsGetUniqueFlightIds) {
  // Two sessions of the same script played one after the other (non-overlapping stamps).
  std::vector<ScriptedObservation> a = {{0.1, {2.5, 0, 0.3}, 1}, {0.2, {2.0, 0, 0.3}, 1}, {0.3, {1.5, 0, 0.3}, 2}};
  std::vector<ScriptedObservation> b = a;
  for (auto& o : b) o.t += 1.0;
  scripts()["merge_a"] = a;
  scripts()["merge_b"] = b;
  scripts()["merge_late"] = {{0.15, {2.0, 0, 0.3}, 1}};  // overlaps session a: out of order
  const std::string y =
      "settings: {clock: virtual}\nnodes:\n  a: {type: test/ObservationPlayer, params: {script: merge_a}}\n"
      "  b: {type: test/ObservationPlayer, params: {script: merge_b}}\n"
      "  merge: {type: eval/FlightMerge, params: {sessions: [a, b], id_stride: 100}}\n  sink: {type: core/NullSink}\n"
      "edges:\n  - {from: a.observations, to: merge.observations}\n  - {from: b.observations, to: merge.observations}\n"
      "  - {from: merge.merged_observations, to: sink.in}\n";
  Captured cap;
  const RunResult r = run_yaml(y, &cap);
  ASSERT_TRUE(r.ok) << r.error;
  const auto out = cap.of<msg::BallObservation>("merge.merged_observations");
  ASSERT_EQ(out.size(), 6u);
  EXPECT_EQ(out[0].second.flight, 1);
  EXPECT_EQ(out[2].second.flight, 2);
  EXPECT_EQ(out[3].second.flight, 101);
  EXPECT_EQ(out[5].second.flight, 102);
  // Session b's packet stamped 0.15 s arrives 0.1 s late, after session a's 0.2 s one.
  std::string late = y;
  late.replace(late.find("merge_b"), 7, "merge_late");
  const std::string edge = "{from: b.observations, to: merge.observations}";
  late.replace(late.find(edge), edge.size(), "{from: b.observations, to: merge.observations, delay: 0.1}");
  const RunResult r2 = run_yaml(late, nullptr);
  ASSERT_TRUE(r2.ok) << r2.error;
  EXPECT_EQ(r2.summary.at("merge").at("dropped_out_of_order").get<std::int64_t>(), 1);
}

TEST(RealFlights, QuarterOfTheMpiFlightsThroughTheRealFlightsGraph) {
  const fs::path data = fs::path(TOPSPIN_SHARED_DIR) / "data/mpi-ball-trajectories";
  if (!fs::exists(data / "index.csv")) GTEST_SKIP() << "no " << data;
  // Every 4th flight of the index (22 of 88, all four launcher sets).
  const fs::path d = temp_dir("real");
  std::ifstream in(data / "index.csv");
  std::ofstream idx(d / "index.csv");
  std::string line;
  for (int i = -1; std::getline(in, line); ++i)
    if (i < 0 || i % 4 == 0) idx << line << "\n";
  idx.close();
  const std::string graph = std::string(TOPSPIN_SOURCE_DIR) + "/graphs/real_flights.yaml";
  std::vector<std::string> set = {"nodes.flights.params.index=" + (d / "index.csv").string(),
                                  "nodes.evaluator.params.table_file=" + (d / "t.md").string(),
                                  "nodes.evaluator.params.flights_csv=" + (d / "f.csv").string(),
                                  "nodes.evaluator.params.spin_csv=" + (d / "s.csv").string(),
                                  "nodes.evaluator.params.print_table=false"};
  for (const char* n : {"est_ekf_nospin", "est_poly_nospin", "est_cf_nospin", "pred_ekf_nospin", "pred_poly_nospin",
                        "pred_cf_nospin"})
    set.push_back(std::string("nodes.") + n + "=~");
  const ResolvedGraph g = validate_graph(parse_graph_file(graph, set), registry());
  const RunResult r = run_graph(g);
  ASSERT_TRUE(r.ok) << r.error;
  const Json& s = r.summary.at("evaluator");
  EXPECT_EQ(s.at("flights").get<int>(), 22);
  EXPECT_GE(s.at("flights_with_bounce").get<int>(), 17);
  const Json& e = s.at("errors");
  for (const char* src : {"pred_ekf", "pred_poly", "pred_lm", "pred_cf"}) {
    SCOPED_TRACE(src);
    const Json& net = e.at(src).at("net").at("all");
    EXPECT_EQ(net.at("no_prediction").get<int>(), 0);
    EXPECT_EQ(net.at("bounce_failed").get<int>(), 0);
    EXPECT_LT(net.at("bounce_pos_mean_mm").get<double>(), 40.0);  // full run: 25-29 mm
    EXPECT_LT(net.at("bounce_time_mean_ms").get<double>(), 8.0);
    EXPECT_LT(net.at("hit_pos_mean_mm").get<double>(), 60.0);
    EXPECT_LT(net.at("hit_time_mean_ms").get<double>(), 100.0);  // the dissertation's bounce rows: ~66 ms
  }
  // Table III analogue on the spun balls: the fitted spin makes the LM's bounce far better.
  for (const char* set_name : {"topspin", "backspin"}) {
    const double with = e.at("pred_lm").at("net").at(set_name).at("bounce_pos_mean_mm").get<double>();
    const double without = e.at("pred_lm_nospin").at("net").at(set_name).at("bounce_pos_mean_mm").get<double>();
    EXPECT_LT(with, 0.6 * without) << set_name << ": " << with << " vs " << without;
  }
  EXPECT_GE(s.at("spin").at("spin").at("all").at("accuracy").get<double>(), 0.9);
  EXPECT_GT(s.at("timing_us").at("est_lm").at("count").get<int>(), 1000);
  EXPECT_TRUE(fs::file_size(d / "t.md") > 1000);
}

// Footage without flight ids: the estimator numbers the flights itself (kEstimatorFlightIdBase +
// 0, 1, ...), the recorded truth has the source's ids, here deliberately 1 for the first flight
// and 0 for the second, so that matching by id would pair each prediction with the other
// flight. The evaluator must match the estimator-numbered flights by time.
TEST(PredictionEvaluator, EstimatorNumberedFlightsAreMatchedToTheTruthByTime) {
  const SyntheticFlight a = synthetic_flight(incoming(), 0.002, 31);
  const double t2 = a.observations.back().t + 0.5;
  const SyntheticFlight b = synthetic_flight(
      launch(Eigen::Vector3d(2.9, -0.45, 0.3), Eigen::Vector3d(-5.2, 0.35, 1.8), Eigen::Vector3d::Zero(), t2), 0.002, 32);
  ASSERT_TRUE(a.truth.reaches_plane() && b.truth.reaches_plane());
  ASSERT_GT((a.truth.hit->position - b.truth.hit->position).norm(), 0.2);  // the flights differ
  std::vector<ScriptedObservation> footage = a.observations, truth = a.observations;
  footage.insert(footage.end(), b.observations.begin(), b.observations.end());
  truth.insert(truth.end(), b.observations.begin(), b.observations.end());
  for (std::size_t i = 0; i < footage.size(); ++i) {
    footage[i].flight = -1;                                   // no ids
    truth[i].flight = i < a.observations.size() ? 1 : 0;      // the source's ids, clashing
  }
  scripts()["eval_footage"] = footage;
  scripts()["eval_truth"] = truth;
  const std::string y =
      "settings: {clock: virtual}\nnodes:\n"
      "  cam: {type: test/ObservationPlayer, params: {script: eval_footage}}\n"
      "  rec: {type: test/ObservationPlayer, params: {script: eval_truth}}\n"
      "  est: {type: estimation/Ekf}\n  pred: {type: estimation/Predictor}\n"
      "  spin: {type: estimation/ConstantSpin}\n"
      "  evaluator: {type: eval/PredictionEvaluator, params: {plane_x: 0.15, print_table: false}}\n"
      "edges:\n  - {from: cam.observations, to: est.observations}\n  - {from: cam.observations, to: spin.observations}\n"
      "  - {from: est.state, to: pred.state}\n  - {from: pred.trajectory, to: evaluator.predictions}\n"
      "  - {from: spin.spin, to: evaluator.spin}\n  - {from: rec.observations, to: evaluator.observations}\n";
  Captured cap;
  const RunResult r = run_yaml(y, &cap);
  ASSERT_TRUE(r.ok) << r.error;
  const auto preds = cap.of<msg::PredictedTrajectory>("pred.trajectory");
  ASSERT_EQ(preds.size(), footage.size());
  EXPECT_EQ(preds.front().second.flight, domain::kEstimatorFlightIdBase);
  EXPECT_EQ(preds.back().second.flight, domain::kEstimatorFlightIdBase + 1);
  const Json& ev = r.summary.at("evaluator");
  EXPECT_EQ(ev.at("flights").get<std::int64_t>(), 2);
  EXPECT_EQ(ev.at("flights_with_plane").get<std::int64_t>(), 2);
  EXPECT_EQ(ev.at("predictions_matched_by_time").get<std::int64_t>(), static_cast<std::int64_t>(preds.size()));
  EXPECT_EQ(ev.at("predictions_unmatched").get<std::int64_t>(), 0);
  // Both flights scored against their own truth: errors of a few cm (matched by id they would
  // be > 20 cm, the distance between the two hitting points).
  const Json& net = ev.at("errors").at("pred").at("net").at("all");
  std::printf("footage without ids, matched by time: hit %.1f mm, bounce %.1f mm (mean of 2 flights)\n",
              net.at("hit_pos_mean_mm").get<double>(), net.at("bounce_pos_mean_mm").get<double>());
  EXPECT_EQ(net.at("flights").get<std::int64_t>(), 2) << net.dump();
  EXPECT_LT(net.at("hit_pos_mean_mm").get<double>(), 100.0) << net.dump();
  EXPECT_LT(net.at("bounce_pos_mean_mm").get<double>(), 60.0) << net.dump();
}

// test/SpinLeadScript: one flight's truth, predictions and spin estimates at fixed times, for
// eval/TruthSpinAfterLead. Truth every 5 ms from 0 (spin (0, -100, 0) until 0.5 s, then
// (0, -60, 0): a bounce), a prediction every 50 ms hitting at 1.0 s (from 0.8 s on: at 1.5 s,
// as if the true spin had moved it; from 1.3 s on: the next ball, flying away), estimates
// (0, 20, 0) every 50 ms from 25 ms, of flight 1 and from 1.3 s of flight 2.
class SpinLeadScript final : public Node {
 public:
  static constexpr Output<msg::BallState> kTruth{"truth", "scripted truth"};
  static constexpr Output<msg::PredictedTrajectory> kTrajectory{"trajectory", "scripted predictions"};
  static constexpr Output<msg::SpinEstimate> kSpin{"spin", "scripted estimates"};
  static NodeSpec spec() {
    return NodeSpec("test/SpinLeadScript", "scripted truth, predictions and spin estimates")
        .output(kTruth)
        .output(kTrajectory)
        .output(kSpin);
  }
  void configure(NodeContext&) override {}
  void start(NodeContext& ctx) override { ctx.call_at(Time{}, [this, &ctx] { tick(ctx); }); }

 private:
  void tick(NodeContext& ctx) {
    const Time now = ctx.now();
    const std::int64_t ms = now.ns / 1000000;
    msg::BallState truth;
    truth.valid = true;
    truth.spin = Eigen::Vector3d(0, ms < 500 ? -100 : -60, 0);
    ctx.publish(kTruth, now, truth);
    if (ms % 50 == 0) {
      msg::PredictedTrajectory p;
      p.status = ms < 1300 ? msg::PredictedTrajectory::Status::kOk : msg::PredictedTrajectory::Status::kMovingAway;
      p.flight = ms < 1300 ? 1 : 2;
      p.hitting_time = Time::from_seconds(ms < 800 ? 1.0 : 1.5);
      ctx.publish(kTrajectory, now, p);
    }
    if (ms % 50 == 25) {
      msg::SpinEstimate s;
      s.valid = true;
      s.spin = Eigen::Vector3d(0, 20, 0);
      s.confidence = 0.1;
      s.fitted_k_m = 0.0026;
      s.flight = ms < 1300 ? 1 : 2;
      ctx.publish(kSpin, now, s);
    }
    if (ms < 1500)
      ctx.call_at(now + Duration::milliseconds(5), [this, &ctx] { tick(ctx); });
    else
      ctx.finish();
  }
};

std::vector<std::pair<Time, msg::SpinEstimate>> lead_spin_outputs(double lead, RunResult* result) {
  static const bool added = [] {
    registry().add<SpinLeadScript>();
    return true;
  }();
  (void)added;
  const std::string y = fmt::format(
      "settings: {{clock: virtual}}\nnodes:\n  script: {{type: test/SpinLeadScript}}\n"
      "  lead: {{type: eval/TruthSpinAfterLead, params: {{lead: {}}}}}\n  sink: {{type: core/NullSink}}\n"
      "edges:\n  - {{from: script.spin, to: lead.estimate}}\n  - {{from: script.truth, to: lead.truth}}\n"
      "  - {{from: script.trajectory, to: lead.trajectory}}\n  - {{from: lead.spin, to: sink.in}}\n",
      lead);
  Captured cap;
  *result = run_yaml(y, &cap);
  return cap.of<msg::SpinEstimate>("lead.spin");
}

TEST(TruthSpinAfterLead, TheTrueSpinFromTheLeadOnForTheRestOfTheFlight) {
  RunResult r;
  const auto out = lead_spin_outputs(0.3, &r);
  ASSERT_TRUE(r.ok) << r.error;
  ASSERT_EQ(out.size(), 30u);  // one per estimate: 25 ms, 75 ms, ... 1475 ms
  for (const auto& [t, s] : out) {
    const double ts = t.to_seconds();
    SCOPED_TRACE(ts);
    ASSERT_TRUE(s.valid);
    if (ts < 0.7 || ts > 1.3) {
      // Before the predicted hit is 0.3 s away, and the next flight (no prediction reaches the
      // plane): the estimate as it came.
      EXPECT_EQ(s.spin, Eigen::Vector3d(0, 20, 0));
      EXPECT_DOUBLE_EQ(s.confidence, 0.1);
      EXPECT_TRUE(s.fitted_k_m.has_value());
    } else {
      // From 0.725 s (0.275 s before the hit) on: the truth at the estimate's stamp, also after
      // the prediction moved the hit 0.7 s away (latched for the flight).
      EXPECT_EQ(s.spin, Eigen::Vector3d(0, -60, 0));
      EXPECT_DOUBLE_EQ(s.confidence, 1.0);
      EXPECT_FALSE(s.fitted_k_m.has_value());  // a measured spin: no consumer rescales it
      EXPECT_EQ(s.flight, 1);
    }
  }
  EXPECT_EQ(r.summary.at("lead").at("switched_flights").get<std::int64_t>(), 1);
  EXPECT_EQ(r.summary.at("lead").at("true_spins_published").get<std::int64_t>(), 12);
  EXPECT_NEAR(r.summary.at("lead").at("lead_at_switch_mean_s").get<double>(), 0.275, 1e-9);

  // A lead longer than the flight: the truth from the first estimate with a prediction ahead
  // (the first prediction at 0 s), the spin of before the bounce until 0.5 s.
  const auto all = lead_spin_outputs(10.0, &r);
  ASSERT_TRUE(r.ok) << r.error;
  ASSERT_EQ(all.size(), 30u);
  EXPECT_EQ(all[0].second.spin, Eigen::Vector3d(0, -100, 0));
  EXPECT_EQ(all[9].second.spin, Eigen::Vector3d(0, -100, 0));  // 0.475 s
  EXPECT_EQ(all[10].second.spin, Eigen::Vector3d(0, -60, 0));  // 0.525 s

  // Lead 0: never switches.
  const auto none = lead_spin_outputs(0.0, &r);
  ASSERT_TRUE(r.ok) << r.error;
  for (const auto& [t, s] : none) EXPECT_EQ(s.spin, Eigen::Vector3d(0, 20, 0));
  EXPECT_EQ(r.summary.at("lead").at("switched_flights").get<std::int64_t>(), 0);
}

}  // namespace
}  // namespace topspin::est_test
