// vision/LogoCnn in graph runs (virtual time) against the build's vision plugin: crops wait for
// a batch of max_batch or max_wait, every crop gets one observation in crop order with the
// network's answer (the same as the library's for those crops) and the crop's identity copied,
// bad crops become kBadCrop naming camera and frame, and damaged or missing model files stop
// the graph at configure naming the file.
#include <gtest/gtest.h>

#include <cmath>

#include "framework/node_test_support.h"
#include "logo_cnn_test_util.h"
#include "topspin/messages.h"

namespace topspin::logo_cnn::test {
namespace {

using topspin::testing::from;

// test/CropFeed: publishes feed() (stamp, crop) at each stamp, then finishes.
std::vector<std::pair<double, msg::BallCrop>>& feed() {
  static std::vector<std::pair<double, msg::BallCrop>> f;
  return f;
}

class CropFeed final : public Node {
 public:
  static NodeSpec spec() {
    return NodeSpec("test/CropFeed", "publishes the test's crops").add_output(PortSpec{"crops", "topspin.BallCrop", "crops"});
  }
  void configure(NodeContext&) override {}
  void start(NodeContext& ctx) override {
    const auto items = feed();
    for (std::size_t i = 0; i < items.size(); ++i) {
      const Time t = Time::from_seconds(items[i].first);
      ctx.call_at(t, [&ctx, t, c = items[i].second, last = i + 1 == items.size()] {
        ctx.publish_packet("crops", make_packet<msg::BallCrop>(t, c));
        if (last) ctx.finish();
      });
    }
  }
};

topspin::testing::NodeTestBench& bench() {
  static auto* b = [] {
    auto* bench = new topspin::testing::NodeTestBench({"core", "vision"}, "vision_logo_cnn");
    bench->registry().add<CropFeed>();
    return bench;
  }();
  return *b;
}

msg::BallCrop to_message(const cv::Mat& img, std::int64_t frame, const std::string& encoding = "bgr8") {
  msg::BallCrop c;
  c.camera_id = "spin";
  c.frame_sequence = frame;
  c.flight = 7;
  c.width = img.cols;
  c.height = img.rows;
  c.step = static_cast<int>(img.step[0]);
  c.encoding = encoding;
  c.ball_center_px = Eigen::Vector2d(31.5, 32.0);
  c.ball_radius_px = 22.4;
  c.table_from_view = Eigen::Quaterniond(Eigen::AngleAxisd(0.1 * static_cast<double>(frame), Eigen::Vector3d::UnitX()));
  c.data = std::make_shared<const std::vector<std::uint8_t>>(img.data, img.data + img.total() * img.elemSize());
  return c;
}

// A model file of the tiny network with random weights (the node's plumbing needs no training).
const std::string& model_file() {
  static const std::string path = [] {
    const auto dir = temp_dir("model");
    const std::string p = (dir / "tiny.pt").string();
    LogoCnn(tiny_network(), 5).save(p);
    return p;
  }();
  return path;
}

std::string graph(const std::string& params) {
  return R"(
settings: {clock: virtual, log_level: error}
nodes:
  feed: {type: test/CropFeed}
  cnn: {type: vision/LogoCnn, params: {)" +
         params + R"(}}
  logo: {type: test/Probe}
  timing: {type: test/Probe}
edges:
  - {from: feed.crops, to: cnn.crops}
  - {from: cnn.logo, to: logo.in}
  - {from: cnn.timing, to: timing.in}
)";
}

std::vector<cv::Mat> images(int n) {
  std::vector<cv::Mat> v;
  for (int i = 0; i < n; ++i) v.push_back(synthetic_crop(cv::Point2d(3 * i - 9, 8 - 2 * i), 200 + i));
  return v;
}

TEST(LogoCnnNode, BatchesByMaxBatchAndMaxWaitAndAnswersAsTheLibrary) {
  const auto imgs = images(7);
  feed().clear();
  for (int i = 0; i < 7; ++i) feed().emplace_back(0.001 * i, to_message(imgs[static_cast<std::size_t>(i)], 100 + i));
  const RunResult r = bench().run_text(graph("model: " + model_file() + ", max_batch: 3, max_wait: 0.0025"));
  ASSERT_TRUE(r.ok) << r.error;
  const auto logo = from("logo", "cnn.logo");
  ASSERT_EQ(logo.size(), 7u);
  // Batches: crops 0-2 leave when the third arrives, 3-5 likewise, 6 after waiting max_wait.
  const double expect_at[7] = {0.002, 0.002, 0.002, 0.005, 0.005, 0.005, 0.0085};
  set_torch_threads(1);
  const LogoCnn model = LogoCnn::load(model_file());
  const auto expect = model.predict(imgs);
  for (std::size_t i = 0; i < 7; ++i) {
    const auto& o = logo[i]->as<msg::LogoObservation>();
    EXPECT_NEAR(logo[i]->stamp.to_seconds(), 0.001 * static_cast<double>(i), 1e-12) << i;
    EXPECT_NEAR(logo[i]->at.to_seconds(), expect_at[i], 1e-9) << i;
    EXPECT_EQ(o.camera_id, "spin");
    EXPECT_EQ(o.frame_sequence, 100 + static_cast<std::int64_t>(i));
    EXPECT_EQ(o.flight, 7);
    ASSERT_TRUE(o.table_from_view.has_value());
    EXPECT_LT(o.table_from_view->angularDistance(*feed()[i].second.table_from_view), 1e-12);
    EXPECT_EQ(o.ball_radius_px, 22.4);
    EXPECT_NEAR(o.visibility, expect[i].visibility, 1e-5) << i;
    if (expect[i].visibility > 1e-4) {
      EXPECT_EQ(o.status, msg::LogoObservation::Status::kVisible) << i;
      ASSERT_TRUE(o.view_from_ball.has_value());
      EXPECT_NEAR((o.logo_view - expect[i].logo_view).norm(), 0.0, 1e-4) << i;
      EXPECT_NEAR(o.logo_view.norm(), 1.0, 1e-9);
    } else if (expect[i].visibility < -1e-4) {
      EXPECT_EQ(o.status, msg::LogoObservation::Status::kNotVisible) << i;
      EXPECT_FALSE(o.view_from_ball.has_value());
    }
  }
  const auto timing = from("timing", "cnn.timing");
  ASSERT_EQ(timing.size(), 3u);
  for (const auto* t : timing) {
    EXPECT_GT(t->as<Scalar>().value, 0.0);
    EXPECT_LT(t->as<Scalar>().value, 1.0);
    EXPECT_EQ(t->as<Scalar>().label, "cnn");
  }
  EXPECT_EQ(r.summary["cnn"]["crops"], 7);
  EXPECT_EQ(r.summary["cnn"]["batches"], 3);
  EXPECT_EQ(r.summary["cnn"]["bad_crops"], 0);
}

TEST(LogoCnnNode, MaxWaitZeroRunsEveryCropAloneAndTheThresholdDecides) {
  const auto imgs = images(4);
  feed().clear();
  for (int i = 0; i < 4; ++i) feed().emplace_back(0.01 * i, to_message(imgs[static_cast<std::size_t>(i)], i));
  // No score exceeds 1: nothing is visible. Every score exceeds -1 (tanh): everything is.
  for (const char* threshold : {"1.0", "-1.0"}) {
    const RunResult r =
        bench().run_text(graph("model: " + model_file() + ", max_batch: 8, max_wait: 0, visibility_threshold: " + threshold));
    ASSERT_TRUE(r.ok) << r.error;
    const auto logo = from("logo", "cnn.logo");
    ASSERT_EQ(logo.size(), 4u);
    for (std::size_t i = 0; i < 4; ++i) {
      EXPECT_NEAR(logo[i]->at.to_seconds(), 0.01 * static_cast<double>(i), 1e-12) << "no waiting";
      EXPECT_EQ(logo[i]->as<msg::LogoObservation>().status, std::string(threshold) == "1.0"
                                                                 ? msg::LogoObservation::Status::kNotVisible
                                                                 : msg::LogoObservation::Status::kVisible);
    }
    EXPECT_EQ(r.summary["cnn"]["batches"], 4);
  }
}

TEST(LogoCnnNode, BadCropsAreReportedInOrderNamingCameraAndFrame) {
  const auto imgs = images(3);
  feed().clear();
  feed().emplace_back(0.000, to_message(imgs[0], 1));
  feed().emplace_back(0.001, to_message(cv::Mat(32, 32, CV_8UC3, cv::Scalar(90, 90, 90)), 2));
  cv::Mat gray(64, 64, CV_8UC1, cv::Scalar(128));
  feed().emplace_back(0.002, to_message(gray, 3, "mono8"));
  msg::BallCrop empty = to_message(imgs[1], 4);
  empty.data.reset();
  feed().emplace_back(0.003, empty);
  msg::BallCrop short_buffer = to_message(imgs[1], 5);
  short_buffer.data = std::make_shared<const std::vector<std::uint8_t>>(100, 0);
  feed().emplace_back(0.004, short_buffer);
  feed().emplace_back(0.005, to_message(imgs[2], 6));
  const RunResult r = bench().run_text(graph("model: " + model_file() + ", max_batch: 2, max_wait: 0.01"));
  ASSERT_TRUE(r.ok) << r.error;
  const auto logo = from("logo", "cnn.logo");
  ASSERT_EQ(logo.size(), 6u);
  using S = msg::LogoObservation::Status;
  using P = msg::LogoObservation::CropProblem;
  const P problem[6] = {P::kNone, P::kWrongSize, P::kUnsupportedEncoding, P::kNoPixels, P::kBufferTooSmall, P::kNone};
  for (std::size_t i = 0; i < 6; ++i) {
    const auto& o = logo[i]->as<msg::LogoObservation>();
    EXPECT_EQ(o.frame_sequence, static_cast<std::int64_t>(i + 1)) << "crop order";
    EXPECT_TRUE(std::isfinite(o.visibility));
    EXPECT_TRUE(o.logo_view.allFinite());
    EXPECT_EQ(o.crop_problem, problem[i]) << i << ": " << o.note;
    if (problem[i] == P::kNone) {
      EXPECT_NE(o.status, S::kBadCrop) << i;
    } else {
      EXPECT_EQ(o.status, S::kBadCrop) << i;
      // The note is for people: it names the crop.
      EXPECT_EQ(o.note.rfind("camera spin, frame " + std::to_string(i + 1) + ": ", 0), 0u) << o.note;
      EXPECT_EQ(o.visibility, -1.0);
    }
  }
  EXPECT_EQ(r.summary["cnn"]["bad_crops"], 4);
  EXPECT_EQ(r.summary["cnn"]["crops"], 6);
}

TEST(LogoCnnNode, DamagedOrMissingModelFilesStopTheGraphNamingTheFile) {
  feed().clear();
  feed().emplace_back(0.0, to_message(images(1)[0], 1));
  const auto dir = temp_dir("bad_models");
  const std::string garbage = (dir / "garbage.pt").string();
  topspin::testing::write_file(garbage, "not a model");
  const std::string truncated = (dir / "truncated.pt").string();
  const std::string good = topspin::testing::read_file(model_file());
  topspin::testing::write_file(truncated, good.substr(0, good.size() / 3));
  for (const std::string& bad : {garbage, truncated}) {
    const RunResult r = bench().run_text(graph("model: " + bad));
    EXPECT_FALSE(r.ok) << bad;
    EXPECT_NE(r.error.find(bad), std::string::npos) << r.error;
    EXPECT_NE(r.error.find("model"), std::string::npos) << r.error;
  }
  const std::string missing = bench().validation_error(graph("model: " + (dir / "absent.pt").string()));
  EXPECT_NE(missing.find("model"), std::string::npos) << missing;
  EXPECT_NE(missing.find("absent.pt"), std::string::npos) << missing;
  const std::string unset = bench().validation_error(graph("max_batch: 2"));
  EXPECT_NE(unset.find("model"), std::string::npos) << unset;
}

}  // namespace
}  // namespace topspin::logo_cnn::test
