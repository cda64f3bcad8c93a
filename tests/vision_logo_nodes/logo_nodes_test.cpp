// vision/BallCropper and vision/LogoDetector in graph runs: rendered overhead-camera frames of a
// ball with its logo crossing the view are cut into crops stamped like their frames, with the
// view frame from the calibration; the logo detector finds the logo where the truth says it is;
// bad frames and bad crops are counted and answered with messages that name camera and frame.
#include <cmath>
#include <numbers>

#include "logo_nodes_test_util.h"
#include "topspin/domain/ball_logo.h"
#include "topspin/logo/rendered_logo_set.h"
#include "topspin/vision/render/camera_renderer.h"
#include "topspin/vision/render/lab_scene.h"
#include "topspin/vision/render/scene_objects.h"

namespace topspin::logo::test {
namespace {

namespace vr = topspin::vision::render;

struct Pass {
  std::vector<std::pair<Time, msg::CameraFrame>> frames;
  std::vector<Eigen::Quaterniond> table_from_ball;  // per frame
  std::vector<bool> inside;                         // the ball is wholly inside the image
  domain::CameraModel camera;
};

msg::CameraFrame frame_message(const cv::Mat& img, std::int64_t k, const domain::CameraModel& cam) {
  msg::CameraFrame f;
  f.camera_id = cam.id;
  f.sequence = k;
  f.width = img.cols;
  f.height = img.rows;
  f.step = static_cast<int>(img.cols * img.elemSize());
  f.encoding = "bgr8";
  f.exposure = Duration::seconds(cam.exposure_s);
  f.data = bytes_of(img);
  return f;
}

// The overhead camera: the empty lab, then a ball with topspin crossing the view, 0.3 m above
// the table (seeded noise).
const Pass& rendered_pass() {
  static const Pass p = [] {
    Pass out;
    out.camera = *domain::default_camera_rig().find("overhead");
    vr::LabOptions lo;
    lo.robot_pedestal = false;
    lo.player_body = false;
    const vr::LabScene lab(lo);
    vr::RenderOptions ro;
    ro.noise.seed = 4;
    vr::CameraRenderer renderer(lab, out.camera, ro);
    const double dt = 1 / out.camera.fps;
    for (int k = 0; k < 14; ++k) {
      const double t0 = k * dt, mid = t0 + out.camera.exposure_s / 2;
      vr::SceneObjects objects;
      const Eigen::Quaterniond q = domain::rotate_by_spin(
          Eigen::Quaterniond(Eigen::AngleAxisd(2.2, Eigen::Vector3d::UnitX())), Eigen::Vector3d(0, -120, 0), mid);
      if (k > 0) {
        vr::BallObject ball;
        ball.velocity = Eigen::Vector3d(-6.0, 0.3, 0.0);
        ball.position = Eigen::Vector3d(1.52, -0.05, 0.3) + ball.velocity * (mid - dt);
        ball.time_s = mid;
        ball.logo = domain::BallLogo{};
        ball.angular_velocity = Eigen::Vector3d(0, -120, 0);
        ball.orientation = q;
        objects.ball = ball;
      }
      bool inside = false;
      if (objects.ball) {
        const auto px = out.camera.project(objects.ball->position);
        const double d = (objects.ball->position - out.camera.camera_center()).norm();
        const double r = out.camera.intrinsics.fx * objects.ball->radius / d + 2;
        inside = px && px->x() > r && px->y() > r && px->x() < out.camera.width - r && px->y() < out.camera.height - r;
      }
      out.inside.push_back(inside);
      vr::DynamicScene dynamic(lab, objects);
      const cv::Mat img = renderer.render(dynamic, k, t0).image;
      out.frames.emplace_back(Time::from_seconds(mid), frame_message(img, k, out.camera));
      out.table_from_ball.push_back(q);
    }
    return out;
  }();
  return p;
}

const std::string kPipeline = R"(
settings: {clock: virtual, log_level: error}
nodes:
  src: {type: test/FrameSource}
  crop: {type: vision/BallCropper, params: {camera: overhead}}
  logo: {type: vision/LogoDetector, params: {min_reference_crops: 50}}
  crops: {type: test/Probe}
  obs: {type: test/Probe}
  times: {type: test/Probe}
edges:
  - {from: src.out, to: crop.frames}
  - {from: crop.crops, to: crops.in}
  - {from: crop.crops, to: logo.crops}
  - {from: logo.logo, to: obs.in}
  - {from: crop.timing, to: times.in}
  - {from: logo.timing, to: times.in}
)";

TEST(LogoNodes, CropperAndLogoDetectorOnRenderedFrames) {
  const Pass& pass = rendered_pass();
  queued<msg::CameraFrame>() = pass.frames;
  const RunResult r = bench().run_text(kPipeline);
  ASSERT_TRUE(r.ok) << r.error;
  const auto crops = from("crops", "crop.crops");
  const auto obs = from("obs", "logo.logo");
  // Frame 0 starts the background; the ball is in view in the others (it leaves near the end).
  ASSERT_GE(crops.size(), 10u);
  EXPECT_EQ(r.summary["crop"]["frames"], 14);
  EXPECT_EQ(r.summary["crop"]["crops"].get<int>(), static_cast<int>(crops.size()));
  EXPECT_EQ(r.summary["crop"]["bad_frames"], 0);
  ASSERT_EQ(obs.size(), crops.size());
  int visible = 0, whole = 0;
  for (std::size_t i = 0; i < crops.size(); ++i) {
    const auto& c = crops[i]->as<msg::BallCrop>();
    ASSERT_GE(c.frame_sequence, 1);
    ASSERT_LT(c.frame_sequence, 14);
    const auto k = static_cast<std::size_t>(c.frame_sequence);
    EXPECT_EQ(crops[i]->stamp, pass.frames[k].first) << "a crop carries its frame's stamp";
    const auto& o = obs[i]->as<msg::LogoObservation>();
    EXPECT_EQ(obs[i]->stamp, crops[i]->stamp);
    EXPECT_TRUE(o.logo_view.allFinite());
    // A ball cut by the image border gives a cut blob (a wrong radius) and a crop padded by
    // replication: only whole balls are checked.
    if (!pass.inside[k]) continue;
    ++whole;
    EXPECT_EQ(c.width, 64);
    EXPECT_EQ(c.encoding, "bgr8");
    ASSERT_TRUE(c.table_from_view.has_value());
    // The view frame's z looks down (the overhead camera) and the crop is centred on the ball.
    EXPECT_GT((*c.table_from_view * Eigen::Vector3d::UnitZ()).dot(-Eigen::Vector3d::UnitZ()), 0.95);
    EXPECT_NEAR(c.ball_radius_px, 22.5, 3.0);
    EXPECT_EQ(o.camera_id, "overhead");
    EXPECT_EQ(o.frame_sequence, c.frame_sequence);
    EXPECT_EQ(o.flight, c.flight);
    ASSERT_TRUE(o.table_from_view.has_value());
    EXPECT_TRUE(o.table_from_view->isApprox(*c.table_from_view));
    EXPECT_NEAR(o.ball_radius_px, c.ball_radius_px, 1.5);
    const LogoTruth t = logo_truth_in_view(*c.table_from_view, pass.table_from_ball[k]);
    const double from_axis = std::acos(std::clamp(-t.logo_view.z(), -1.0, 1.0));
    if (o.status == msg::LogoObservation::Status::kVisible) {
      ++visible;
      EXPECT_NEAR(o.logo_view.norm(), 1.0, 1e-9);
      // Colour threshold only (the reference needs 50 crops): still within a few degrees
      // (a sliver of logo at the limb: wider).
      const double limit_deg = from_axis > 75 * std::numbers::pi / 180 ? 12.0 : 6.0;
      EXPECT_LT(domain::vector_angle(o.logo_view, t.logo_view) * 180 / std::numbers::pi, limit_deg) << "frame " << k;
      EXPECT_GT(o.logo_pixels, 0);
    }
    // A logo facing the camera is seen, one on the far side is not.
    if (from_axis < 1.2) EXPECT_EQ(o.status, msg::LogoObservation::Status::kVisible) << "frame " << k;
    if (from_axis > 1.65) EXPECT_EQ(o.status, msg::LogoObservation::Status::kNotVisible) << "frame " << k;
  }
  EXPECT_GE(visible, 3);
  EXPECT_GE(whole, 9);
  EXPECT_EQ(r.summary["logo"]["crops"].get<int>(), static_cast<int>(crops.size()));
  // One timing per frame (cropper) and per crop (logo), labelled by node.
  int crop_t = 0, logo_t = 0;
  for (const auto& d : topspin::testing::probe_log()["times"]) {
    const auto& s = d.as<Scalar>();
    EXPECT_GE(s.value, 0.0);
    (s.label == "crop" ? crop_t : logo_t) += 1;
  }
  EXPECT_EQ(crop_t, 14);
  EXPECT_EQ(logo_t, static_cast<int>(crops.size()));
}

TEST(LogoNodes, CropperCountsBadFramesAndNamesThem) {
  const Pass& pass = rendered_pass();
  auto frames = std::vector<std::pair<Time, msg::CameraFrame>>(pass.frames.begin(), pass.frames.begin() + 4);
  msg::CameraFrame small = frames[1].second;
  small.width = 100;  // header and buffer disagree
  msg::CameraFrame other = frames[2].second;
  other.camera_id = "cam0";
  msg::CameraFrame odd = frames[3].second;
  odd.encoding = "yuv422";
  frames.emplace_back(frames[3].first + Duration::milliseconds(1), small);
  frames.emplace_back(frames[3].first + Duration::milliseconds(2), other);
  frames.emplace_back(frames[3].first + Duration::milliseconds(3), odd);
  // Bayer is demosaiced: the rendered frame as an RGGB mosaic is a usable frame, not a bad one.
  {
    const msg::CameraFrame& src = pass.frames[4].second;
    const cv::Mat bgr(src.height, src.width, CV_8UC3, const_cast<std::uint8_t*>(src.data->data()));
    cv::Mat mosaic(src.height, src.width, CV_8UC1);
    for (int y = 0; y < src.height; ++y)
      for (int x = 0; x < src.width; ++x)
        mosaic.at<std::uint8_t>(y, x) = bgr.at<cv::Vec3b>(y, x)[(y % 2 == 0 && x % 2 == 0) ? 2 : (y % 2 == 1 && x % 2 == 1) ? 0 : 1];
    msg::CameraFrame bayer = frame_message(mosaic, 4, pass.camera);
    bayer.encoding = "bayer_rggb8";
    bayer.step = src.width;
    frames.emplace_back(frames.back().first + Duration::milliseconds(1), bayer);
  }
  queued<msg::CameraFrame>() = frames;
  const RunResult r = bench().run_text(kPipeline);
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_EQ(r.summary["crop"]["frames"], 8);
  EXPECT_EQ(r.summary["crop"]["bad_frames"], 3);
  EXPECT_EQ(r.summary["crop"]["crops"].get<int>() + r.summary["crop"]["no_ball"].get<int>(), 5);
  // A camera the rig does not have fails at configure, naming it.
  const RunResult e = bench().run_text(R"(
nodes:
  src: {type: test/FrameSource}
  crop: {type: vision/BallCropper, params: {camera: ceiling9}}
edges:
  - {from: src.out, to: crop.frames}
)");
  EXPECT_FALSE(e.ok);
  EXPECT_NE(e.error.find("ceiling9"), std::string::npos) << e.error;
}

TEST(LogoNodes, LogoDetectorAnswersBadCropsWithTheirNames) {
  cv::Mat img(64, 64, CV_8UC3, cv::Scalar(120, 60, 30));
  std::vector<std::pair<Time, msg::BallCrop>> q;
  auto add = [&](msg::BallCrop c) { q.emplace_back(Time::from_nanoseconds(1000 * (static_cast<int>(q.size()) + 1)), c); };
  msg::BallCrop c = crop_message(img, 0, true);
  c.encoding = "rgb16";
  add(c);
  c = crop_message(img, 1, true);
  c.data = std::make_shared<std::vector<std::uint8_t>>(100);  // too short
  add(c);
  c = crop_message(img, 2, true);
  c.step = 10;
  add(c);
  c = crop_message(cv::Mat(10, 10, CV_8UC3, cv::Scalar(0)), 3, false);  // below min_crop_px
  add(c);
  c = crop_message(img, 4, false);  // a blue crop: no ball
  c.ball_center_px = Eigen::Vector2d(std::nan(""), 3);
  c.ball_radius_px = std::numeric_limits<double>::infinity();
  add(c);
  queued<msg::BallCrop>() = q;
  const RunResult r = bench().run_text(R"(
settings: {clock: virtual, log_level: error}
nodes:
  src: {type: test/CropSource}
  logo: {type: vision/LogoDetector}
  obs: {type: test/Probe}
edges:
  - {from: src.out, to: logo.crops}
  - {from: logo.logo, to: obs.in}
)");
  ASSERT_TRUE(r.ok) << r.error;
  const auto obs = from("obs", "logo.logo");
  ASSERT_EQ(obs.size(), 5u);
  using S = msg::LogoObservation::Status;
  using P = msg::LogoObservation::CropProblem;
  const S want[5] = {S::kBadCrop, S::kBadCrop, S::kBadCrop, S::kBadCrop, S::kNoBall};
  const P problem[5] = {P::kUnsupportedEncoding, P::kBufferTooSmall, P::kStepTooShort, P::kWrongSize, P::kNone};
  for (int i = 0; i < 5; ++i) {
    const auto& o = obs[static_cast<std::size_t>(i)]->as<msg::LogoObservation>();
    EXPECT_EQ(o.status, want[i]) << i << ": " << o.note;
    EXPECT_EQ(o.crop_problem, problem[i]) << i << ": " << o.note;
    // The note is for people: it names the crop.
    EXPECT_NE(o.note.find("camera overhead, frame " + std::to_string(100 + i)), std::string::npos) << o.note;
    EXPECT_TRUE(o.logo_view.allFinite());
    EXPECT_TRUE(std::isfinite(o.visibility));
    EXPECT_EQ(o.frame_sequence, 100 + i);
  }
  EXPECT_EQ(r.summary["logo"]["bad_crops"], 4);
  EXPECT_EQ(r.summary["logo"]["no_ball"], 1);
  // The logo group's parameters are checked together by validation, naming node and parameters.
  const std::string e = bench().validation_error(R"(
nodes:
  src: {type: test/CropSource}
  logo: {type: vision/LogoDetector, params: {logo_angular_radius: 0.1, logo_key_half_width: 0.2}}
edges:
  - {from: src.out, to: logo.crops}
)");
  EXPECT_NE(e.find("node 'logo' (vision/LogoDetector)"), std::string::npos) << e;
  EXPECT_NE(e.find("logo_key_half_width"), std::string::npos) << e;
}

}  // namespace
}  // namespace topspin::logo::test
