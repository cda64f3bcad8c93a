// Evaluation of triangulation accuracy against truth (Appendix A Table 3 analogue): 2 and 4
// cameras, linear vs iterative, 0.5 px pixel noise, on the real ball flights of the MPI-IS data
// set brought into the table frame. Targets: <= 2 mm RMS with 4 cameras, iterative
// better than linear.
#include "topspin/vision/triangulation_evaluation.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>

namespace topspin::vision {
namespace {

std::vector<Eigen::Vector3d> real_flight_points() {
  const std::string folder = std::string(TOPSPIN_SHARED_DIR) + "/data/mpi-ball-trajectories";
  if (!std::filesystem::exists(folder)) return flight_volume_points(4000, 11);
  return load_mpi_flight_points(folder);
}

TEST(TriangulationEvaluation, RealFlightsAreInTheTableFrame) {
  const std::string folder = std::string(TOPSPIN_SHARED_DIR) + "/data/mpi-ball-trajectories";
  if (!std::filesystem::exists(folder)) GTEST_SKIP() << "no ../shared data in this checkout";
  const auto pts = load_mpi_flight_points(folder);
  ASSERT_GT(pts.size(), 5000u);
  double min_z = 1e9, min_x = 1e9, max_x = -1e9;
  for (const auto& p : pts) {
    min_z = std::min(min_z, p.z());
    min_x = std::min(min_x, p.x());
    max_x = std::max(max_x, p.x());
  }
  EXPECT_NEAR(min_z, 0.02, 0.015);  // ball centre at the bounce: one radius above the table
  EXPECT_GT(max_x, 2.5);            // launched from the opponent's end
  EXPECT_LT(min_x, 0.5);            // flies towards the robot
}

TEST(TriangulationEvaluation, MeetsTheTable3TargetsAtHalfAPixel) {
  const auto rig = domain::default_camera_rig();
  const auto pts = real_flight_points();
  const std::vector<std::string> four = {"cam0", "cam1", "cam2", "cam3"};
  const std::vector<std::string> two = {"cam0", "cam1"};
  const auto lin4 = evaluate_triangulation(rig, rig, pts, four, TriangulationMethod::kLinear, 0.5, 1);
  const auto it4 = evaluate_triangulation(rig, rig, pts, four, TriangulationMethod::kIterative, 0.5, 1);
  const auto lin2 = evaluate_triangulation(rig, rig, pts, two, TriangulationMethod::kLinear, 0.5, 1);
  const auto it2 = evaluate_triangulation(rig, rig, pts, two, TriangulationMethod::kIterative, 0.5, 1);
  std::printf("%s", triangulation_table_markdown({lin2, it2, lin4, it4}).c_str());
  for (const auto* r : {&lin4, &it4, &lin2, &it2}) {
    EXPECT_GT(r->points, 1000) << r->label;
    EXPECT_GE(r->points, r->attempted * 99 / 100) << r->label << ": the gate rejects almost nothing at 0.5 px";
  }
  EXPECT_LE(it4.rms_mm, 2.0);
  EXPECT_LT(it4.rms_mm, lin4.rms_mm);
  // Two cameras at similar depths: the reweighting changes almost nothing (as in Table 3, where
  // both are 3.2 mm); it must not be worse.
  EXPECT_LE(it2.rms_mm, lin2.rms_mm * 1.001);
  EXPECT_LT(it4.rms_mm, it2.rms_mm);  // more cameras, smaller error
  EXPECT_LT(it4.reprojection_rms_px, lin4.reprojection_rms_px);
  // Noise-free pixels: exact (the error is the noise's alone).
  const auto exact = evaluate_triangulation(rig, rig, pts, four, TriangulationMethod::kIterative, 0.0, 1);
  EXPECT_LT(exact.max_mm, 1e-3);
}

TriangulationEvalConfig config(const std::string& label, TriangulationMethod method, TriangulationGate gate,
                               bool estimate, bool refine, double sigma_px = 1.0) {
  TriangulationEvalConfig c;
  c.label = label;
  c.options.method = method;
  c.options.gate = gate;
  c.options.pixel_noise_px = sigma_px;
  c.options.refine = refine;
  c.estimate_noise = estimate;
  return c;
}

// The broadcast-style case: three cameras at about 25 m with f = 5600 px and 2.3 px median
// detection noise. Every detection is correct, so every camera the gate drops is a correct one.
TEST(TriangulationEvaluation, BroadcastRigChiSquareGateKeepsTheCorrectCameras) {
  const auto rig = broadcast_camera_rig();
  const auto pts = flight_volume_points(2055, 17);
  const std::vector<std::string> ids = {"end_near", "end_far", "side"};
  const double sigma = sigma_from_median_radial_error(2.3);
  std::vector<TriangulationEvalRow> rows;
  using G = TriangulationGate;
  for (const auto method : {TriangulationMethod::kIterative, TriangulationMethod::kLinear}) {
    const std::string m = method == TriangulationMethod::kLinear ? "linear" : "iterative";
    TriangulationEvalConfig none = config(m + ", no gate", method, G::kPixels, false, false);
    none.options.max_reprojection_error_px = 0;
    const auto no_gate = evaluate_triangulation(rig, rig, pts, ids, none, sigma, 5);
    const auto px4 = evaluate_triangulation(rig, rig, pts, ids, config(m + ", 4 px gate", method, G::kPixels, false, false), sigma, 5);
    const auto px4_ml = evaluate_triangulation(
        rig, rig, pts, ids, config(m + ", 4 px gate + ML refinement", method, G::kPixels, false, true), sigma, 5);
    const auto chi_cfg = evaluate_triangulation(
        rig, rig, pts, ids, config(m + ", chi-square 0.999, sigma configured", method, G::kChiSquare, false, false, sigma),
        sigma, 5);
    const auto ml_cfg = evaluate_triangulation(
        rig, rig, pts, ids, config(m + ", chi-square configured + ML refinement", method, G::kChiSquare, false, true, sigma),
        sigma, 5);
    const auto chi = evaluate_triangulation(
        rig, rig, pts, ids, config(m + ", chi-square 0.999, sigma estimated (prior 1 px)", method, G::kChiSquare, true, false),
        sigma, 5);
    const auto ml = evaluate_triangulation(
        rig, rig, pts, ids, config(m + ", chi-square estimated + ML refinement", method, G::kChiSquare, true, true), sigma, 5);
    rows.insert(rows.end(), {no_gate, px4, px4_ml, chi_cfg, ml_cfg, chi, ml});
    ASSERT_GT(px4.attempted, 2000) << m;
    // The fixed gate drops a correct camera from more than 1 point in 40, and costs accuracy.
    EXPECT_GT(px4.points_with_rejection, px4.attempted / 40) << m;
    EXPECT_GT(px4.median_mm, no_gate.median_mm * 1.01) << m;
    for (const auto* r : {&chi_cfg, &ml_cfg, &chi, &ml}) {
      // The chi-square gate keeps the correct cameras: a camera is lost (dropped, or the point
      // left unsolved) in about 1 point in 200 or fewer, at least 5 times fewer than with 4 px
      // (the estimated rows include the start, where the 1 px prior is half the true noise).
      const int lost = r->points_with_rejection + (r->attempted - r->points);
      EXPECT_LT(lost, r->attempted / 100) << r->label;
      EXPECT_LT(5 * lost, px4.points_with_rejection + (px4.attempted - px4.points)) << r->label;
      EXPECT_LE(r->median_mm, no_gate.median_mm * 1.02) << r->label;
      EXPECT_LT(r->median_mm, px4.median_mm) << r->label;
    }
    EXPECT_LE(chi_cfg.median_mm, no_gate.median_mm * 1.005) << m;
    // The online estimate finds the true noise.
    for (double s : chi.sigma_px) EXPECT_NEAR(s, sigma, 0.1 * sigma) << m;
    // ML refinement does not make the error worse (median and p90): with the noise configured
    // it is the iterative point to 0.5 %; with the noise estimated, the weights carry the
    // estimate's few-percent error (2 % allowed).
    EXPECT_LE(ml_cfg.median_mm, chi_cfg.median_mm * 1.005) << m;
    EXPECT_LE(ml_cfg.p90_mm, chi_cfg.p90_mm * 1.005) << m;
    EXPECT_LE(ml.median_mm, chi.median_mm * 1.02) << m;
    EXPECT_LE(ml.p90_mm, chi.p90_mm * 1.02) << m;
    EXPECT_LE(px4_ml.median_mm, px4.median_mm * 1.005) << m;
    EXPECT_EQ(ml.refined, ml.points) << m;
  }
  std::printf("broadcast rig, %.3f px per axis (2.3 px median):\n%s", sigma,
              triangulation_gate_table_markdown(rows).c_str());
}

// Cameras of different noise (1, 2 and 4 times 1.3 px): the weights 1/sigma^2 of the
// refinement, with the noise estimated online, are where it gains over the iterative method.
TEST(TriangulationEvaluation, BroadcastRigUnequalNoiseRefinementGains) {
  const auto rig = broadcast_camera_rig();
  const auto pts = flight_volume_points(2055, 17);
  const std::vector<std::string> ids = {"end_near", "end_far", "side"};
  using G = TriangulationGate;
  std::vector<TriangulationEvalRow> rows;
  for (const auto method : {TriangulationMethod::kIterative, TriangulationMethod::kLinear}) {
    const std::string m = method == TriangulationMethod::kLinear ? "linear" : "iterative";
    auto chi_c = config(m + ", chi-square estimated", method, G::kChiSquare, true, false);
    auto ml_c = config(m + ", chi-square estimated + ML refinement", method, G::kChiSquare, true, true);
    auto px_c = config(m + ", 4 px gate", method, G::kPixels, false, false);
    chi_c.noise_scale = ml_c.noise_scale = px_c.noise_scale = {1.0, 2.0, 4.0};
    const auto px4 = evaluate_triangulation(rig, rig, pts, ids, px_c, 1.3, 9);
    const auto chi = evaluate_triangulation(rig, rig, pts, ids, chi_c, 1.3, 9);
    const auto ml = evaluate_triangulation(rig, rig, pts, ids, ml_c, 1.3, 9);
    rows.insert(rows.end(), {px4, chi, ml});
    EXPECT_NEAR(ml.sigma_px[0], 1.3, 0.3) << m;  // the least noisy camera: the widest spread
    EXPECT_NEAR(ml.sigma_px[1], 2.6, 0.26) << m;
    EXPECT_NEAR(ml.sigma_px[2], 5.2, 0.52) << m;
    EXPECT_LT(ml.median_mm, chi.median_mm * 0.9) << m;
    EXPECT_LT(ml.p90_mm, chi.p90_mm * 0.9) << m;
    EXPECT_GE(ml.points, ml.attempted * 995 / 1000) << m;
  }
  std::printf("broadcast rig, unequal noise 1.3 / 2.6 / 5.2 px per axis:\n%s",
              triangulation_gate_table_markdown(rows).c_str());
}

// The lab rig on the real MPI-IS flights: the chi-square gate and the refinement on the geometry
// every other triangulation figure uses.
TEST(TriangulationEvaluation, LabRigRealFlightsChiSquareAndRefinement) {
  const auto rig = domain::default_camera_rig();
  const auto pts = real_flight_points();
  std::vector<TriangulationEvalRow> rows;
  for (const double noise : {0.5, 1.0}) {
    for (const auto& ids : {std::vector<std::string>{"cam0", "cam1"}, std::vector<std::string>{"cam0", "cam1", "cam2", "cam3"}}) {
      const std::string cams = std::to_string(ids.size()) + " cameras, " + std::to_string(noise).substr(0, 3) + " px, ";
      using G = TriangulationGate;
      const auto m = TriangulationMethod::kIterative;
      const auto px4 = evaluate_triangulation(rig, rig, pts, ids, config(cams + "iterative, 4 px gate", m, G::kPixels, false, false), noise, 1);
      const auto chi = evaluate_triangulation(rig, rig, pts, ids, config(cams + "iterative, chi-square estimated", m, G::kChiSquare, true, false), noise, 1);
      const auto ml = evaluate_triangulation(rig, rig, pts, ids, config(cams + "iterative, chi-square + ML", m, G::kChiSquare, true, true), noise, 1);
      const auto lin = evaluate_triangulation(rig, rig, pts, ids, config(cams + "linear, 4 px gate", TriangulationMethod::kLinear, G::kPixels, false, false), noise, 1);
      const auto lin_ml = evaluate_triangulation(rig, rig, pts, ids, config(cams + "linear, chi-square + ML", TriangulationMethod::kLinear, G::kChiSquare, true, true), noise, 1);
      rows.insert(rows.end(), {lin, px4, chi, lin_ml, ml});
      EXPECT_GE(chi.points, chi.attempted * 995 / 1000) << chi.label;
      EXPECT_LE(ml.median_mm, chi.median_mm * 1.005) << ml.label;
      EXPECT_LE(ml.p90_mm, chi.p90_mm * 1.005) << ml.label;
      EXPECT_LE(lin_ml.median_mm, lin.median_mm * 1.005) << lin_ml.label;
      for (double s : chi.sigma_px) EXPECT_NEAR(s, noise, 0.1 * noise) << chi.label;
    }
  }
  std::printf("lab rig, real flights:\n%s", triangulation_gate_table_markdown(rows).c_str());
}

TEST(TriangulationEvaluation, BadArguments) {
  const auto rig = domain::default_camera_rig();
  EXPECT_THROW(evaluate_triangulation(rig, rig, {}, {"cam0"}, TriangulationMethod::kLinear, 0.5, 1), std::invalid_argument);
  EXPECT_THROW(evaluate_triangulation(rig, rig, {}, {"cam0", "camX"}, TriangulationMethod::kLinear, 0.5, 1),
               std::invalid_argument);
  EXPECT_THROW(load_mpi_flight_points("/nonexistent"), std::runtime_error);
}

}  // namespace
}  // namespace topspin::vision
