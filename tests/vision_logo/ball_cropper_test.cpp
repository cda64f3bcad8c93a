// The ball cropper on rendered spin-camera frames: every ball in view is found and cut out
// centred, the crop's view frame looks along the ray to the ball, and bad frames are refused
// with a message that names the camera and frame.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <numbers>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "topspin/logo/ball_cropper.h"
#include "topspin/logo/rendered_logo_set.h"

namespace topspin::logo {
namespace {

RenderedLogoSet& shared_set() {
  static RenderedLogoSet set([] {
    RenderedLogoSetOptions o;
    o.seed = 3;
    return o;
  }());
  return set;
}

TEST(BallCropper, FindsEveryRenderedBallAndCentresIt) {
  auto& set = shared_set();
  const auto samples = set.random_samples(60);
  ASSERT_GE(samples.size(), 57u) << "the cropper lost balls that were in view";
  int visible = 0;
  for (const LogoSample& s : samples) {
    ASSERT_EQ(s.crop.image.rows, 64);
    ASSERT_EQ(s.crop.image.cols, 64);
    // The crop's optical axis is the ray through the blob centroid: within a few pixels of the
    // true centre's ray (the centroid of a ball with a dark logo is off by up to a few px).
    const Eigen::Vector3d to_ball = (s.truth.position - set.camera().camera_center()).normalized();
    const Eigen::Vector3d axis = s.crop.table_from_view * Eigen::Vector3d::UnitZ();
    const double off_px = std::tan(domain::vector_angle(axis, to_ball)) * set.camera().intrinsics.fx;
    EXPECT_LT(off_px, 4.0);
    EXPECT_NEAR(s.crop.crop_radius_px, 22.5, 4.0);
    visible += s.truth.visible;
  }
  // Half of the random orientations show the logo's centre.
  EXPECT_GT(visible, 15);
  EXPECT_LT(visible, 45);
  if (const char* dir = std::getenv("TOPSPIN_TEST_IMAGES")) {
    cv::Mat sheet(64 * 4, 64 * 8, CV_8UC3, cv::Scalar(0, 0, 0));
    for (int i = 0; i < 32 && i < static_cast<int>(samples.size()); ++i)
      samples[static_cast<std::size_t>(i)].crop.image.copyTo(sheet(cv::Rect(64 * (i % 8), 64 * (i / 8), 64, 64)));
    cv::imwrite(std::string(dir) + "/logo_crops.png", sheet);
  }
}

TEST(BallCropper, RefusesFramesOfAnotherSizeOrType) {
  BallCropper cropper(shared_set().camera());
  const CropResult a = cropper.process(cv::Mat(10, 10, CV_8UC3, cv::Scalar(0)), 7);
  EXPECT_EQ(a.status, CropStatus::kBadFrame);
  EXPECT_NE(a.message.find("overhead frame 7"), std::string::npos) << a.message;
  EXPECT_NE(a.message.find("1920x400"), std::string::npos) << a.message;
  EXPECT_EQ(a.message, "overhead frame 7: " + a.problem);  // the problem alone, for a node's own naming
  const CropResult b = cropper.process(cv::Mat(400, 1920, CV_8UC1, cv::Scalar(0)), 8);
  EXPECT_EQ(b.status, CropStatus::kBadFrame);
  EXPECT_EQ(cropper.process(cv::Mat(), 9).status, CropStatus::kBadFrame);
  EXPECT_FALSE(cropper.has_background());
}

}  // namespace
}  // namespace topspin::logo
