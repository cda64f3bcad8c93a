// `topspin calibrate` on real photographs: OpenCV's stereo sample pairs (Debian opencv-doc,
// examples/data/left01..14.jpg and right01..14.jpg, a 9x6 chessboard; there is no pair 10).
// OpenCV's own stereo_calib sample finds 13 pairs there and reports RMS 0.63 px and an average
// epipolar error of 0.45 px; the command (intrinsics, stereo initialisation, bundle adjustment)
// must find the same 13 pairs and do at least as well on both numbers. scripts/setup.sh installs
// opencv-doc; without it the test is skipped with a message.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "topspin/domain/camera_model.h"
#include "topspin/vision/calibration.h"
#include "topspin/vision/calibration_command.h"
#include "topspin/vision/calibration_target.h"

namespace topspin::vision {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

const fs::path kData = "/usr/share/doc/opencv-doc/examples/data";

bool have_data() { return fs::exists(kData / "left01.jpg") && fs::exists(kData / "right14.jpg"); }

TEST(CalibrateRealPhotographs, OpenCvStereoPairsReachTheSampleAccuracy) {
  if (!have_data()) {
    GTEST_SKIP() << kData.string() << "/left01.jpg is missing: install Debian's opencv-doc (scripts/setup.sh does)";
  }
  const fs::path dir = fs::path(TOPSPIN_BINARY_DIR) / "tests" / ("vgeom_calib_real_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const std::string rig_path = (dir / "stereo.yaml").string();
  std::ostringstream out, err;
  const int rc = run_calibrate_command({"--images", kData.string(), "--cameras", "left,right", "--board",
                                        "chessboard:9x6:0.025", "--output", rig_path},
                                       out, err);
  ASSERT_EQ(rc, 0) << out.str() << err.str();
  std::printf("%s", out.str().c_str());  // the report, for the log
  // left.jpg / right.jpg (another sample) carry no view name after the camera id.
  EXPECT_THAT(err.str(), HasSubstr("skip: camera left, image left.jpg: no view name"));
  EXPECT_THAT(err.str(), ::testing::Not(HasSubstr("chessboard not found"))) << err.str();
  EXPECT_THAT(err.str(), ::testing::Not(HasSubstr("blurred"))) << err.str();

  // The written rig and its report block.
  const domain::CameraRig rig = domain::load_camera_rig(rig_path);
  ASSERT_EQ(rig.cameras.size(), 2u);
  EXPECT_EQ(rig.cameras[0].id, "left");
  EXPECT_EQ(rig.cameras[1].id, "right");
  EXPECT_EQ(rig.cameras[0].width, 640);
  EXPECT_EQ(rig.cameras[0].height, 480);
  std::ifstream in(rig_path);
  std::stringstream text;
  text << in.rdbuf();
  const auto number_after = [&](const std::string& key) {
    const std::string t = text.str();
    const auto p = t.find("\n  " + key + ": ");
    EXPECT_NE(p, std::string::npos) << key;
    return p == std::string::npos ? -1.0 : std::stod(t.substr(p + key.size() + 5));
  };
  EXPECT_EQ(number_after("shared_views"), 13.0);  // the 13 pairs of the sample
  const double rms = number_after("rms_reprojection_px");
  const double epi = number_after("epipolar_error_px");
  EXPECT_GT(rms, 0.05);
  EXPECT_LE(rms, 0.63);
  EXPECT_GT(epi, 0.01);
  EXPECT_LE(epi, 0.45);

  // A plausible stereo rig: the sample's cameras sit side by side, a few square lengths apart,
  // with parallel axes; the focal lengths agree.
  const auto& l = rig.cameras[0];
  const auto& r = rig.cameras[1];
  const Eigen::Vector3d baseline = r.table_from_camera.translation() - l.table_from_camera.translation();
  EXPECT_GT(std::abs(baseline.x()), 2 * std::abs(baseline.y()));
  EXPECT_GT(std::abs(baseline.x()), 2 * std::abs(baseline.z()));
  const Eigen::AngleAxisd rel(l.table_from_camera.linear().transpose() * r.table_from_camera.linear());
  EXPECT_LT(rel.angle(), 0.1);
  EXPECT_NEAR(l.intrinsics.fx / r.intrinsics.fx, 1.0, 0.05);
  EXPECT_NEAR(l.intrinsics.fx / l.intrinsics.fy, 1.0, 0.02);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace topspin::vision
