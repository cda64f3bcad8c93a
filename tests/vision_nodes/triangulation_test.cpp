// vision/Triangulation, vision/PixelDetectionsCsv, sim/PixelCamera and vision/FlightFromTruth in
// small graphs: four pixel cameras of the default rig -> synchroniser -> triangulation gives the
// world's ball within millimetres, exact pixels from a CSV give the points back exactly, a camera
// not in the calibration and a bad CSV line are handled, and the flight tagger gives the true ids.
#include <algorithm>
#include <cmath>

#include "vision_nodes_test_util.h"

namespace topspin::vision::test {
namespace {

// World truth linearly interpolated at t (the world's 1 kHz samples; same flight only).
std::optional<Eigen::Vector3d> truth_at(const std::vector<const Delivery*>& truth, Time t) {
  for (std::size_t i = 1; i < truth.size(); ++i) {
    const Time a = truth[i - 1]->stamp, b = truth[i]->stamp;
    if (a <= t && t <= b && b > a) {
      const auto& sa = truth[i - 1]->as<msg::BallState>();
      const auto& sb = truth[i]->as<msg::BallState>();
      if (sa.flight != sb.flight) return std::nullopt;
      const double s = (t - a).to_seconds() / (b - a).to_seconds();
      return sa.position + s * (sb.position - sa.position);
    }
  }
  return std::nullopt;
}

// One ball-machine ball seen by the four ceiling cameras as pixel cameras.
std::string pixel_graph(const std::string& camera_params, const std::string& tri_params) {
  std::string g = R"(
settings: {clock: virtual, seed: 11, log_level: warn}
nodes:
  world: {type: sim/BallWorld, params: {source: ball_machine, balls: 2, first_ball_time: 0.1, machine_period: 1.2}}
)";
  for (int i = 0; i < 4; ++i)
    g += "  cam" + std::to_string(i) + ": {type: sim/PixelCamera, params: {camera: cam" + std::to_string(i) +
         (camera_params.empty() ? "" : ", " + camera_params) + "}}\n";
  g += R"(  sync: {type: core/Synchronizer, params: {inputs: [cam0, cam1, cam2, cam3], tolerance: 0.001, min_inputs: 2}}
  tri: {type: vision/Triangulation, params: {)" +
       tri_params + R"(}}
  tag: {type: vision/FlightFromTruth}
  obs: {type: test/Probe}
  truth: {type: test/Probe}
edges:
  - {from: world.truth, to: truth.in}
  - {from: world.truth, to: tag.truth}
  - {from: sync.out, to: tri.detections}
  - {from: tri.observations, to: tag.observations}
  - {from: tag.tagged, to: obs.in}
)";
  for (int i = 0; i < 4; ++i) {
    const std::string c = "cam" + std::to_string(i);
    g += "  - {from: world.truth, to: " + c + ".truth}\n  - {from: " + c + ".detections, to: sync." + c + "}\n";
  }
  return g;
}

struct Errors {
  std::vector<double> mm;
  int observations = 0, wrong_flight = 0, untagged = 0;
};

Errors errors_against_truth() {
  Errors e;
  const auto truth = from("truth", "world.truth");
  for (const auto* d : from("obs", "tag.tagged")) {
    const auto& o = d->as<msg::BallObservation>();
    ++e.observations;
    EXPECT_TRUE(o.position.allFinite());
    EXPECT_GE(o.cameras.size(), 2u);
    EXPECT_TRUE(std::isfinite(o.reprojection_error_px));
    const auto p = truth_at(truth, d->stamp);
    if (!p) continue;
    e.mm.push_back(1000.0 * (o.position - *p).norm());
    // The true flight at that stamp.
    std::int64_t flight = -2;
    for (const auto* t : truth)
      if (t->stamp <= d->stamp) flight = t->as<msg::BallState>().flight;
    if (o.flight < 0) ++e.untagged;
    else if (o.flight != flight) ++e.wrong_flight;
  }
  return e;
}

TEST(Triangulation, FourPixelCamerasGiveTheBallWithinMillimetres) {
  // Noise-free pixels: the triangulation is exact up to the cameras' frame timing.
  {
    const RunResult r = bench().run_text(pixel_graph("pixel_noise_sigma: 0, miss_probability: 0, false_detection_probability: 0",
                                             "method: iterative"));
    ASSERT_TRUE(r.ok) << r.error;
    const Errors e = errors_against_truth();
    ASSERT_GT(e.mm.size(), 150u);
    EXPECT_LT(*std::max_element(e.mm.begin(), e.mm.end()), 0.5);
    EXPECT_LT(r.summary["tri"]["reprojection_rms_px_mean"].get<double>(), 0.01);
    EXPECT_EQ(e.wrong_flight, 0);
    EXPECT_EQ(e.untagged, 0);
    EXPECT_EQ(r.summary["tag"]["untagged"], 0);
  }
  // 0.5 px noise, misses and false detections: a few mm RMS; the gate removes false detections.
  double rms_by_method[2] = {0, 0};
  for (int m = 0; m < 2; ++m) {
    const RunResult r =
        bench().run_text(pixel_graph("pixel_noise_sigma: 0.5, miss_probability: 0.05, false_detection_probability: 0.01",
                             std::string("method: ") + (m == 0 ? "linear" : "iterative") +
                                 ", gate: pixels, max_reprojection_error: 3, refine: false"));
    ASSERT_TRUE(r.ok) << r.error;
    const Errors e = errors_against_truth();
    ASSERT_GT(e.mm.size(), 150u);
    rms_by_method[m] = rms(e.mm);
    EXPECT_LT(rms_by_method[m], 4.0) << m;
    // No observation far off: false detections were gated out.
    EXPECT_LT(*std::max_element(e.mm.begin(), e.mm.end()), 25.0) << m;
    EXPECT_GT(r.summary["tri"]["cameras_rejected_by_gate"].get<int>(), 0) << m;
    EXPECT_EQ(e.wrong_flight, 0);
  }
  std::printf("pixel cameras, 0.5 px: RMS linear %.3f mm, iterative %.3f mm\n", rms_by_method[0], rms_by_method[1]);
}

double quantile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[std::min(v.size() - 1, static_cast<std::size_t>(q * static_cast<double>(v.size())))];
}

// The same pixel cameras (0.5 px noise, 5 % misses, 1 % false detections) through the three
// gate settings: the fixed 3 px gate, the default chi-square gate with the noise estimated
// online (the node's default), and that with the maximum-likelihood refinement. All keep the
// false detections out; the summary carries each camera's residual statistics.
TEST(Triangulation, ChiSquareGateAndRefinementThroughTheNode) {
  const char* configs[] = {"method: iterative, gate: pixels, max_reprojection_error: 3, refine: false",
                           "method: iterative", "method: iterative, refine: true"};
  double median[3] = {0, 0, 0};
  for (int k = 0; k < 3; ++k) {
    const RunResult r = bench().run_text(
        pixel_graph("pixel_noise_sigma: 0.5, miss_probability: 0.05, false_detection_probability: 0.01", configs[k]));
    ASSERT_TRUE(r.ok) << r.error;
    const Errors e = errors_against_truth();
    ASSERT_GT(e.mm.size(), 150u);
    median[k] = quantile(e.mm, 0.5);
    std::printf("pixel cameras, 0.5 px, %s: %zu observations, median %.3f mm, p90 %.3f mm, RMS %.3f mm, max %.2f mm\n",
                configs[k], e.mm.size(), median[k], quantile(e.mm, 0.9), rms(e.mm), *std::max_element(e.mm.begin(), e.mm.end()));
    EXPECT_LT(*std::max_element(e.mm.begin(), e.mm.end()), 25.0) << configs[k];
    const Json& cams = r.summary["tri"]["cameras"];
    std::uint64_t rejected = 0;
    for (const char* id : {"cam0", "cam1", "cam2", "cam3"}) {
      ASSERT_TRUE(cams.contains(id)) << id;
      const Json& c = cams[id];
      EXPECT_GT(c["observations"].get<int>(), 50) << id;
      const double med = c["residual_median_px"].get<double>(), p90 = c["residual_p90_px"].get<double>();
      EXPECT_GT(med, 0.05) << id;
      EXPECT_GE(p90, med) << id;
      EXPECT_LT(p90, 2.0) << id;
      rejected += c["rejected_by_gate"].get<std::uint64_t>();
      std::printf("  %s: %d observations, residual median %.3f px, p90 %.3f px, dropped %d, sigma %.3f px\n", id,
                  c["observations"].get<int>(), med, p90, c["rejected_by_gate"].get<int>(), c["sigma_px"].get<double>());
      // The estimate (reported with the pixels gate too: pixel_noise_mode is estimated by
      // default) finds the cameras' 0.5 px, plus what the 1 ms frame timing adds.
      EXPECT_TRUE(c["sigma_estimated"].get<bool>());
      EXPECT_GT(c["sigma_px"].get<double>(), 0.35) << id;
      EXPECT_LT(c["sigma_px"].get<double>(), 1.0) << id;
      EXPECT_GT(c["noise_samples"].get<int>(), 50) << id;
    }
    EXPECT_EQ(cams["overhead"]["observations"], 0);  // the overhead camera is not in this graph
    EXPECT_GT(rejected, 0u) << configs[k];  // the false detections
    EXPECT_EQ(rejected, r.summary["tri"]["cameras_rejected_by_gate"].get<std::uint64_t>());
    if (k == 2) EXPECT_GT(r.summary["tri"]["refinement"]["refined"].get<int>(), 100);
  }
  // Equal noise: the refinement, weighted by the estimated sigmas, changes the median by a few
  // percent at most (docs/vision-geometry.md); the chi-square gate is no worse than 3 px.
  EXPECT_LE(median[2], median[1] * 1.03);
  EXPECT_LE(median[1], median[0] * 1.01);
}

TEST(Triangulation, PixelNoiseNeedsOneValueOrOnePerCamera) {
  const RunResult r = bench().run_text(pixel_graph("", "pixel_noise: [1, 2]"));
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.error.find("pixel_noise: 2 values"), std::string::npos) << r.error;
  const RunResult ok = bench().run_text(
      pixel_graph("frames: 200", "pixel_noise: [0.5, 0.5, 0.5, 0.5, 2], pixel_noise_mode: configured, gate: chi_square"));
  ASSERT_TRUE(ok.ok) << ok.error;
  EXPECT_EQ(ok.summary["tri"]["cameras"]["overhead"]["sigma_px"], 2.0);
  EXPECT_EQ(ok.summary["tri"]["cameras"]["cam0"]["sigma_px"], 0.5);
}

TEST(Triangulation, ExactPixelsFromACsvGiveThePointsBack) {
  const domain::CameraRig rig = domain::default_camera_rig();
  const std::vector<Eigen::Vector3d> points = {{0.3, 0.2, 0.25}, {1.37, -0.4, 0.4}, {2.2, 0.5, 0.15}};
  std::string csv = "t,camera,u,v\n# three points, the last one also seen by a camera the rig does not have\n";
  for (std::size_t i = 0; i < points.size(); ++i) {
    int n = 0;
    for (const char* id : {"cam0", "cam1", "cam2", "cam3"}) {
      const auto px = rig.find(id)->project(points[i]);
      ASSERT_TRUE(px);
      // Two of the cameras 0.4 ms later (inside the 2 ms grouping tolerance).
      const double t = 10.0 + 0.1 * static_cast<double>(i) + (n++ % 2 ? 0.0004 : 0.0);
      char line[128];
      std::snprintf(line, sizeof line, "%.6f,%s,%.6f,%.6f\n", t, id, px->x(), px->y());
      csv += line;
    }
  }
  csv += "10.2001,camZ,100,100\n";
  const auto dir = bench().temp_dir("csv");
  write_file(dir / "det.csv", csv);
  for (const char* method : {"linear", "iterative"}) {
    const RunResult r = bench().run_text(R"(
settings: {clock: virtual, log_level: off}
nodes:
  csv: {type: vision/PixelDetectionsCsv, params: {file: )" + (dir / "det.csv").string() + R"(}}
  tri: {type: vision/Triangulation, params: {method: )" + method + R"(}}
  obs: {type: test/Probe}
edges:
  - {from: csv.bundles, to: tri.detections}
  - {from: tri.observations, to: obs.in}
)");
    ASSERT_TRUE(r.ok) << r.error;
    const auto obs = from("obs", "tri.observations");
    ASSERT_EQ(obs.size(), 3u) << method;
    for (std::size_t i = 0; i < 3; ++i) {
      const auto& o = obs[i]->as<msg::BallObservation>();
      EXPECT_LT((o.position - points[i]).norm(), 1e-5) << method << " " << i;
      EXPECT_EQ(o.cameras.size(), 4u);
      EXPECT_LT(o.reprojection_error_px, 1e-3);
      // Stamp: the mean of the members' times, relative to the first line (time_origin first).
      EXPECT_NEAR(obs[i]->stamp.to_seconds(), 0.1 * static_cast<double>(i) + 0.0002, 1e-6);
    }
    EXPECT_EQ(r.summary["tri"]["detections_ignored"], 1);  // camZ
    EXPECT_EQ(r.summary["csv"]["bundles"], 3);
  }
}

TEST(Triangulation, BadCsvAndBadRigFailAtStartNamingFileAndLine) {
  const auto dir = bench().temp_dir("badcsv");
  write_file(dir / "bad.csv", "t,camera,u,v\n0.0,cam0,1,2\n0.1,cam1,3\n");
  const RunResult r = bench().run_text(R"(
settings: {clock: virtual, log_level: off}
nodes:
  csv: {type: vision/PixelDetectionsCsv, params: {file: )" + (dir / "bad.csv").string() + R"(}}
  tri: {type: vision/Triangulation}
edges:
  - {from: csv.bundles, to: tri.detections}
)");
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.error.find("bad.csv:3"), std::string::npos) << r.error;
  // A rig with one camera cannot triangulate.
  domain::CameraRig one = domain::default_camera_rig();
  one.cameras.resize(1);
  domain::save_camera_rig(one, (dir / "one.yaml").string());
  const RunResult r2 = bench().run_text(R"(
settings: {clock: virtual, log_level: off}
nodes:
  csv: {type: vision/PixelDetectionsCsv, params: {file: )" + (dir / "bad.csv").string() + R"(}}
  tri: {type: vision/Triangulation, params: {rig: )" + (dir / "one.yaml").string() + R"(}}
edges:
  - {from: csv.bundles, to: tri.detections}
)");
  EXPECT_FALSE(r2.ok);
}

TEST(PixelCamera, NoiseFreeDetectionsAreTheTruthPixelsAndMissesAreCounted) {
  const RunResult r = bench().run_text(pixel_graph("pixel_noise_sigma: 0, miss_probability: 0, false_detection_probability: 0, frames: 300",
                                           "method: linear") +
                               "  - {from: cam0.detections, to: obs.in}\n  - {from: cam0.truth_pixels, to: obs.in}\n");
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_EQ(r.summary["cam0"]["frames"], 300);
  const auto det = from("obs", "cam0.detections"), truth = from("obs", "cam0.truth_pixels");
  ASSERT_EQ(det.size(), 300u);
  ASSERT_EQ(truth.size(), 300u);
  int near_border = 0;
  for (std::size_t k = 0; k < det.size(); ++k) {
    const auto& d = det[k]->as<msg::BallDetection>();
    const auto& t = truth[k]->as<msg::BallDetection>();
    EXPECT_EQ(det[k]->stamp, truth[k]->stamp);
    EXPECT_EQ(d.frame_sequence, static_cast<std::int64_t>(k));
    if (t.found && !d.found) {
      // Only within `border` (2 px) of the image edge is a visible ball not detected.
      const double edge = std::min({t.pixel.x(), t.pixel.y(), 1280 - t.pixel.x(), 1024 - t.pixel.y()});
      EXPECT_LT(edge, 2.0 + 1e-9) << k;
      ++near_border;
    } else {
      EXPECT_EQ(d.found, t.found) << k;
    }
    if (d.found && t.found) EXPECT_LT((d.pixel - t.pixel).norm(), 1e-9) << k;
    // Stamped at mid-exposure of frame k.
    EXPECT_EQ(det[k]->stamp, Time::from_seconds(k / 150.0 + 0.001)) << k;
  }
  EXPECT_LE(near_border, 3);
  EXPECT_GT(r.summary["cam0"]["found"].get<int>(), 100);
  EXPECT_EQ(r.summary["cam0"]["false_detections"], 0);
  // With misses: about 30 % fewer found.
  const RunResult r2 = bench().run_text(pixel_graph("pixel_noise_sigma: 0, miss_probability: 0.3, false_detection_probability: 0, frames: 300",
                                            "method: linear"));
  ASSERT_TRUE(r2.ok) << r2.error;
  const double ratio = r2.summary["cam0"]["found"].get<double>() / r.summary["cam0"]["found"].get<double>();
  EXPECT_GT(ratio, 0.6);
  EXPECT_LT(ratio, 0.8);
}

}  // namespace
}  // namespace topspin::vision::test
