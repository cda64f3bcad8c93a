// vision/DetectorUpdated and vision/Detector2018 in small graphs: on rendered frames of sim/Camera
// (against the renderer's truth), on synthetic frames with bad ones among them (empty, short
// buffer, wrong size, unknown encoding, repeated stamp), frames that do not match the
// calibration, per-camera state with several cameras on one node, a camera that stops sending
// (the synchroniser times out), and bad parameters.
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>

#include "vision_nodes_test_util.h"

namespace topspin::vision::test {
namespace {

// test/FrameSource: synthetic bgr8 frames of camera `camera` at 150 Hz: a dark background and
// an orange disc (hue 13.5 in OpenCV units, the rendered ball's) of radius 6 px moving 7 px per
// frame to the right. `bad` lists frames to spoil: "k:empty", "k:short", "k:size", "k:encoding",
// "k:stamp" (same stamp as frame k - 1).
class FrameSource final : public Node {
 public:
  static constexpr Output<msg::CameraFrame> kOut{"frames", "frames"};
  static NodeSpec spec() {
    return NodeSpec("test/FrameSource", "synthetic frames with a moving orange disc")
        .output(kOut)
        .param(ParamSpec::text("camera", "cam7"))
        .param(ParamSpec::integer("width", 320))
        .param(ParamSpec::integer("height", 240))
        .param(ParamSpec::integer("count", 30))
        .param(ParamSpec::texts("bad", {}));
  }
  static Eigen::Vector2d centre(std::int64_t k) { return {40.0 + 7.0 * k + 0.25, 120.0 + 0.5 * k}; }
  void configure(NodeContext& ctx) override {
    const Params& p = ctx.params();
    camera_ = p.text("camera");
    w_ = static_cast<int>(p.integer("width"));
    h_ = static_cast<int>(p.integer("height"));
    count_ = p.integer("count");
    for (const auto& b : p.texts("bad")) bad_[std::stoll(b.substr(0, b.find(':')))] = b.substr(b.find(':') + 1);
    ctx.call_at(Time{}, [this, &ctx] { emit(ctx, 0); });
  }

 private:
  void emit(NodeContext& ctx, std::int64_t k) {
    if (k >= count_) return;
    const auto it = bad_.find(k);
    const std::string kind = it == bad_.end() ? "" : it->second;
    int w = w_, h = h_;
    if (kind == "size") w = w_ / 2;
    cv::Mat img(h, w, CV_8UC3, cv::Scalar(30, 30, 30));
    const Eigen::Vector2d c = centre(k);
    constexpr int kShift = 4;
    cv::circle(img, cv::Point(cvRound(c.x() * 16), cvRound(c.y() * 16)), 6 * 16, cv::Scalar(20, 119, 240), cv::FILLED,
               cv::LINE_AA, kShift);
    msg::CameraFrame f;
    f.camera_id = camera_;
    f.sequence = k;
    f.width = w;
    f.height = h;
    f.step = w * 3;
    f.exposure = Duration::milliseconds(2);
    auto bytes = std::make_shared<std::vector<std::uint8_t>>(img.data, img.data + img.total() * 3);
    if (kind == "empty") bytes->clear();
    if (kind == "short") bytes->resize(bytes->size() / 2);
    if (kind == "encoding") f.encoding = "rgb16";
    f.data = std::move(bytes);
    Time stamp = Time::from_seconds(k / 150.0);
    if (kind == "stamp") stamp = last_;
    last_ = stamp;
    ctx.publish(kOut, stamp, std::move(f));
    ctx.call_at(Time::from_seconds((k + 1) / 150.0), [this, &ctx, k] { emit(ctx, k + 1); });
  }
  std::string camera_;
  int w_ = 320, h_ = 240;
  std::int64_t count_ = 0;
  std::map<std::int64_t, std::string> bad_;
  Time last_;
};

struct Registered {
  Registered() { registry().add<FrameSource>(); }
};
const Registered kRegistered;

struct Score {
  int truth_visible = 0, tp = 0, fp = 0, fn = 0;
  double error_sum = 0, error_max = 0;
  double recall() const { return truth_visible ? static_cast<double>(tp) / truth_visible : 0; }
  double mean_error() const { return tp ? error_sum / tp : 0; }
};

// Detections against the renderer's truth of the same frames (within 5 px of a visible ball is
// a true positive, as in docs/vision-detection.md).
Score score(const std::vector<const Delivery*>& det, const std::vector<const Delivery*>& truth) {
  Score s;
  EXPECT_EQ(det.size(), truth.size());
  for (std::size_t k = 0; k < std::min(det.size(), truth.size()); ++k) {
    const auto& d = det[k]->as<msg::BallDetection>();
    const auto& t = truth[k]->as<msg::BallDetection>();
    EXPECT_EQ(det[k]->stamp, truth[k]->stamp);
    EXPECT_EQ(d.frame_sequence, t.frame_sequence);
    if (t.found) ++s.truth_visible;
    const double e = (d.pixel - t.pixel).norm();
    if (d.found && t.found && e <= 5) {
      ++s.tp;
      s.error_sum += e;
      s.error_max = std::max(s.error_max, e);
    } else {
      if (d.found) ++s.fp;
      if (t.found) ++s.fn;
    }
  }
  return s;
}

std::string rendered_graph(const std::string& rig, const std::string& camera_params = "") {
  return R"(
settings: {clock: virtual, seed: 9, log_level: warn}
nodes:
  world: {type: sim/BallWorld, params: {source: ball_machine, balls: 1, first_ball_time: 0.1}}
  cam: {type: sim/Camera, params: {camera: cam0, rig: )" +
         rig + R"(, frames: 150, background_samples: 1)" + camera_params + R"(}}
  updated: {type: vision/DetectorUpdated, params: {rig: )" + rig + R"(}}
  updated_noroi: {type: vision/DetectorUpdated, params: {use_roi: false}}
  d2018: {type: vision/Detector2018, params: {rig: )" + rig + R"(}}
  det: {type: test/Probe}
  truth: {type: test/Probe}
edges:
  - {from: world.truth, to: cam.truth}
  - {from: cam.frames, to: updated.frames}
  - {from: cam.frames, to: updated_noroi.frames}
  - {from: cam.frames, to: d2018.frames}
  - {from: updated.detections, to: det.in}
  - {from: updated_noroi.detections, to: det.in}
  - {from: d2018.detections, to: det.in}
  - {from: cam.truth_pixels, to: truth.in}
)";
}

TEST(Detectors, FindTheRenderedBallWithinAPixelOfTheTruth) {
  const std::string rig = write_window_rig("detect");
  const RunResult r = bench().run_text(rendered_graph(rig));
  ASSERT_TRUE(r.ok) << r.error;
  const auto truth = from("truth", "cam.truth_pixels");
  ASSERT_EQ(truth.size(), 150u);
  const Score updated = score(from("det", "updated.detections"), truth);
  const Score noroi = score(from("det", "updated_noroi.detections"), truth);
  const Score old = score(from("det", "d2018.detections"), truth);
  for (const auto& [name, sc] : {std::pair{"updated ROI", updated}, {"updated whole image", noroi}, {"2018 ROI", old}}) {
    std::printf("%-20s visible %d  TP %d  FP %d  FN %d  recall %.4f  centre error mean %.3f px  max %.3f px\n", name,
                sc.truth_visible, sc.tp, sc.fp, sc.fn, sc.recall(), sc.mean_error(), sc.error_max);
  }
  ASSERT_GT(updated.truth_visible, 50);
  // The updated detector: the dissertation's Table 4.1 targets on these frames.
  EXPECT_GE(updated.recall(), 0.97) << updated.tp << "/" << updated.truth_visible;
  EXPECT_EQ(updated.fp, 0);
  EXPECT_LT(updated.mean_error(), 0.6);
  EXPECT_LT(updated.error_max, 2.0);
  EXPECT_GE(noroi.recall(), 0.93);
  EXPECT_EQ(noroi.fp, 0);
  // The 2018 pipeline finds most of the balls, less precisely (centroid of the AND mask).
  EXPECT_GE(old.recall(), 0.8) << old.tp << "/" << old.truth_visible;
  EXPECT_LE(old.fp, 1);
  EXPECT_LT(old.mean_error(), 1.8);
  EXPECT_GT(old.mean_error(), updated.mean_error());
  // Warm-up: nothing before frame n - 7 exists.
  for (const auto* d : from("det", "updated.detections"))
    if (d->as<msg::BallDetection>().frame_sequence < 7) EXPECT_FALSE(d->as<msg::BallDetection>().found);
  EXPECT_EQ(r.summary["updated"]["warming_up"], 7);
  EXPECT_EQ(r.summary["updated"]["bad_frames"], 0);
  // ROI tracking: most detections come from the 160 x 160 window, none without ROI tracking.
  EXPECT_GT(r.summary["updated"]["roi_found"].get<int>(), updated.tp * 8 / 10);
  EXPECT_EQ(r.summary["updated_noroi"]["roi_found"], 0);
  for (const auto* d : from("det", "updated_noroi.detections")) EXPECT_FALSE(d->as<msg::BallDetection>().from_roi);
}

TEST(Detectors, WorkOnBayerFrames) {
  const std::string rig = write_window_rig("detect_bayer");
  const RunResult r = bench().run_text(rendered_graph(rig, ", bayer: true"));
  ASSERT_TRUE(r.ok) << r.error;
  const auto truth = from("truth", "cam.truth_pixels");
  const Score updated = score(from("det", "updated.detections"), truth);
  std::printf("bayer: visible %d  TP %d  FP %d  recall %.4f  centre error mean %.3f px\n", updated.truth_visible,
              updated.tp, updated.fp, updated.recall(), updated.mean_error());
  ASSERT_GT(updated.truth_visible, 50);
  // Demosaicing softens the ball's edge: the centre moves a little, the ball is still found.
  EXPECT_GE(updated.recall(), 0.95) << updated.tp << "/" << updated.truth_visible;
  EXPECT_EQ(updated.fp, 0);
  EXPECT_LT(updated.mean_error(), 1.0);
}

const char* kSyntheticGraph = R"(
settings: {clock: virtual, seed: 1, log_level: info}
nodes:
  src: {type: test/FrameSource, params: {bad: ["3:empty", "9:short", "12:size", "15:encoding", "18:stamp"]}}
  updated: {type: vision/DetectorUpdated}
  d2018: {type: vision/Detector2018}
  det: {type: test/Probe}
edges:
  - {from: src.frames, to: updated.frames}
  - {from: src.frames, to: d2018.frames}
  - {from: updated.detections, to: det.in}
  - {from: d2018.detections, to: det.in}
)";

TEST(Detectors, BadFramesAreLoggedSkipsAnsweredWithNoBall) {
  ::testing::internal::CaptureStderr();
  const RunResult r = bench().run_text(kSyntheticGraph);
  const std::string log = ::testing::internal::GetCapturedStderr();
  ASSERT_TRUE(r.ok) << r.error;
  for (const char* node : {"updated", "d2018"}) {
    SCOPED_TRACE(node);
    const auto det = from("det", std::string(node) + ".detections");
    ASSERT_EQ(det.size(), 30u);  // one per frame, bad or not
    EXPECT_EQ(r.summary[node]["bad_frames"], 5);
    int found = 0;
    for (std::size_t k = 0; k < det.size(); ++k) {
      const auto& d = det[k]->as<msg::BallDetection>();
      EXPECT_EQ(d.camera_id, "cam7");
      EXPECT_EQ(d.frame_sequence, static_cast<std::int64_t>(k));
      if (k == 3 || k == 9 || k == 12 || k == 15 || k == 18) {
        EXPECT_FALSE(d.found) << k;
        continue;
      }
      if (!d.found) continue;
      ++found;
      // The disc's centre (the anti-aliased disc is symmetric about it).
      EXPECT_LT((d.pixel - FrameSource::centre(static_cast<std::int64_t>(k))).norm(), 0.6) << k;
    }
    // Frames 0-7 and the bad ones cannot be compared with frame n - 7; the others all find it.
    EXPECT_GE(found, 30 - 8 - 4);
  }
  // Each skip names the camera and the frame, and says what is wrong.
  EXPECT_NE(log.find("camera cam7, frame 3: skipped: empty frame"), std::string::npos) << log;
  EXPECT_NE(log.find("camera cam7, frame 9: skipped: pixel buffer of"), std::string::npos) << log;
  EXPECT_NE(log.find("camera cam7, frame 12: skipped: frame size 160x240 differs from the previous frames' 320x240"),
            std::string::npos)
      << log;
  EXPECT_NE(log.find("camera cam7, frame 15: skipped: unknown encoding 'rgb16'"), std::string::npos) << log;
  EXPECT_NE(log.find("camera cam7, frame 18: skipped: time stamp"), std::string::npos) << log;
}

TEST(Detectors, FramesThatDoNotMatchTheCalibrationAreSkipped) {
  const std::string rig = write_window_rig("mismatch");  // cam0..cam3 are 640 x 512
  ::testing::internal::CaptureStderr();
  const RunResult r = bench().run_text(R"(
settings: {clock: virtual, log_level: info}
nodes:
  a: {type: test/FrameSource, params: {camera: cam0, count: 10}}
  b: {type: test/FrameSource, params: {camera: camZ, count: 10}}
  d: {type: vision/DetectorUpdated, params: {rig: )" + rig + R"(}}
  det: {type: test/Probe}
edges:
  - {from: a.frames, to: d.frames}
  - {from: b.frames, to: d.frames}
  - {from: d.detections, to: det.in}
)");
  const std::string log = ::testing::internal::GetCapturedStderr();
  ASSERT_TRUE(r.ok) << r.error;
  const auto det = from("det", "d.detections");
  ASSERT_EQ(det.size(), 20u);
  for (const auto* d : det) EXPECT_FALSE(d->as<msg::BallDetection>().found);
  EXPECT_EQ(r.summary["d"]["bad_frames"], 20);
  EXPECT_NE(log.find("camera cam0, frame 4: skipped: frame size 320x240 does not match the calibration's 640x512"),
            std::string::npos)
      << log;
  EXPECT_NE(log.find("camera camZ, frame 0: skipped: camera 'camZ' is not in the calibration"), std::string::npos)
      << log;
}

TEST(Detectors, KeepOneStatePerCamera) {
  // Two cameras on one node, interleaved: each camera's ball is found as if it were alone.
  const RunResult r = bench().run_text(R"(
settings: {clock: virtual, log_level: warn}
nodes:
  a: {type: test/FrameSource, params: {camera: left}}
  b: {type: test/FrameSource, params: {camera: right, width: 400}}
  d: {type: vision/DetectorUpdated}
  det: {type: test/Probe}
edges:
  - {from: a.frames, to: d.frames}
  - {from: b.frames, to: d.frames}
  - {from: d.detections, to: det.in}
)");
  ASSERT_TRUE(r.ok) << r.error;
  std::map<std::string, int> found;
  for (const auto* d : from("det", "d.detections")) {
    const auto& m = d->as<msg::BallDetection>();
    if (!m.found) continue;
    ++found[m.camera_id];
    EXPECT_LT((m.pixel - FrameSource::centre(m.frame_sequence)).norm(), 0.6);
  }
  EXPECT_EQ(found["left"], 30 - 7);
  EXPECT_EQ(found["right"], 30 - 7);
  EXPECT_EQ(r.summary["d"]["cameras"], 2);
  EXPECT_EQ(r.summary["d"]["bad_frames"], 0);
}

TEST(Detectors, ACameraThatStopsSendingDoesNotStallTheSynchroniser) {
  const RunResult r = bench().run_text(R"(
settings: {clock: virtual, log_level: warn}
nodes:
  a: {type: test/FrameSource, params: {camera: cam0, count: 60}}
  b: {type: test/FrameSource, params: {camera: cam1, count: 60}}
  cut: {type: test/StopAfter, params: {stop_time: 0.1}}
  da: {type: vision/DetectorUpdated}
  db: {type: vision/DetectorUpdated}
  sync: {type: core/Synchronizer, params: {inputs: [cam0, cam1], tolerance: 0.001, timeout: 0.02, min_inputs: 1}}
  out: {type: test/Probe}
edges:
  - {from: a.frames, to: da.frames}
  - {from: b.frames, to: cut.in}
  - {from: cut.out, to: db.frames}
  - {from: da.detections, to: sync.cam0}
  - {from: db.detections, to: sync.cam1}
  - {from: sync.out, to: out.in}
)");
  ASSERT_TRUE(r.ok) << r.error;
  const auto bundles = from("out", "sync.out");
  // Every frame of cam0 is in exactly one bundle: 60, none lost.
  ASSERT_EQ(bundles.size(), 60u);
  for (const auto* b : bundles) {
    const Bundle& bundle = b->as<Bundle>();
    const bool before = b->stamp.to_seconds() < 0.1 - 1e-9;
    EXPECT_EQ(bundle.items.size(), before ? 2u : 1u) << to_string(b->stamp);
    // Complete groups go at once; after cam1 stopped, each waits at most the timeout.
    EXPECT_LE(b->at - b->stamp, before ? Duration{} : Duration::milliseconds(20)) << to_string(b->stamp);
  }
  EXPECT_EQ(r.summary["sync"]["dropped_groups"], 0);
}

TEST(Detectors, BadParametersAreRefusedNamingTheParameter) {
  // A range the schema can check: at validation.
  const std::string e = bench().validation_error(R"(
nodes:
  src: {type: test/FrameSource}
  d: {type: vision/DetectorUpdated, params: {min_rank: 8}}
edges:
  - {from: src.frames, to: d.frames}
)");
  EXPECT_NE(e.find("min_rank"), std::string::npos) << e;
  const std::string e2 = bench().validation_error(R"(
nodes:
  src: {type: test/FrameSource}
  d: {type: vision/Detector2018, params: {roi_motion: parabola}}
edges:
  - {from: src.frames, to: d.frames}
)");
  EXPECT_NE(e2.find("roi_motion"), std::string::npos) << e2;
  // A rank function that is not a trapezoid: a rule over the four numbers, also at validation.
  const std::string e3 = bench().validation_error(R"(
nodes:
  src: {type: test/FrameSource}
  d: {type: vision/DetectorUpdated, params: {rank_area: [10, 400, 350, 700]}}
edges:
  - {from: src.frames, to: d.frames}
)");
  EXPECT_NE(e3.find("node 'd' (vision/DetectorUpdated)"), std::string::npos) << e3;
  EXPECT_NE(e3.find("rank_area"), std::string::npos) << e3;
}

}  // namespace
}  // namespace topspin::vision::test
