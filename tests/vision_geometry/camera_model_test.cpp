// Tests of the camera model (topspin/domain/camera_model.h): projection, undistortion, rays,
// projection matrix, the default rig, and the calibration YAML reader/writer with its errors.
#include "topspin/domain/camera_model.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <random>

namespace topspin::domain {
namespace {

using ::testing::HasSubstr;

CameraModel test_camera() {
  CameraModel cam;
  cam.id = "camX";
  cam.width = 1280;
  cam.height = 1024;
  cam.intrinsics = {1200, 1190, 645.2, 508.7, {-0.12, 0.09, 0.0004, -0.0003, 0.01}};
  cam.table_from_camera = look_at(Eigen::Vector3d(-1.5, 2.0, 2.0), Eigen::Vector3d(1.37, 0, 0));
  return cam;
}

TEST(CameraModel, ProjectMatchesHandComputedPinhole) {
  CameraModel cam;
  cam.id = "c";
  cam.width = 640;
  cam.height = 480;
  cam.intrinsics = {500, 400, 320, 240, {}};
  // Camera at (0,0,1) looking straight down: camera z = table -z, x = table x, y = table -y.
  cam.table_from_camera.linear() << 1, 0, 0, 0, -1, 0, 0, 0, -1;
  cam.table_from_camera.translation() = Eigen::Vector3d(0, 0, 1);
  const auto px = cam.project(Eigen::Vector3d(0.1, 0.2, 0.0));
  ASSERT_TRUE(px.has_value());
  EXPECT_NEAR(px->x(), 320 + 500 * 0.1, 1e-12);
  EXPECT_NEAR(px->y(), 240 - 400 * 0.2, 1e-12);
  EXPECT_FALSE(cam.project(Eigen::Vector3d(0, 0, 1.5)).has_value());  // behind
  EXPECT_FALSE(cam.project(Eigen::Vector3d(0, 0, 1.0)).has_value());  // at the centre
}

TEST(CameraModel, DistortionMatchesOpenCvFormula) {
  const CameraModel cam = test_camera();
  const Eigen::Vector2d n(0.31, -0.22);
  const auto& k = cam.intrinsics;
  const double r2 = n.squaredNorm();
  const double rad = 1 + k.k1() * r2 + k.k2() * r2 * r2 + k.k3() * r2 * r2 * r2;
  const double xd = n.x() * rad + 2 * k.p1() * n.x() * n.y() + k.p2() * (r2 + 2 * n.x() * n.x());
  const double yd = n.y() * rad + k.p1() * (r2 + 2 * n.y() * n.y()) + 2 * k.p2() * n.x() * n.y();
  const Eigen::Vector2d px = cam.distort_normalized(n);
  EXPECT_NEAR(px.x(), k.fx * xd + k.cx, 1e-10);
  EXPECT_NEAR(px.y(), k.fy * yd + k.cy, 1e-10);
}

TEST(CameraModel, UndistortInvertsDistortionOverTheImage) {
  const CameraModel cam = test_camera();
  double worst = 0;
  for (int v = 0; v < cam.height; v += 32) {
    for (int u = 0; u < cam.width; u += 32) {
      const Eigen::Vector2d px(u, v);
      const Eigen::Vector2d n = cam.undistort_to_normalized(px);
      worst = std::max(worst, (cam.distort_normalized(n) - px).norm());
    }
  }
  EXPECT_LT(worst, 1e-8);
}

TEST(CameraModel, RayThroughProjectionHitsThePoint) {
  const CameraModel cam = test_camera();
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> ux(0, 2.74), uy(-0.76, 0.76), uz(0, 0.6);
  int checked = 0;
  for (int i = 0; i < 200; ++i) {
    const Eigen::Vector3d p(ux(rng), uy(rng), uz(rng));
    const auto px = cam.project(p);
    ASSERT_TRUE(px.has_value());
    const Eigen::Vector3d ray = cam.ray_in_table(*px);
    EXPECT_NEAR(ray.norm(), 1.0, 1e-12);
    const Eigen::Vector3d to_p = p - cam.camera_center();
    // Distance of p from the ray.
    EXPECT_LT((to_p - ray * ray.dot(to_p)).norm(), 1e-8);
    EXPECT_GT(ray.dot(to_p), 0);
    ++checked;
  }
  EXPECT_EQ(checked, 200);
}

TEST(CameraModel, ProjectionMatrixGivesUndistortedPixels) {
  const CameraModel cam = test_camera();
  const Eigen::Matrix<double, 3, 4> p = cam.projection_matrix();
  const Eigen::Vector3d x(0.0, -0.76, 0.0);  // a table corner, far off the optical axis
  const Eigen::Vector3d h = p * x.homogeneous();
  const Eigen::Vector2d ideal = h.hnormalized();
  const auto distorted = cam.project(x);
  ASSERT_TRUE(distorted.has_value());
  EXPECT_LT((cam.undistort_pixel(*distorted) - ideal).norm(), 1e-8);
  EXPECT_GT((*distorted - ideal).norm(), 1.0);  // distortion is not negligible here
  EXPECT_TRUE(cam.camera_matrix().isApprox(p.leftCols<3>() * cam.camera_from_table().linear().transpose(), 1e-12));
}

TEST(CameraModel, FoldBackBeyondMonotonicFieldIsRejected) {
  CameraModel cam = test_camera();
  cam.intrinsics.distortion = {-0.3, 0, 0, 0, 0};  // slope 1 - 0.9 r^2 vanishes at r = 1.054
  cam.table_from_camera = Eigen::Isometry3d::Identity();
  EXPECT_TRUE(cam.project(Eigen::Vector3d(1.0, 0, 1)).has_value());   // r = 1.0
  EXPECT_FALSE(cam.project(Eigen::Vector3d(1.1, 0, 1)).has_value());  // r = 1.1
  EXPECT_FALSE(cam.project(Eigen::Vector3d(5, 0, 1)).has_value());    // would fold back
}

TEST(CameraModel, LookAtIsRightHandedWithHorizontalImageX) {
  const Eigen::Isometry3d pose = look_at(Eigen::Vector3d(0, 0, 2), Eigen::Vector3d(3, 1, 0));
  const Eigen::Matrix3d r = pose.linear();
  EXPECT_NEAR(r.determinant(), 1.0, 1e-12);
  EXPECT_NEAR(r.col(0).z(), 0.0, 1e-12);  // image x horizontal
  EXPECT_LT(r.col(1).z(), 0.0);           // image y points down
  EXPECT_TRUE(r.col(2).isApprox(Eigen::Vector3d(3, 1, -2).normalized(), 1e-12));
  EXPECT_THROW(look_at(Eigen::Vector3d(0, 0, 2), Eigen::Vector3d(0, 0, 0)), std::invalid_argument);
  EXPECT_THROW(look_at(Eigen::Vector3d(1, 1, 1), Eigen::Vector3d(1, 1, 1)), std::invalid_argument);
}

TEST(DefaultRig, FourCornerCamerasSeeTheWholeFlightVolumeAndOverheadSeesTheTable) {
  const CameraRig rig = default_camera_rig();
  ASSERT_EQ(rig.cameras.size(), 5u);
  for (const auto& cam : rig.cameras) EXPECT_EQ(cam.validate(), "") << cam.id;
  for (const char* id : {"cam0", "cam1", "cam2", "cam3"}) {
    const CameraModel* cam = rig.find(id);
    ASSERT_NE(cam, nullptr) << id;
    EXPECT_EQ(cam->width, 1280);
    EXPECT_EQ(cam->height, 1024);
    EXPECT_DOUBLE_EQ(cam->fps, 150);
    const double height_above_floor = cam->camera_center().z() + 0.76;
    EXPECT_GE(height_above_floor, 2.5);
    EXPECT_LE(height_above_floor, 3.0);
    // Table corners and a flight volume up to 0.6 m above the table, 0.3 m beyond each end.
    for (double x : {-0.3, 0.0, 1.37, 2.74, 3.04}) {
      for (double y : {-0.7625, 0.0, 0.7625}) {
        for (double z : {0.0, 0.3, 0.6}) {
          const auto px = cam->project(Eigen::Vector3d(x, y, z));
          ASSERT_TRUE(px.has_value()) << id;
          EXPECT_TRUE(cam->in_image(*px, 5)) << id << " misses (" << x << "," << y << "," << z
                                             << ") at " << px->transpose();
        }
      }
    }
  }
  const CameraModel* top = rig.find("overhead");
  ASSERT_NE(top, nullptr);
  EXPECT_EQ(top->width, 1920);
  EXPECT_EQ(top->height, 400);
  EXPECT_DOUBLE_EQ(top->fps, 380);
  // The spin camera: the table's whole width, a band along x from the net toward the opponent.
  for (double y : {-0.76, 0.0, 0.76}) {
    for (double x : {1.38, 1.55, 1.68}) {
      const auto px = top->project(Eigen::Vector3d(x, y, 0.3));
      ASSERT_TRUE(px.has_value());
      EXPECT_TRUE(top->in_image(*px)) << x << ", " << y;
    }
  }
  for (double x : {1.30, 1.78}) {
    const auto px = top->project(Eigen::Vector3d(x, 0.0, 0.3));
    ASSERT_TRUE(px.has_value());
    EXPECT_FALSE(top->in_image(*px)) << x;
  }
  EXPECT_EQ(rig.find("nope"), nullptr);
}

TEST(RigYaml, RoundTripsExactly) {
  const CameraRig rig = default_camera_rig();
  const std::string text = camera_rig_to_yaml(rig);
  const CameraRig back = parse_camera_rig(text, "memory");
  ASSERT_EQ(back.cameras.size(), rig.cameras.size());
  for (std::size_t i = 0; i < rig.cameras.size(); ++i) {
    const auto& a = rig.cameras[i];
    const auto& b = back.cameras[i];
    EXPECT_EQ(a.id, b.id);
    EXPECT_EQ(a.description, b.description);
    EXPECT_EQ(a.width, b.width);
    EXPECT_EQ(a.height, b.height);
    EXPECT_EQ(a.fps, b.fps);
    EXPECT_EQ(a.exposure_s, b.exposure_s);
    EXPECT_EQ(a.intrinsics.fx, b.intrinsics.fx);
    EXPECT_EQ(a.intrinsics.cy, b.intrinsics.cy);
    EXPECT_EQ(a.intrinsics.distortion, b.intrinsics.distortion);
    EXPECT_TRUE(a.table_from_camera.matrix() == b.table_from_camera.matrix()) << a.id;
  }
  // And through a file.
  const auto path = std::filesystem::path(TOPSPIN_BINARY_DIR) / "tests" / "vgeom_rig_roundtrip.yaml";
  save_camera_rig(rig, path.string());
  const CameraRig from_file = load_camera_rig(path.string());
  EXPECT_EQ(camera_rig_to_yaml(from_file), text);
}

std::string valid_yaml() { return camera_rig_to_yaml(default_camera_rig()); }

// Replaces the first occurrence of `from` in the default rig's YAML by `to`.
std::string edit(const std::string& from, const std::string& to) {
  std::string s = valid_yaml();
  const auto pos = s.find(from);
  EXPECT_NE(pos, std::string::npos) << from;
  if (pos != std::string::npos) s.replace(pos, from.size(), to);
  return s;
}

int line_of(const std::string& text, const std::string& needle) {
  const auto pos = text.find(needle);
  return 1 + static_cast<int>(std::count(text.begin(), text.begin() + static_cast<long>(pos), '\n'));
}

std::string error_of(const std::string& text) {
  try {
    parse_camera_rig(text, "rig.yaml");
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "no error";
}

TEST(RigYaml, SingularCameraMatrixNamesFileLineAndField) {
  const std::string text = edit("fx: 1250", "fx: 0");
  const std::string err = error_of(text);
  EXPECT_THAT(err, HasSubstr("rig.yaml:" + std::to_string(line_of(text, "fx: 0")) + ":"));
  EXPECT_THAT(err, HasSubstr("cameras[0].intrinsics.fx"));
  EXPECT_THAT(err, HasSubstr("singular"));
}

TEST(RigYaml, MissingFieldNamesParentLineAndField) {
  std::string text = edit("      cy: ", "      cz: ");
  EXPECT_THAT(error_of(text), HasSubstr("cameras[0].intrinsics.cz': unknown field"));
  // Remove the cy line entirely.
  text = valid_yaml();
  const auto pos = text.find("      cy: ");
  text.erase(pos, text.find('\n', pos) - pos + 1);
  const std::string err = error_of(text);
  EXPECT_THAT(err, HasSubstr("cameras[0].intrinsics.cy': missing"));
  EXPECT_THAT(err, HasSubstr("rig.yaml:" + std::to_string(line_of(text, "      fx: ")) + ":"));
}

TEST(RigYaml, BadSizesAndValuesAreClearErrors) {
  EXPECT_THAT(error_of(edit("image_size: [1280, 1024]", "image_size: [1280]")),
              HasSubstr("cameras[0].image_size': expected [width, height]"));
  EXPECT_THAT(error_of(edit("image_size: [1280, 1024]", "image_size: [-5, 1024]")),
              HasSubstr("within 1..65535"));
  EXPECT_THAT(error_of(edit("image_size: [1280, 1024]", "image_size: [12.5, 1024]")),
              HasSubstr("image_size[0]': expected an integer"));
  EXPECT_THAT(error_of(edit("fps: 150", "fps: .nan")), HasSubstr("fps': must be finite"));
  EXPECT_THAT(error_of(edit("fps: 150", "fps: fast")), HasSubstr("expected a number, got 'fast'"));
  EXPECT_THAT(error_of(edit("exposure_s: 0.002", "exposure_s: 0.5")), HasSubstr("frame period"));
  EXPECT_THAT(error_of(edit("distortion: [", "distortion: [1, ")), HasSubstr("expected 4 to 5 numbers, got 6"));
  EXPECT_THAT(error_of(edit("cx: ", "cx: 5000 #")), HasSubstr("principal point outside"));
  EXPECT_THAT(error_of(edit("id: \"cam1\"", "id: \"cam0\"")), HasSubstr("duplicate camera id 'cam0'"));
  EXPECT_THAT(error_of(edit("id: \"cam1\"", "id: \"cam 1\"")), HasSubstr("may only contain"));
  EXPECT_THAT(error_of(edit("        - [", "        - [2, ")), HasSubstr("rotation[0]': expected 3 numbers"));
  EXPECT_THAT(error_of(edit("        - [", "        - [2, 0, 0] #")), HasSubstr("must be a rotation matrix"));
  EXPECT_THAT(error_of(edit("version: 1", "version: 2")), HasSubstr("unsupported version"));
  EXPECT_THAT(error_of(edit("format: topspin-camera-rig", "format: other")), HasSubstr("expected 'topspin-camera-rig'"));
  EXPECT_THAT(error_of("format: topspin-camera-rig\nversion: 1\ncameras: []\n"), HasSubstr("non-empty list"));
  EXPECT_THAT(error_of(""), HasSubstr("empty calibration file"));
  EXPECT_THAT(error_of("cameras: [\n  {id: a,\n"), HasSubstr("YAML syntax error"));
  EXPECT_THAT(error_of(std::string(100, '[') + std::string(100, ']')), HasSubstr("nesting too deep"));
  EXPECT_THAT(error_of("- 1\n- 2\n"), HasSubstr("expected a mapping"));
}

TEST(RigYaml, FileErrorsNameThePath) {
  try {
    load_camera_rig("/nonexistent/dir/rig.yaml");
    FAIL() << "no throw";
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(e.what(), HasSubstr("/nonexistent/dir/rig.yaml: cannot open"));
  }
  CameraRig bad = default_camera_rig();
  bad.cameras[2].intrinsics.fy = -1;
  EXPECT_THROW(save_camera_rig(bad, (std::filesystem::path(TOPSPIN_BINARY_DIR) / "tests" / "x.yaml").string()),
               std::runtime_error);
  EXPECT_THROW(save_camera_rig(default_camera_rig(), "/nonexistent/dir/rig.yaml"), std::runtime_error);
}

}  // namespace
}  // namespace topspin::domain
