// A ball flying through the spin camera's view: the image processing method follows its logo
// from crop to crop (the input of the spin fit, Appendix B II-E). With TOPSPIN_TEST_IMAGES=DIR
// the pass is written as a strip of crops with the found (green) and the true (red) logo centre:
// docs/images/spin/logo_track.png.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <numbers>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "topspin/logo/logo_image_processing.h"
#include "topspin/logo/rendered_logo_set.h"

namespace topspin::logo {
namespace {

TEST(LogoTrack, TheImageProcessingFollowsTheLogoThroughAPass) {
  RenderedLogoSetOptions o;
  o.seed = 5;
  RenderedLogoSet set(o);
  // A topspin ball with some sidespin crossing the band toward the net.
  const Eigen::Quaterniond q0(Eigen::AngleAxisd(0.9, Eigen::Vector3d(0.3, 1.0, 0.2).normalized()));
  const auto pass = set.pass(Eigen::Vector3d(1.74, 0.12, 0.30), Eigen::Vector3d(-5.2, -0.2, -0.6),
                             Eigen::Vector3d(0, -150, 25), q0, 32);
  ASSERT_GE(pass.size(), 20u);
  LogoImageProcessing method(o.logo);
  int visible = 0, found = 0, close = 0;
  constexpr int kScale = 2, kSide = 64 * kScale;
  cv::Mat strip(kSide, kSide * static_cast<int>(pass.size()), CV_8UC3, cv::Scalar(0, 0, 0));
  for (std::size_t i = 0; i < pass.size(); ++i) {
    const LogoSample& s = pass[i];
    BallSeed seed;
    seed.center_px = s.crop.crop_center_px;
    seed.radius_px = s.crop.crop_radius_px;
    const LogoResult r = method.process(s.crop.image, seed, "pass");
    visible += s.truth.visible;
    cv::Mat big;
    cv::resize(s.crop.image, big, cv::Size(kSide, kSide), 0, 0, cv::INTER_NEAREST);
    auto mark = [&](const Eigen::Vector3d& v, const cv::Scalar& colour) {
      const cv::Point p(static_cast<int>(kScale * (r.ball_center_px.x() + v.x() * r.ball_radius_px)),
                        static_cast<int>(kScale * (r.ball_center_px.y() + v.y() * r.ball_radius_px)));
      cv::circle(big, p, 3, colour, cv::FILLED);
    };
    if (s.truth.visible) mark(s.truth.logo_view, cv::Scalar(0, 0, 255));
    if (r.status == LogoStatus::kVisible) {
      mark(r.logo_view, cv::Scalar(0, 255, 0));
      if (s.truth.visible) {
        ++found;
        if (domain::vector_angle(r.logo_view, s.truth.logo_view) < 5.0 * std::numbers::pi / 180) ++close;
      }
    }
    big.copyTo(strip(cv::Rect(kSide * static_cast<int>(i), 0, kSide, kSide)));
  }
  ASSERT_GE(visible, 8) << "the pass must show the logo for this test";
  EXPECT_GE(found, visible * 8 / 10);
  EXPECT_GE(close, found * 8 / 10);
  if (const char* dir = std::getenv("TOPSPIN_TEST_IMAGES")) cv::imwrite(std::string(dir) + "/logo_track.png", strip);
}

}  // namespace
}  // namespace topspin::logo
