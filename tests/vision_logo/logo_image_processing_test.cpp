// The image processing logo method (logo_image_processing.h) on rendered spin-camera crops with
// exact truth (RenderedLogoSet): the ball's circle, the vector angle error of both variants (the
// dissertation's Table 4.3, image processing: 5.06 deg), the segment fit near the limb, the
// visibility decision, the median reference, and bad crops.
//
// TOPSPIN_LOGO_EVAL_CROPS=n evaluates n crops instead of the default 200 and
// TOPSPIN_LOGO_EVAL_SEED=s renders another set than seed 11 (the one the defaults were tuned on);
// TOPSPIN_TEST_IMAGES=/dir writes a sheet of crops with the found (red) and true (green) centres.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "topspin/logo/logo_image_processing.h"
#include "topspin/logo/rendered_logo_set.h"

namespace topspin::logo {
namespace {

constexpr double kDeg = 180.0 / std::numbers::pi;

// TOPSPIN_LOGO_EVAL_SEED=s renders another set (the defaults were tuned on seed 11).
std::uint64_t eval_seed() {
  const char* env = std::getenv("TOPSPIN_LOGO_EVAL_SEED");
  return env ? std::strtoull(env, nullptr, 10) : 11;
}

int eval_crops(int fallback) {
  const char* env = std::getenv("TOPSPIN_LOGO_EVAL_CROPS");
  const int n = env ? std::atoi(env) : 0;
  return n > 0 ? n : fallback;
}

// Crops of balls at random places, orientations and spins; seed fixed.
const std::vector<LogoSample>& samples() {
  static const std::vector<LogoSample> s = [] {
    RenderedLogoSetOptions o;
    o.seed = eval_seed();
    RenderedLogoSet set(o);
    return set.random_samples(eval_crops(200));
  }();
  return s;
}

// The ball's true centre and radius in a crop (the virtual camera of BallCropper).
struct TrueCircle {
  Eigen::Vector2d center;
  double radius;
};
TrueCircle true_circle(const LogoSample& s, const domain::CameraModel& cam) {
  const Eigen::Vector3d d = s.crop.table_from_view.conjugate() * (s.truth.position - cam.camera_center());
  const double f = cam.intrinsics.fx, dist = d.norm(), rb = 0.02;
  const double c = (64 - 1) / 2.0;
  return {Eigen::Vector2d(c + f * d.x() / d.z(), c + f * d.y() / d.z()), f * rb / std::sqrt(dist * dist - rb * rb)};
}

struct Score {
  int truth_visible = 0, found_of_visible = 0, correct = 0, n = 0;
  std::vector<double> errors_deg;       // truth visible and found
  std::vector<double> limb_errors_deg;  // ... with the logo's centre more than 55 deg from the view axis
  std::vector<double> inner_errors_deg;
  double mean() const { return mean_of(errors_deg); }
  static double mean_of(const std::vector<double>& v) {
    double s = 0;
    for (double x : v) s += x;
    return v.empty() ? 0.0 : s / static_cast<double>(v.size());
  }
  double accuracy() const { return n ? static_cast<double>(correct) / n : 0.0; }
};

// Runs the method over the samples in order (the median reference fills on the way).
Score evaluate(const LogoImageProcessingOptions& o, std::vector<LogoResult>* results = nullptr) {
  LogoImageProcessing ip(domain::BallLogo{}, o);
  Score sc;
  for (const LogoSample& s : samples()) {
    BallSeed seed;
    seed.center_px = s.crop.crop_center_px;
    seed.radius_px = s.crop.crop_radius_px;
    const LogoResult r = ip.process(s.crop.image, seed, "sample " + std::to_string(s.frame));
    if (results) results->push_back(r);
    ++sc.n;
    const bool said_visible = r.status == LogoStatus::kVisible;
    sc.correct += said_visible == s.truth.visible;
    if (!s.truth.visible) continue;
    ++sc.truth_visible;
    if (!said_visible) continue;
    ++sc.found_of_visible;
    const double e = domain::vector_angle(r.logo_view, s.truth.logo_view) * kDeg;
    sc.errors_deg.push_back(e);
    const double from_axis = std::acos(std::clamp(-s.truth.logo_view.z(), -1.0, 1.0)) * kDeg;
    (from_axis > 55 ? sc.limb_errors_deg : sc.inner_errors_deg).push_back(e);
  }
  return sc;
}

void print(const char* name, const Score& s) {
  std::vector<double> e = s.errors_deg;
  std::sort(e.begin(), e.end());
  const double med = e.empty() ? 0 : e[e.size() / 2], p95 = e.empty() ? 0 : e[e.size() * 95 / 100];
  std::printf("%-22s crops %d  truth visible %d  found %d  vector angle mean %.2f deg, median %.2f, 95%% %.2f "
              "(inner %.2f, n %zu; near limb %.2f, n %zu)  visibility accuracy %.1f %%\n",
              name, s.n, s.truth_visible, s.found_of_visible, s.mean(), med, p95, Score::mean_of(s.inner_errors_deg),
              s.inner_errors_deg.size(), Score::mean_of(s.limb_errors_deg), s.limb_errors_deg.size(),
              100 * s.accuracy());
}

TEST(LogoImageProcessing, FitsTheBallCircleWithinAFractionOfAPixel) {
  const domain::CameraModel cam = *domain::default_camera_rig().find("overhead");
  const auto& all = samples();
  std::vector<double> dc, dr, dr_unseeded;
  for (std::size_t i = 0; i < std::min<std::size_t>(all.size(), 150); ++i) {
    const LogoSample& s = all[i];
    const TrueCircle t = true_circle(s, cam);
    BallSeed seed;
    seed.center_px = s.crop.crop_center_px;
    seed.radius_px = s.crop.crop_radius_px;
    const BallCircle c = fit_ball_circle(s.crop.image, seed, LogoImageProcessingOptions{});
    ASSERT_TRUE(c.found) << i << ": " << c.why_not;
    dc.push_back((c.center_px - t.center).norm());
    dr.push_back(c.radius_px - t.radius);
    const BallCircle u = fit_ball_circle(s.crop.image, BallSeed{}, LogoImageProcessingOptions{});
    ASSERT_TRUE(u.found) << i << ": " << u.why_not;
    dr_unseeded.push_back(u.radius_px - t.radius);
  }
  std::sort(dc.begin(), dc.end());
  const double mean_dr = Score::mean_of(dr);
  std::vector<double> abs_dr;
  for (double x : dr) abs_dr.push_back(std::abs(x - mean_dr));
  std::sort(abs_dr.begin(), abs_dr.end());
  std::printf("circle: centre error median %.3f px, 95%% %.3f px; radius bias %.3f px, |dev| 95%% %.3f px; unseeded "
              "radius bias %.3f px\n",
              dc[dc.size() / 2], dc[dc.size() * 95 / 100], mean_dr, abs_dr[abs_dr.size() * 95 / 100],
              Score::mean_of(dr_unseeded));
  EXPECT_LT(dc[dc.size() / 2], 0.25);
  EXPECT_LT(dc[dc.size() * 95 / 100], 0.6);
  EXPECT_LT(std::abs(mean_dr), 0.25);
  EXPECT_LT(abs_dr[abs_dr.size() * 95 / 100], 0.5);
  EXPECT_LT(std::abs(Score::mean_of(dr_unseeded) - mean_dr), 0.05);
}

TEST(LogoImageProcessing, VectorAngleErrorOfBothVariants) {
  LogoImageProcessingOptions with, without;
  without.segment_fit = false;
  std::vector<LogoResult> results;
  const Score a = evaluate(with, &results), b = evaluate(without);
  print("segment fit", a);
  print("no segment fit", b);
  if (const char* dir = std::getenv("TOPSPIN_TEST_IMAGES")) {
    // Crops with the logo region (red) and the true logo centre (green) drawn.
    cv::Mat sheet(64 * 6, 64 * 10, CV_8UC3, cv::Scalar(0, 0, 0));
    LogoImageProcessing ip(domain::BallLogo{}, with);
    for (int i = 0; i < 60 && i < static_cast<int>(samples().size()); ++i) {
      const LogoSample& s = samples()[static_cast<std::size_t>(i)];
      cv::Mat img = s.crop.image.clone();
      const LogoResult& r = results[static_cast<std::size_t>(i)];
      if (r.status == LogoStatus::kVisible) {
        const Eigen::Vector2d p = r.ball_center_px + r.ball_radius_px * r.logo_view.head<2>();
        cv::circle(img, cv::Point(cvRound(p.x()), cvRound(p.y())), 2, cv::Scalar(0, 0, 255), cv::FILLED);
      }
      if (s.truth.visible) {
        const Eigen::Vector2d p = r.ball_center_px + r.ball_radius_px * s.truth.logo_view.head<2>();
        cv::drawMarker(img, cv::Point(cvRound(p.x()), cvRound(p.y())), cv::Scalar(0, 255, 0), cv::MARKER_CROSS, 5);
      }
      img.copyTo(sheet(cv::Rect(64 * (i % 10), 64 * (i / 10), 64, 64)));
    }
    cv::resize(sheet, sheet, cv::Size(), 2, 2, cv::INTER_NEAREST);
    cv::imwrite(std::string(dir) + "/logo_ip.png", sheet);
  }
  ASSERT_GT(a.truth_visible, static_cast<int>(samples().size()) / 3);
  // Table 4.3: image processing with segment fit 5.06 deg (the measured figures: docs/spin.md).
  EXPECT_LT(a.mean(), 2.0);
  EXPECT_GT(a.found_of_visible, a.truth_visible * 9 / 10);
  EXPECT_GT(a.accuracy(), 0.95);
  EXPECT_GT(b.accuracy(), 0.95);
  // The segment fit is what makes logos near the limb usable (measured: about 4x smaller error
  // there); on logos wholly inside the two variants agree.
  EXPECT_LT(Score::mean_of(a.limb_errors_deg), 0.4 * Score::mean_of(b.limb_errors_deg));
  EXPECT_LT(std::abs(Score::mean_of(a.inner_errors_deg) - Score::mean_of(b.inner_errors_deg)), 0.3);
  EXPECT_GT(b.mean(), a.mean() + 1.5);
  EXPECT_LT(b.mean(), 6.0);
}


// A 64 x 64 crop drawn here: blue table, orange ball of radius r at c (Lambert shading from the
// camera's side), a plain dark logo disc (angular radius 0.35, no key stripe) centred at
// logo_view (view frame), 4 x 4 samples per pixel, seeded noise.
cv::Mat synthetic_crop(const Eigen::Vector3d& logo_view, std::uint32_t seed, double r = 22.0,
                       Eigen::Vector2d c = Eigen::Vector2d(31.5, 31.5)) {
  cv::Mat img(64, 64, CV_8UC3);
  const double cos_rho = std::cos(0.35);
  const Eigen::Vector3d l = logo_view.normalized();
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 64; ++x) {
      Eigen::Vector3d acc = Eigen::Vector3d::Zero();
      for (int sy = 0; sy < 4; ++sy)
        for (int sx = 0; sx < 4; ++sx) {
          const double u = (x - 0.375 + 0.25 * sx - c.x()) / r, v = (y - 0.375 + 0.25 * sy - c.y()) / r;
          const double s2 = u * u + v * v;
          if (s2 >= 1) {
            acc += Eigen::Vector3d(110, 60, 30);
            continue;
          }
          const Eigen::Vector3d p(u, v, -std::sqrt(1 - s2));
          const double shade = 0.55 + 0.45 * -p.z();
          acc += p.dot(l) > cos_rho ? Eigen::Vector3d(12, 10, 12) : shade * Eigen::Vector3d(40, 130, 245);
        }
      acc /= 16;
      for (int k = 0; k < 3; ++k) img.at<cv::Vec3b>(y, x)[k] = cv::saturate_cast<std::uint8_t>(acc[k]);
    }
  cv::Mat noise(64, 64, CV_8UC3);
  cv::theRNG().state = seed;
  cv::randn(noise, 0, 3);
  cv::Mat out;
  cv::add(img, noise, out, cv::noArray(), CV_8UC3);
  return out;
}

Eigen::Vector3d direction(double from_axis_deg, double azimuth_deg) {
  const double t = from_axis_deg / kDeg, a = azimuth_deg / kDeg;
  return Eigen::Vector3d(std::sin(t) * std::cos(a), std::sin(t) * std::sin(a), -std::cos(t));
}

TEST(LogoImageProcessing, SegmentFitRecoversLogosCutByTheLimb) {
  // Per angle from the view axis: mean error over 8 azimuths with and without the segment fit.
  for (const double theta : {30.0, 60.0, 72.0, 80.0}) {
    double with_sum = 0, without_sum = 0;
    for (int k = 0; k < 8; ++k) {
      const Eigen::Vector3d truth = direction(theta, 45.0 * k + 10);
      const cv::Mat crop = synthetic_crop(truth, 100 + k);
      LogoImageProcessingOptions o;
      LogoImageProcessing with(domain::BallLogo{}, o);
      o.segment_fit = false;
      LogoImageProcessing without(domain::BallLogo{}, o);
      const LogoResult a = with.process(crop), b = without.process(crop);
      ASSERT_EQ(a.status, LogoStatus::kVisible) << theta << " " << k << ": " << a.message;
      ASSERT_EQ(b.status, LogoStatus::kVisible) << theta << " " << k << ": " << b.message;
      EXPECT_NEAR(a.ball_radius_px, 22.0, 0.2);
      with_sum += domain::vector_angle(a.logo_view, truth) * kDeg;
      without_sum += domain::vector_angle(b.logo_view, truth) * kDeg;
      if (theta >= 72) EXPECT_TRUE(a.segment_corrected) << theta << " " << k;
      if (theta <= 30) EXPECT_FALSE(a.segment_corrected) << theta << " " << k;
    }
    const double with = with_sum / 8, without = without_sum / 8;
    std::printf("synthetic logo %.0f deg from the axis: error %.2f deg with segment fit, %.2f deg without\n", theta,
                with, without);
    EXPECT_LT(with, theta < 75 ? 1.5 : 3.0) << theta;
    if (theta < 50) EXPECT_LT(without, 1.0);
    if (theta > 70) EXPECT_GT(without, 2 * with + 2.0) << theta;
  }
}

TEST(LogoImageProcessing, SegmentGeometryOfTheCircle) {
  // Half a circle: alpha = pi / 2, centroid 4 / (3 pi) from the centre; the whole circle: 0.
  EXPECT_NEAR(segment_half_angle(0.5), std::numbers::pi / 2, 1e-9);
  EXPECT_NEAR(segment_centroid_distance(std::numbers::pi / 2), 4 / (3 * std::numbers::pi), 1e-12);
  EXPECT_DOUBLE_EQ(segment_half_angle(1.0), std::numbers::pi);
  EXPECT_DOUBLE_EQ(segment_centroid_distance(std::numbers::pi), 0.0);
  EXPECT_DOUBLE_EQ(segment_half_angle(0.0), 0.0);
  EXPECT_DOUBLE_EQ(segment_centroid_distance(0.0), 1.0);
  EXPECT_DOUBLE_EQ(segment_half_angle(std::nan("")), 0.0);
  for (const double f : {0.05, 0.2, 0.7, 0.95}) {
    const double a = segment_half_angle(f);
    EXPECT_NEAR((2 * a - std::sin(2 * a)) / (2 * std::numbers::pi), f, 1e-12);
  }
}

TEST(LogoImageProcessing, MedianReferenceIsTheExactMedianOfTheLastCrops) {
  LogoImageProcessingOptions o;
  o.reference_crops = 7;
  o.min_reference_crops = 3;
  LogoImageProcessing ip(domain::BallLogo{}, o);
  std::vector<cv::Mat> seen;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> az(0, 360), th(0, 70);
  for (int k = 0; k < 20; ++k) {
    const LogoResult r = ip.process(synthetic_crop(direction(th(rng), az(rng)), 200 + k, 20.0 + 0.2 * k));
    ASSERT_NE(r.status, LogoStatus::kNoBall) << r.message;
    EXPECT_EQ(r.used_reference, k >= 3) << k;
    if (k < 3) EXPECT_NE(r.message.find("colour threshold only"), std::string::npos) << r.message;
    seen.push_back(ip.last_normalised().clone());
    ASSERT_EQ(ip.reference_count(), std::min(k + 1, 7));
    if (k + 1 < 3) {
      EXPECT_TRUE(ip.reference().empty());
      continue;
    }
    const cv::Mat& ref = ip.reference();
    ASSERT_FALSE(ref.empty());
    const int n = ip.reference_count();
    int checked = 0;
    for (int y = 0; y < ref.rows; ++y)
      for (int x = 0; x < ref.cols; ++x) {
        const double c0 = (ref.cols - 1) / 2.0, r0 = o.reference_radius_px;
        if ((x - c0) * (x - c0) + (y - c0) * (y - c0) > r0 * r0) continue;
        std::vector<int> v;
        for (int j = 0; j < n; ++j) v.push_back(seen[seen.size() - 1 - static_cast<std::size_t>(j)].at<std::uint8_t>(y, x));
        std::sort(v.begin(), v.end());
        ASSERT_EQ(ref.at<std::uint8_t>(y, x), v[static_cast<std::size_t>(n / 2)]) << k << " at " << x << "," << y;
        ++checked;
      }
    EXPECT_GT(checked, 1500);
  }
}

TEST(LogoImageProcessing, ReferenceOfRenderedCropsIsLogoFree) {
  LogoImageProcessing ip(domain::BallLogo{}, LogoImageProcessingOptions{});
  for (std::size_t i = 0; i < 50 && i < samples().size(); ++i) ip.process(samples()[i].crop.image);
  ASSERT_EQ(ip.reference_count(), 50);
  const cv::Mat& ref = ip.reference();
  // Inside 0.9 of the radius no pixel of the median is as dark as ink: the logo is gone.
  std::vector<int> v;
  for (int y = 0; y < ref.rows; ++y)
    for (int x = 0; x < ref.cols; ++x) {
      const double c0 = (ref.cols - 1) / 2.0, r0 = 0.9 * ip.options().reference_radius_px;
      if ((x - c0) * (x - c0) + (y - c0) * (y - c0) <= r0 * r0) v.push_back(ref.at<std::uint8_t>(y, x));
    }
  std::sort(v.begin(), v.end());
  const int median = v[v.size() / 2];
  EXPECT_GT(median, 150);
  EXPECT_GT(v.front(), 0.75 * median) << "darkest reference pixel inside the ball";
}

TEST(LogoImageProcessing, BadCropsAndCropsWithoutABallNeverThrowOrGiveNaN) {
  LogoImageProcessing ip(domain::BallLogo{}, LogoImageProcessingOptions{});
  const LogoResult empty = ip.process(cv::Mat(), {}, "camera overhead, frame 3");
  EXPECT_EQ(empty.status, LogoStatus::kBadCrop);
  EXPECT_EQ(empty.crop_problem, CropProblem::kNoPixels);
  // The message is for people: it starts with the caller's name of the crop.
  EXPECT_EQ(empty.message.rfind("camera overhead, frame 3: ", 0), 0u) << empty.message;
  for (const int type : {CV_16UC3, CV_8UC4, CV_32FC1}) {
    const LogoResult r = ip.process(cv::Mat(64, 64, type, cv::Scalar(0)));
    EXPECT_EQ(r.status, LogoStatus::kBadCrop) << type;
    EXPECT_EQ(r.crop_problem, CropProblem::kPixelType) << r.message;
  }
  for (const cv::Size size : {cv::Size(64, 8), cv::Size(600, 600)}) {
    const LogoResult r = ip.process(cv::Mat(size, CV_8UC3, cv::Scalar(0)));
    EXPECT_EQ(r.status, LogoStatus::kBadCrop) << size;
    EXPECT_EQ(r.crop_problem, CropProblem::kWrongSize) << r.message;
  }
  // Table only, floor only, a white line: no ball, which is no crop problem.
  for (const cv::Scalar bg : {cv::Scalar(110, 60, 30), cv::Scalar(40, 40, 40), cv::Scalar(250, 250, 250)}) {
    const LogoResult r = ip.process(cv::Mat(64, 64, CV_8UC3, bg), {}, "plain");
    EXPECT_EQ(r.status, LogoStatus::kNoBall) << r.message;
    EXPECT_EQ(r.crop_problem, CropProblem::kNone) << r.message;
    EXPECT_EQ(r.message.rfind("plain: ", 0), 0u) << r.message;
  }
  // Random pixels and random seeds (NaN, infinite, outside the crop): any status, finite output.
  std::mt19937 rng(5);
  for (int k = 0; k < 200; ++k) {
    cv::Mat img(16 + static_cast<int>(rng() % 48), 16 + static_cast<int>(rng() % 48), k % 3 ? CV_8UC3 : CV_8UC1);
    cv::randu(img, 0, 256);
    if (k % 4 == 0) img = synthetic_crop(direction(rng() % 90, rng() % 360), k)(cv::Rect(0, 0, img.cols, img.rows)).clone();
    BallSeed seed;
    const double odd[] = {std::nan(""), 1e300, -5, 30, std::numeric_limits<double>::infinity()};
    seed.center_px = Eigen::Vector2d(odd[rng() % 5], odd[rng() % 5]);
    seed.radius_px = odd[rng() % 5];
    const LogoResult r = ip.process(img, seed);
    EXPECT_EQ(r.crop_problem != CropProblem::kNone, r.status == LogoStatus::kBadCrop) << r.message;
    EXPECT_TRUE(r.logo_view.allFinite());
    EXPECT_TRUE(std::isfinite(r.visibility) && r.visibility >= -1 && r.visibility <= 1);
    EXPECT_TRUE(r.ball_center_px.allFinite() && std::isfinite(r.ball_radius_px));
    if (r.status == LogoStatus::kVisible) EXPECT_NEAR(r.logo_view.norm(), 1.0, 1e-9);
    else EXPECT_EQ(r.logo_view, Eigen::Vector3d::Zero());
  }
}

TEST(LogoImageProcessing, OptionsAreValidated) {
  LogoImageProcessingOptions o;
  EXPECT_EQ(o.validate(), "");
  o.min_reference_crops = 60;
  EXPECT_NE(o.validate().find("min_reference_crops"), std::string::npos);
  EXPECT_THROW(LogoImageProcessing(domain::BallLogo{}, o), std::invalid_argument);
  domain::BallLogo bad;
  bad.angular_radius = 2.0;
  EXPECT_THROW(LogoImageProcessing(bad, LogoImageProcessingOptions{}), std::invalid_argument);
}

}  // namespace
}  // namespace topspin::logo
