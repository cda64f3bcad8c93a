// Tests of N-view triangulation (topspin/vision/triangulation.h): exactness without noise,
// undistortion, reweighting, gating (fixed pixels and chi-square), the maximum-likelihood
// refinement and its guard, the online pixel-noise estimate, the residual histogram, bad input,
// and the CSV detection reader and grouping.
#include "topspin/vision/triangulation.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <random>
#include <sstream>

#include "topspin/vision/triangulation_csv.h"

namespace topspin::vision {
namespace {

using domain::CameraRig;
using ::testing::HasSubstr;

std::vector<PixelObservation> observe(const CameraRig& rig, const Eigen::Vector3d& p,
                                      const std::vector<std::size_t>& cams) {
  std::vector<PixelObservation> obs;
  for (std::size_t c : cams) {
    const auto px = rig.cameras[c].project(p);
    EXPECT_TRUE(px.has_value());
    obs.push_back({c, *px});
  }
  return obs;
}

class TriangulationTest : public ::testing::TestWithParam<TriangulationMethod> {};

TEST_P(TriangulationTest, NoiseFreeDistortedPixelsGiveTheExactPointForEverySubset) {
  TriangulationOptions opt;
  opt.method = GetParam();
  const Triangulator tri(domain::default_camera_rig(), opt);
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> ux(0.1, 2.6), uy(-0.7, 0.7), uz(0.02, 0.5);
  const std::vector<std::vector<std::size_t>> subsets = {
      {0, 1}, {0, 2}, {1, 3}, {2, 3}, {0, 1, 2}, {0, 1, 2, 3}, {0, 1, 2, 3, 4}, {4, 0}};
  double worst = 0;
  for (int i = 0; i < 100; ++i) {
    const Eigen::Vector3d p(ux(rng), uy(rng), uz(rng));
    for (const auto& subset : subsets) {
      if (subset.back() == 0 || subset.size() == 5) {
        // The overhead camera only sees a band around the net.
        if (!tri.rig().cameras[4].in_image(*tri.rig().cameras[4].project(p))) continue;
      }
      const TriangulationResult r = tri.triangulate(observe(tri.rig(), p, subset));
      ASSERT_TRUE(r.ok()) << r.message;
      worst = std::max(worst, (r.point - p).norm());
      EXPECT_EQ(r.cameras_used, subset);
      EXPECT_TRUE(r.cameras_rejected.empty());
      EXPECT_LT(r.max_error_px, 1e-5);
      ASSERT_EQ(r.residuals.size(), subset.size());
    }
  }
  EXPECT_LT(worst, 1e-7);
}

INSTANTIATE_TEST_SUITE_P(Methods, TriangulationTest,
                         ::testing::Values(TriangulationMethod::kLinear, TriangulationMethod::kIterative));

TEST(Triangulation, SkippingUndistortionWouldBeWrong) {
  // The same rays through raw (distorted) pixels miss the point by millimetres: undistortion is
  // doing real work in the exact result above.
  const CameraRig rig = domain::default_camera_rig();
  const Eigen::Vector3d p(0.2, 0.6, 0.3);
  std::vector<Eigen::Matrix<double, 3, 4>> proj;
  std::vector<Eigen::Vector2d> raw;
  for (std::size_t c = 0; c < 4; ++c) {
    proj.push_back(rig.cameras[c].projection_matrix());
    raw.push_back(*rig.cameras[c].project(p));
  }
  const auto x = triangulate_linear(proj, raw);
  ASSERT_TRUE(x.has_value());
  EXPECT_GT((*x - p).norm(), 0.005);
}

TEST(Triangulation, IterativeReducesReprojectionErrorUnderNoise) {
  const CameraRig rig = domain::default_camera_rig();
  TriangulationOptions lin_opt;
  lin_opt.method = TriangulationMethod::kLinear;
  lin_opt.max_reprojection_error_px = 0;  // no gate: compare the raw solvers
  TriangulationOptions it_opt = lin_opt;
  it_opt.method = TriangulationMethod::kIterative;
  const Triangulator lin(rig, lin_opt), it(rig, it_opt);
  std::mt19937_64 rng(3);
  std::normal_distribution<double> noise(0, 1.0);
  std::uniform_real_distribution<double> ux(0.0, 2.74), uy(-0.76, 0.76), uz(0.0, 0.6);
  double sum_lin = 0, sum_it = 0;
  int it_better = 0;
  const int n = 300;
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d p(ux(rng), uy(rng), uz(rng));
    auto obs = observe(rig, p, {0, 1, 2, 3});
    for (auto& o : obs) o.pixel += Eigen::Vector2d(noise(rng), noise(rng));
    const auto rl = lin.triangulate(obs);
    const auto ri = it.triangulate(obs);
    ASSERT_TRUE(rl.ok() && ri.ok());
    EXPECT_GE(ri.iterations, 1);
    EXPECT_LE(ri.iterations, it_opt.max_iterations);
    sum_lin += rl.rms_error_px;
    sum_it += ri.rms_error_px;
    if (ri.rms_error_px <= rl.rms_error_px + 1e-9) ++it_better;
  }
  EXPECT_LT(sum_it, sum_lin);
  EXPECT_GT(it_better, n * 9 / 10);
}

TEST(Triangulation, GateDropsTheCameraThatSawAWrongBlob) {
  const Triangulator tri(domain::default_camera_rig());
  const Eigen::Vector3d p(1.0, -0.2, 0.25);
  auto obs = observe(tri.rig(), p, {0, 1, 2, 3});
  obs[2].pixel += Eigen::Vector2d(40, -25);  // cam2 detected the player's hand
  const auto r = tri.triangulate(obs);
  ASSERT_TRUE(r.ok()) << r.message;
  EXPECT_EQ(r.cameras_rejected, std::vector<std::size_t>{2});
  EXPECT_EQ(r.cameras_used, (std::vector<std::size_t>{0, 1, 3}));
  EXPECT_LT((r.point - p).norm(), 1e-7);
  // Without the gate the same input is off by centimetres.
  TriangulationOptions no_gate;
  no_gate.max_reprojection_error_px = 0;
  const auto r2 = Triangulator(domain::default_camera_rig(), no_gate).triangulate(obs);
  ASSERT_TRUE(r2.ok());
  EXPECT_GT((r2.point - p).norm(), 0.01);
  EXPECT_GT(r2.max_error_px, 4.0);
}

TEST(Triangulation, TwoInconsistentViewsAreReportedNotHidden) {
  const Triangulator tri(domain::default_camera_rig());
  const Eigen::Vector3d p(1.2, 0.1, 0.3);
  auto obs = observe(tri.rig(), p, {0, 3});
  // Move cam3's detection 30 px across the epipolar line of cam0's ray: not the same ball.
  const Eigen::Vector3d c0 = tri.rig().cameras[0].camera_center();
  const Eigen::Vector2d e1 = *tri.rig().cameras[3].project(c0 + 0.9 * (p - c0));
  const Eigen::Vector2d e2 = *tri.rig().cameras[3].project(c0 + 1.1 * (p - c0));
  const Eigen::Vector2d along = (e2 - e1).normalized();
  obs[1].pixel += 30 * Eigen::Vector2d(-along.y(), along.x());
  const auto r = tri.triangulate(obs);
  EXPECT_EQ(r.status, TriangulationStatus::kReprojectionTooLarge);
  EXPECT_THAT(r.message, HasSubstr("exceeds the gate"));
  EXPECT_EQ(r.cameras_used.size(), 2u);
  EXPECT_TRUE(r.point.allFinite());
  EXPECT_GT(r.max_error_px, 4.0);
}

TEST(Triangulation, BadInputGetsAnExplicitStatus) {
  const Triangulator tri(domain::default_camera_rig());
  const Eigen::Vector3d p(1.0, 0, 0.2);
  EXPECT_EQ(tri.triangulate({}).status, TriangulationStatus::kTooFewViews);
  EXPECT_EQ(tri.triangulate(observe(tri.rig(), p, {1})).status, TriangulationStatus::kTooFewViews);
  auto obs = observe(tri.rig(), p, {0, 1});
  obs[1].camera = 9;
  auto r = tri.triangulate(obs);
  EXPECT_EQ(r.status, TriangulationStatus::kInvalidInput);
  EXPECT_THAT(r.message, HasSubstr("camera index 9"));
  obs[1].camera = 0;
  r = tri.triangulate(obs);
  EXPECT_EQ(r.status, TriangulationStatus::kInvalidInput);
  EXPECT_THAT(r.message, HasSubstr("'cam0' observed twice"));
  obs = observe(tri.rig(), p, {0, 1});
  obs[0].pixel.x() = std::numeric_limits<double>::quiet_NaN();
  r = tri.triangulate(obs);
  EXPECT_EQ(r.status, TriangulationStatus::kInvalidInput);
  EXPECT_THAT(r.message, HasSubstr("'cam0': pixel is not finite"));
  EXPECT_TRUE(r.point.allFinite());
  TriangulationOptions bad;
  bad.min_cameras = 1;
  EXPECT_THROW(Triangulator(domain::default_camera_rig(), bad), std::invalid_argument);
  CameraRig broken = domain::default_camera_rig();
  broken.cameras[1].intrinsics.fx = 0;
  EXPECT_THROW(Triangulator{broken}, std::invalid_argument);
}

TEST(Triangulation, ParallelRaysAreDegenerate) {
  CameraRig rig = domain::default_camera_rig();
  rig.cameras[1] = rig.cameras[0];  // same pose: both rays coincide
  rig.cameras[1].id = "twin";
  const Triangulator tri(rig);
  const auto r = tri.triangulate(observe(rig, Eigen::Vector3d(1.0, 0.1, 0.2), {0, 1}));
  EXPECT_EQ(r.status, TriangulationStatus::kDegenerate);
  EXPECT_FALSE(r.ok());
  EXPECT_TRUE(r.point.allFinite());
}

TEST(Triangulation, IntersectionBehindTheCamerasIsRejected) {
  // Two cameras side by side looking along +z; negative disparity puts the intersection behind.
  CameraRig rig;
  for (int i = 0; i < 2; ++i) {
    domain::CameraModel cam;
    cam.id = "c" + std::to_string(i);
    cam.width = 1000;
    cam.height = 1000;
    cam.intrinsics = {1000, 1000, 500, 500, {}};
    cam.table_from_camera.translation() = Eigen::Vector3d(i * 1.0, 0, 0);
    rig.cameras.push_back(cam);
  }
  const Triangulator tri(rig);
  // Point (0.5, 0, -2) "projects" with u = f X/Z + c: c0 -> 500 - 250, c1 -> 500 + 250.
  std::vector<PixelObservation> obs = {{0, {250, 500}}, {1, {750, 500}}};
  const auto r = tri.triangulate(obs);
  EXPECT_EQ(r.status, TriangulationStatus::kBehindCamera);
  EXPECT_THAT(r.message, HasSubstr("behind camera"));
  // Positive disparity: in front, fine.
  obs = {{0, {750, 500}}, {1, {250, 500}}};
  const auto ok = tri.triangulate(obs);
  ASSERT_TRUE(ok.ok()) << ok.message;
  EXPECT_LT((ok.point - Eigen::Vector3d(0.5, 0, 2)).norm(), 1e-9);
}

TEST(DetectionsCsv, ParsesHeaderCommentsAndCrlf) {
  const std::string text =
      "# recorded 2024\r\nT, Camera, U, V\r\n0.0,cam0,100.5,200\r\n\r\n0.0001, cam1 ,+3e2, -4\n";
  const auto d = parse_pixel_detections_csv(text, "x.csv");
  ASSERT_EQ(d.size(), 2u);
  EXPECT_EQ(d[0].camera, "cam0");
  EXPECT_DOUBLE_EQ(d[0].u, 100.5);
  EXPECT_EQ(d[0].line, 3);
  EXPECT_EQ(d[1].camera, "cam1");
  EXPECT_DOUBLE_EQ(d[1].u, 300);
  EXPECT_DOUBLE_EQ(d[1].v, -4);
  EXPECT_EQ(d[1].line, 5);
}

std::string csv_error(const std::string& text) {
  try {
    parse_pixel_detections_csv(text, "d.csv");
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "no error";
}

TEST(DetectionsCsv, ErrorsNameTheLine) {
  EXPECT_EQ(csv_error("t,camera,u,v\n0,cam0,1,2\n0,cam1,1\n"), "d.csv:3: expected 4 fields t,camera,u,v, got 3");
  EXPECT_EQ(csv_error("0,cam0,1,2,3\n"), "d.csv:1: expected 4 fields t,camera,u,v, got 5");
  EXPECT_EQ(csv_error("0,cam0,abc,2\n"), "d.csv:1: field u: not a number: 'abc'");
  EXPECT_EQ(csv_error("0,cam0,1,\n"), "d.csv:1: field v: not a number: ''");
  EXPECT_EQ(csv_error("nan,cam0,1,2\n"), "d.csv:1: field t: must be finite");
  EXPECT_EQ(csv_error("1,cam0,inf,2\n"), "d.csv:1: field u: must be finite");
  EXPECT_THAT(csv_error("1,,1,2\n"), HasSubstr("d.csv:1: field camera: '' is not a camera id"));
  EXPECT_THAT(csv_error("1,cam 0,1,2\n"), HasSubstr("is not a camera id"));
  EXPECT_EQ(csv_error("0,cam0,1,2\nt,camera,u,v\n"), "d.csv:2: field t: not a number: 't'");
  EXPECT_THROW(read_pixel_detections_csv("/nonexistent.csv"), std::runtime_error);
  EXPECT_TRUE(parse_pixel_detections_csv("", "e.csv").empty());
}

TEST(DetectionsCsv, GroupsByToleranceOnePerCamera) {
  std::vector<PixelDetection> d = {
      {0.0200, "cam1", 1, 1, 1}, {0.0000, "cam0", 1, 1, 2}, {0.0003, "cam1", 1, 1, 3},
      {0.0004, "cam1", 1, 1, 4},  // second cam1 within tolerance: new group
      {0.0066, "cam0", 1, 1, 5}, {0.0068, "cam2", 1, 1, 6},
  };
  const auto g = group_by_time(d, 0.001);
  ASSERT_EQ(g.size(), 4u);
  EXPECT_EQ(g[0].detections.size(), 2u);
  EXPECT_NEAR(g[0].t, 0.00015, 1e-12);
  EXPECT_EQ(g[1].detections.size(), 1u);
  EXPECT_EQ(g[1].detections[0].line, 4);
  EXPECT_EQ(g[2].detections.size(), 2u);
  EXPECT_NEAR(g[2].t, 0.0067, 1e-12);
  EXPECT_EQ(g[3].detections[0].camera, "cam1");
  EXPECT_EQ(group_by_time(d, 0.0).size(), 6u);
  EXPECT_THROW(group_by_time(d, -1), std::invalid_argument);
}

TEST(DetectionsCsv, EndToEndFromCsvToPoints) {
  const Triangulator tri(domain::default_camera_rig());
  std::ostringstream csv;
  csv << std::setprecision(12) << "t,camera,u,v\n";
  const Eigen::Vector3d a(0.5, 0.1, 0.3), b(0.6, 0.12, 0.31);
  for (std::size_t c = 0; c < 4; ++c) {
    const auto pa = *tri.rig().cameras[c].project(a);
    csv << 0.0 + 1e-5 * c << ',' << tri.rig().cameras[c].id << ',' << pa.x() << ',' << pa.y() << '\n';
  }
  for (std::size_t c = 1; c < 3; ++c) {
    const auto pb = *tri.rig().cameras[c].project(b);
    csv << 1.0 / 150 << ',' << tri.rig().cameras[c].id << ',' << pb.x() << ',' << pb.y() << '\n';
  }
  csv << 2.0 / 150 << ",cam3,10,10\n";  // alone: too few views
  const auto groups = group_by_time(parse_pixel_detections_csv(csv.str(), "mem.csv"), 0.0005);
  ASSERT_EQ(groups.size(), 3u);
  const auto points = triangulate_groups(tri, groups, "mem.csv");
  ASSERT_EQ(points.size(), 3u);
  ASSERT_TRUE(points[0].result.ok());
  EXPECT_LT((points[0].result.point - a).norm(), 1e-6);
  ASSERT_TRUE(points[1].result.ok());
  EXPECT_LT((points[1].result.point - b).norm(), 1e-6);
  EXPECT_EQ(points[2].result.status, TriangulationStatus::kTooFewViews);
  std::ostringstream out;
  write_triangulated_csv(points, tri, out);
  EXPECT_THAT(out.str(), HasSubstr("t,status,x,y,z,rms_px,max_px,cameras,rejected\n0.000015000,ok,0.500000,0.100000,0.300000,0.0000,0.0000,"));
  EXPECT_THAT(out.str(), HasSubstr(",cam0|cam1|cam2|cam3,\n"));
  EXPECT_THAT(out.str(), HasSubstr("0.013333333,too_few_views,,,,,,,\n"));
  const auto bad = group_by_time(parse_pixel_detections_csv("0,camX,1,2\n0,cam0,1,2\n", "b.csv"), 0.001);
  try {
    triangulate_groups(tri, bad, "b.csv");
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "b.csv:1: unknown camera 'camX' (not in the calibration)");
  }
}

TEST(ChiSquare, QuantilesMatchTheTables) {
  EXPECT_NEAR(chi_square_quantile(2, 0.999), 13.8155, 1e-3);
  EXPECT_NEAR(chi_square_quantile(1, 0.95), 3.8415, 1e-3);
  EXPECT_NEAR(chi_square_quantile(3, 0.999), 16.2662, 1e-3);
  EXPECT_NEAR(chi_square_quantile(5, 0.99), 15.0863, 1e-3);
  EXPECT_NEAR(chi_square_quantile(20, 0.5), 19.3374, 1e-3);
  EXPECT_THROW(chi_square_quantile(0, 0.5), std::invalid_argument);
  EXPECT_THROW(chi_square_quantile(2, 1.0), std::invalid_argument);
}

// With 2 px noise, a camera 10 px off passes the chi-square test at 0.999 (its residual after
// the fit is under 4 sigma, the total under the 3-degree-of-freedom quantile): the 4 px gate
// drops it, the chi-square gate keeps it; a wrong blob 60 px away is dropped by both.
TEST(ChiSquareGate, KeepsANoisyCorrectCameraAndDropsAWrongBlob) {
  const CameraRig rig = domain::default_camera_rig();
  const Eigen::Vector3d p(1.2, 0.1, 0.3);
  TriangulationOptions pixels;
  TriangulationOptions chi;
  chi.gate = TriangulationGate::kChiSquare;
  chi.pixel_noise_px = 2.0;
  const Triangulator t_px(rig, pixels), t_chi(rig, chi);
  auto obs = observe(rig, p, {0, 1, 2});
  obs[1].pixel += Eigen::Vector2d(0.0, 10.0);
  const auto a = t_px.triangulate(obs);
  const auto b = t_chi.triangulate(obs);
  ASSERT_TRUE(a.ok());
  ASSERT_TRUE(b.ok());
  EXPECT_EQ(a.cameras_rejected, std::vector<std::size_t>{1});
  EXPECT_TRUE(b.cameras_rejected.empty());
  EXPECT_EQ(b.cameras_used.size(), 3u);
  EXPECT_GT(b.chi_square, 0);
  for (const auto& r : b.residuals) {
    EXPECT_DOUBLE_EQ(r.sigma_px, 2.0);
    EXPECT_NEAR(r.normalized, r.error_px * r.error_px / 4.0, 1e-12);
    EXPECT_GT(r.leverage, 0);
    EXPECT_LT(r.leverage, 2);
  }
  double lev = 0;
  for (const auto& r : b.residuals) lev += r.leverage;
  EXPECT_NEAR(lev, 3.0, 1e-6);  // the trace of the hat matrix: the point's 3 parameters
  obs[1].pixel += Eigen::Vector2d(0.0, 50.0);
  const auto c = t_chi.triangulate(obs);
  ASSERT_TRUE(c.ok());
  EXPECT_EQ(c.cameras_rejected, std::vector<std::size_t>{1});
  ASSERT_EQ(c.rejected_residuals.size(), 1u);
  EXPECT_GT(c.rejected_residuals[0].error_px, 50);
  EXPECT_LT((c.point - p).norm(), 1e-6);
  // Per-camera sigmas: camera 1 declared noisy enough keeps the 60 px blob (with the
  // refinement, whose weights keep the blob from pulling the point off the other cameras).
  TriangulationOptions chi_ml = chi;
  chi_ml.refine = true;
  const std::vector<double> sig = {2, 40, 2, 2, 2};
  const auto d = Triangulator(rig, chi_ml).triangulate(obs, sig);
  ASSERT_TRUE(d.ok());
  EXPECT_TRUE(d.cameras_rejected.empty());
  // Wrong number of sigmas, or a non-positive one: invalid input naming the problem.
  const std::vector<double> short_sig = {2, 2};
  EXPECT_EQ(t_chi.triangulate(obs, short_sig).status, TriangulationStatus::kInvalidInput);
  const std::vector<double> zero = {2, 0, 2, 2, 2};
  const auto z = t_chi.triangulate(obs, zero);
  EXPECT_EQ(z.status, TriangulationStatus::kInvalidInput);
  EXPECT_THAT(z.message, HasSubstr("cam1"));
  // Two cameras: the total test (1 degree of freedom) refuses a point nothing can repair.
  auto two = observe(rig, p, {0, 1});
  two[0].pixel += Eigen::Vector2d(0.0, 30.0);
  const auto e = t_chi.triangulate(two);
  EXPECT_EQ(e.status, TriangulationStatus::kReprojectionTooLarge);
  EXPECT_THAT(e.message, HasSubstr("chi-square"));
  TriangulationOptions bad = chi;
  bad.gate_confidence = 1.0;
  EXPECT_THROW(Triangulator(rig, bad), std::invalid_argument);
  bad = chi;
  bad.pixel_noise_px = 0;
  EXPECT_THROW(Triangulator(rig, bad), std::invalid_argument);
}

// The refinement minimises the weighted distorted-pixel error: never above the solve's, exact
// for noise-free pixels, and guarded where it cannot run.
TEST(Refinement, NeverRaisesTheWeightedErrorAndIsGuarded) {
  const CameraRig rig = domain::default_camera_rig();
  std::mt19937_64 rng(3);
  std::normal_distribution<double> n(0, 1.0);
  for (const auto method : {TriangulationMethod::kLinear, TriangulationMethod::kIterative}) {
    TriangulationOptions plain;
    plain.method = method;
    plain.max_reprojection_error_px = 0;
    TriangulationOptions refined = plain;
    refined.refine = true;
    const Triangulator a(rig, plain), b(rig, refined);
    const std::vector<double> sig = {0.5, 1.0, 2.0, 4.0, 1.0};
    int improved = 0;
    for (int i = 0; i < 200; ++i) {
      const Eigen::Vector3d p(0.2 + 0.012 * i, 0.3 * std::sin(i), 0.1 + 0.002 * i);
      auto obs = observe(rig, p, {0, 1, 2, 3});
      for (auto& o : obs) o.pixel += sig[o.camera] * Eigen::Vector2d(n(rng), n(rng));
      const auto ra = a.triangulate(obs, sig);
      const auto rb = b.triangulate(obs, sig);
      ASSERT_TRUE(ra.ok());
      ASSERT_TRUE(rb.ok());
      EXPECT_EQ(ra.refinement, RefinementOutcome::kOff);
      EXPECT_NE(rb.refinement, RefinementOutcome::kGuarded);
      EXPECT_LE(rb.chi_square, ra.chi_square * (1 + 1e-12)) << i;
      if (rb.refinement == RefinementOutcome::kRefined && rb.chi_square < ra.chi_square * 0.999) ++improved;
      ASSERT_TRUE(rb.point.allFinite());
    }
    EXPECT_GT(improved, 100);  // unequal noise: the weights matter
    // Noise-free: the refined point is the true one.
    const Eigen::Vector3d q(1.0, -0.2, 0.25);
    const auto exact = b.triangulate(observe(rig, q, {0, 2, 3}));
    ASSERT_TRUE(exact.ok());
    EXPECT_LT((exact.point - q).norm(), 1e-7);
  }
  // Guard: a start behind a camera, or two identical cameras (no depth), keeps the point.
  std::vector<const domain::CameraModel*> cams = {&rig.cameras[0], &rig.cameras[1]};
  const Eigen::Vector3d q(1.0, -0.2, 0.25);
  const std::vector<Eigen::Vector2d> px = {*rig.cameras[0].project(q), *rig.cameras[1].project(q)};
  const std::vector<double> sig = {1, 1};
  Eigen::Vector3d behind = rig.cameras[0].camera_center() + (rig.cameras[0].camera_center() - q);
  const Eigen::Vector3d before = behind;
  EXPECT_EQ(refine_point(cams, px, sig, behind, 10, 0.05), RefinementOutcome::kGuarded);
  EXPECT_EQ(behind, before);
  std::vector<const domain::CameraModel*> same = {&rig.cameras[0], &rig.cameras[0]};
  const std::vector<Eigen::Vector2d> px_same = {px[0], px[0]};
  Eigen::Vector3d start = q + Eigen::Vector3d(0.01, 0, 0);
  EXPECT_EQ(refine_point(same, px_same, sig, start, 10, 0.05), RefinementOutcome::kGuarded);
  Eigen::Vector3d nan_point(std::nan(""), 0, 0);
  EXPECT_EQ(refine_point(cams, px, sig, nan_point, 10, 0.05), RefinementOutcome::kGuarded);
  const std::vector<double> bad_sig = {1, std::nan("")};
  Eigen::Vector3d s2 = q;
  EXPECT_EQ(refine_point(cams, px, bad_sig, s2, 10, 0.05), RefinementOutcome::kGuarded);
  // From a displaced start it converges to the true point.
  Eigen::Vector3d from = q + Eigen::Vector3d(0.02, -0.01, 0.015);
  int it = 0;
  EXPECT_EQ(refine_point(cams, px, sig, from, 20, 0.05, &it), RefinementOutcome::kRefined);
  EXPECT_LT((from - q).norm(), 1e-7);
  EXPECT_GT(it, 0);
}

// The online estimate recovers unequal per-camera noises, including through the gate's drops,
// and starts from the prior.
TEST(PixelNoiseEstimator, RecoversPerCameraNoiseOnline) {
  const CameraRig rig = domain::default_camera_rig();
  TriangulationOptions opt;
  opt.gate = TriangulationGate::kChiSquare;
  opt.refine = true;
  const Triangulator tri(rig, opt);
  PixelNoiseEstimator est(rig.cameras.size(), 1.0);
  EXPECT_EQ(est.sigma(2), 1.0);
  const std::vector<double> truth = {0.3, 0.6, 1.2, 2.4};
  std::mt19937_64 rng(8);
  std::normal_distribution<double> n(0, 1.0);
  std::uniform_real_distribution<double> ux(0.2, 2.6), uy(-0.6, 0.6), uz(0.05, 0.5);
  for (int i = 0; i < 6000; ++i) {
    const Eigen::Vector3d p(ux(rng), uy(rng), uz(rng));
    auto obs = observe(rig, p, {0, 1, 2, 3});
    for (auto& o : obs) o.pixel += truth[o.camera] * Eigen::Vector2d(n(rng), n(rng));
    est.add(tri.triangulate(obs, est.sigmas()));
  }
  // Within 8 %, but the camera 4 to 8 times less noisy than the others (its residual is
  // mostly theirs) within 25 %.
  for (std::size_t c = 0; c < 4; ++c) {
    EXPECT_NEAR(est.sigma(c), truth[c], (c == 0 ? 0.25 : 0.08) * truth[c]) << c;
    EXPECT_GT(est.samples(c), 5000u) << c;
  }
  EXPECT_EQ(est.sigma(4), 1.0);  // never observed: the prior
  EXPECT_THROW(PixelNoiseEstimator(2, 0.0), std::invalid_argument);
  EXPECT_THROW(PixelNoiseEstimator(2, 1.0, 0), std::invalid_argument);
}

TEST(ResidualHistogram, CountAndQuantiles) {
  ResidualHistogram h;
  EXPECT_EQ(h.quantile(0.5), 0);
  for (int i = 1; i <= 1000; ++i) h.add(0.01 * i);  // 0.01 .. 10 px
  h.add(std::nan(""));                               // ignored
  h.add(500);                                        // into the last bin
  EXPECT_EQ(h.count(), 1001u);
  EXPECT_NEAR(h.quantile(0.5), 5.0, 0.02);
  EXPECT_NEAR(h.quantile(0.9), 9.0, 0.02);
  EXPECT_NEAR(h.quantile(1.0), 100.0, 0.011);
}

}  // namespace
}  // namespace topspin::vision
