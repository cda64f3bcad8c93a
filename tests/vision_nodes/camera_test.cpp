// sim/Camera in small graphs (a 640 x 512 window of the default rig's cameras, 1 background ray
// per pixel, so a frame renders in milliseconds): frame stamps and publication times, the ball
// where the truth is, waiting for truth and its timeout, determinism and the worker thread, the
// Bayer mosaic, the robot arm and racket from robot states, the player's arm, and bad
// calibration files. Also the truth buffer the camera nodes share (camera_node_common.h).
#include <algorithm>
#include <cmath>
#include <cstring>

#include <opencv2/core.hpp>

#include "camera_node_common.h"
#include "vision_nodes_test_util.h"

namespace topspin::vision::test {
namespace {

using sim::nodes::camera::TruthBuffer;

// test/RobotStates: a robot standing still at `joints`, its racket at `racket_position` with the
// red face toward `racket_normal`, published every 4 ms from t = 0.
class RobotStates final : public Node {
 public:
  static constexpr Output<msg::RobotState> kOut{"robot_state", "robot states"};
  static NodeSpec spec() {
    return NodeSpec("test/RobotStates", "constant robot states at 250 Hz")
        .output(kOut)
        .param(ParamSpec::reals("joints", {0, 0, 0, 0, 0, 0}).size(6))
        .param(ParamSpec::reals("racket_position", {0, 0, 0}).size(3))
        .param(ParamSpec::reals("racket_normal", {0, 0, 1}).size(3))
        .param(ParamSpec::real("until", 1.0));
  }
  void configure(NodeContext& ctx) override {
    const auto& j = ctx.params().reals("joints");
    for (int i = 0; i < 6; ++i) state_.position[i] = j[static_cast<std::size_t>(i)];
    const auto& p = ctx.params().reals("racket_position");
    const auto& n = ctx.params().reals("racket_normal");
    state_.racket.position = Eigen::Vector3d(p[0], p[1], p[2]);
    state_.racket.orientation =
        Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), Eigen::Vector3d(n[0], n[1], n[2]).normalized());
    until_ = Time::from_seconds(ctx.params().real("until"));
    ctx.add_timer(Duration::milliseconds(4), [this, &ctx] {
      if (ctx.now() > until_) {
        ctx.finish();
        return;
      }
      ctx.publish(kOut, ctx.now(), state_);
    });
  }

 private:
  msg::RobotState state_;
  Time until_;
};

struct Registered {
  Registered() { registry().add<RobotStates>(); }
};
const Registered kRegistered;

// One ball-machine ball from t = 0.2 s seen by cam0 (window rig), 120 frames.
std::string camera_graph(const std::string& rig, const std::string& extra_params = "",
                         const std::string& extra = "", int frames = 120) {
  return R"(
settings: {clock: virtual, seed: 5, log_level: warn}
nodes:
  world: {type: sim/BallWorld, params: {source: ball_machine, balls: 1, first_ball_time: 0.2}}
  cam: {type: sim/Camera, params: {camera: cam0, rig: )" +
         rig + ", frames: " + std::to_string(frames) + R"(, background_samples: 1)" + extra_params + R"(}}
  frames: {type: test/Probe}
  truth: {type: test/Probe}
  world_truth: {type: test/Probe}
edges:
  - {from: world.truth, to: cam.truth}
  - {from: cam.frames, to: frames.in}
  - {from: cam.truth_pixels, to: truth.in}
  - {from: world.truth, to: world_truth.in}
)" + extra;
}

cv::Vec3b pixel_at(const msg::CameraFrame& f, double u, double v) {
  const int x = static_cast<int>(std::lround(u)), y = static_cast<int>(std::lround(v));
  const std::uint8_t* p = f.data->data() + static_cast<std::size_t>(y) * f.step + 3 * x;
  return cv::Vec3b(p[0], p[1], p[2]);
}

// World truth linearly interpolated at t (the world's 1 kHz samples).
std::optional<Eigen::Vector3d> world_position(const std::vector<const Delivery*>& truth, Time t) {
  for (std::size_t i = 1; i < truth.size(); ++i) {
    const Time a = truth[i - 1]->stamp, b = truth[i]->stamp;
    if (a <= t && t <= b && b > a) {
      const double s = (t - a).to_seconds() / (b - a).to_seconds();
      const auto& pa = truth[i - 1]->as<msg::BallState>().position;
      const auto& pb = truth[i]->as<msg::BallState>().position;
      return pa + s * (pb - pa);
    }
  }
  return std::nullopt;
}

TEST(SimCamera, FramesAreStampedAtMidExposureAndShowTheBallWhereTheTruthIs) {
  const std::string rig = write_window_rig("stamps");
  const RunResult r = bench().run_text(camera_graph(rig));
  ASSERT_TRUE(r.ok) << r.error;
  const auto frames = from("frames", "cam.frames");
  const auto truth = from("truth", "cam.truth_pixels");
  const auto world = from("world_truth", "world.truth");
  ASSERT_EQ(frames.size(), 120u);
  ASSERT_EQ(truth.size(), 120u);
  const domain::CameraModel cam = *window_rig().find("cam0");
  int visible = 0, orange = 0;
  for (std::size_t k = 0; k < frames.size(); ++k) {
    const auto& f = frames[k]->as<msg::CameraFrame>();
    // Stamp: exposure start k / 150 + half of the 2 ms exposure; published 4 ms after its end.
    const Time stamp = Time::from_seconds(k / 150.0 + 0.001);
    EXPECT_EQ(frames[k]->stamp, stamp) << k;
    EXPECT_EQ(frames[k]->at, Time::from_seconds(k / 150.0 + 0.002) + Duration::milliseconds(4)) << k;
    EXPECT_EQ(f.camera_id, "cam0");
    EXPECT_EQ(f.sequence, static_cast<std::int64_t>(k));
    EXPECT_EQ(f.width, 640);
    EXPECT_EQ(f.height, 512);
    EXPECT_EQ(f.step, 640 * 3);
    EXPECT_EQ(f.encoding, "bgr8");
    EXPECT_EQ(f.exposure, Duration::milliseconds(2));
    ASSERT_EQ(f.data->size(), 640u * 512u * 3u);
    const auto& t = truth[k]->as<msg::BallDetection>();
    EXPECT_EQ(truth[k]->stamp, stamp);
    EXPECT_EQ(t.frame_sequence, static_cast<std::int64_t>(k));
    if (stamp.to_seconds() < 0.2) EXPECT_FALSE(t.found) << k;  // before the launch
    if (!t.found) continue;
    ++visible;
    // The truth pixel is the projection of the world's ball at mid-exposure.
    const auto p = world_position(world, stamp);
    ASSERT_TRUE(p) << k;
    const auto px = cam.project(*p);
    ASSERT_TRUE(px);
    EXPECT_LT((*px - t.pixel).norm(), 0.01) << k;
    EXPECT_GT(t.radius_px, 3.0);
    EXPECT_LT(t.radius_px, 12.0);
    // ... and the image shows the orange ball there.
    const cv::Vec3b c = pixel_at(f, t.pixel.x(), t.pixel.y());
    if (c[2] > 120 && c[2] > c[0] + 60) ++orange;
  }
  EXPECT_GT(visible, 40);
  EXPECT_GE(orange, visible * 95 / 100);
  EXPECT_EQ(r.summary["cam"]["frames"], 120);
  EXPECT_EQ(r.summary["cam"]["late_frames"], 0);
}

TEST(SimCamera, TwoRunsGiveIdenticalFramesWithAndWithoutTheWorkerThread) {
  const std::string rig = write_window_rig("determinism");
  auto run = [&](bool thread) {
    // 60 frames: the ball is in flight from frame 30 on.
    const RunResult r =
        bench().run_text(camera_graph(rig, std::string(", render_thread: ") + (thread ? "true" : "false"), "", 60));
    EXPECT_TRUE(r.ok) << r.error;
    std::vector<std::vector<std::uint8_t>> out;
    for (const auto* d : from("frames", "cam.frames")) out.push_back(*d->as<msg::CameraFrame>().data);
    return out;
  };
  const auto a = run(true), b = run(true), c = run(false);
  ASSERT_EQ(a.size(), 60u);
  EXPECT_TRUE(a == b);
  EXPECT_TRUE(a == c);
  // The noise differs from frame to frame (a sensor, not a fixed pattern).
  EXPECT_FALSE(a[3] == a[4]);
}

TEST(SimCamera, BayerOutputIsTheRggbMosaic) {
  const std::string rig = write_window_rig("bayer");
  ASSERT_TRUE(bench().run_text(camera_graph(rig, ", noise: false")).ok);
  const auto bgr = from("frames", "cam.frames");
  std::vector<msg::CameraFrame> colour;
  for (const auto* d : bgr) colour.push_back(d->as<msg::CameraFrame>());
  const RunResult r = bench().run_text(camera_graph(rig, ", noise: false, bayer: true"));
  ASSERT_TRUE(r.ok) << r.error;
  const auto mosaic = from("frames", "cam.frames");
  ASSERT_EQ(mosaic.size(), colour.size());
  for (std::size_t k = 0; k < mosaic.size(); k += 17) {
    const auto& m = mosaic[k]->as<msg::CameraFrame>();
    EXPECT_EQ(m.encoding, "bayer_rggb8");
    EXPECT_EQ(m.step, 640);
    ASSERT_EQ(m.data->size(), 640u * 512u);
    // RGGB: (even, even) red, (even, odd) and (odd, even) green, (odd, odd) blue of the colour image.
    const auto& c = colour[k];
    for (int y = 100; y < 104; ++y)
      for (int x = 200; x < 204; ++x) {
        const int ch = (y % 2 == 0) ? (x % 2 == 0 ? 2 : 1) : (x % 2 == 0 ? 1 : 0);
        EXPECT_EQ((*m.data)[static_cast<std::size_t>(y) * 640 + x],
                  (*c.data)[static_cast<std::size_t>(y) * c.step + 3 * x + ch]);
      }
  }
}

// Pixels that differ by more than `threshold` in any channel.
int differing_pixels(const msg::CameraFrame& a, const msg::CameraFrame& b, int threshold = 12) {
  int n = 0;
  for (int y = 0; y < a.height; ++y)
    for (int x = 0; x < a.width; ++x) {
      const std::uint8_t* pa = a.data->data() + static_cast<std::size_t>(y) * a.step + 3 * x;
      const std::uint8_t* pb = b.data->data() + static_cast<std::size_t>(y) * b.step + 3 * x;
      for (int c = 0; c < 3; ++c)
        if (std::abs(pa[c] - pb[c]) > threshold) {
          ++n;
          break;
        }
    }
  return n;
}

TEST(SimCamera, DrawsTheRobotFromItsStateAndTheRacketAtItsPose) {
  // cam1 sees the robot's end of the table; its full image.
  const char* graph = R"(
settings: {clock: virtual, seed: 5, log_level: warn}
nodes:
  cam: {type: sim/Camera, params: {camera: cam1, frames: 3, background_samples: 1, shadows: false, noise: false, robot: ROBOT}}
  frames: {type: test/Probe}
EDGES_NODE
edges:
  - {from: cam.frames, to: frames.in}
EDGES
)";
  auto run = [&](const std::string& robot, bool state) {
    std::string g = graph;
    g.replace(g.find("ROBOT"), 5, robot);
    // Racket over the robot's half (away from the arm in cam1's view), red face toward cam1.
    const domain::CameraModel cam1 = *domain::default_camera_rig().find("cam1");
    const Eigen::Vector3d racket(0.8, 0.3, 0.3);
    const Eigen::Vector3d n = (cam1.camera_center() - racket).normalized();
    const std::string node = state ? "  robot: {type: test/RobotStates, params: {joints: [0.5, -1.2, 1.4, 0, 0.3, 0], "
                                     "racket_position: [0.8, 0.3, 0.3], racket_normal: [" +
                                         std::to_string(n.x()) + ", " + std::to_string(n.y()) + ", " +
                                         std::to_string(n.z()) + "], until: 0.05}}"
                                   : "";
    g.replace(g.find("EDGES_NODE"), 10, node);
    g.replace(g.find("EDGES\n"), 6, state ? "  - {from: robot.robot_state, to: cam.robot_state}\n" : "");
    const RunResult r = bench().run_text(g);
    EXPECT_TRUE(r.ok) << r.error;
    const auto f = from("frames", "cam.frames");
    EXPECT_EQ(f.size(), 3u);
    return f.empty() ? msg::CameraFrame{} : f.back()->as<msg::CameraFrame>();
  };
  const msg::CameraFrame none = run("none", false), rest = run("model", false), moved = run("model", true);
  ASSERT_TRUE(none.data && rest.data && moved.data);
  // The arm at its rest joints covers thousands of pixels of cam1; at other joints others.
  EXPECT_GT(differing_pixels(none, rest), 5000);
  EXPECT_GT(differing_pixels(rest, moved), 5000);
  // The racket of the robot state: its red face at the projection of its centre.
  const domain::CameraModel cam1 = *domain::default_camera_rig().find("cam1");
  const auto px = cam1.project(Eigen::Vector3d(0.8, 0.3, 0.3));
  ASSERT_TRUE(px);
  const cv::Vec3b c = pixel_at(moved, px->x(), px->y());
  EXPECT_GT(c[2], 90) << c;
  EXPECT_GT(c[2], c[1] + 50) << c;
  EXPECT_GT(c[2], c[0] + 50) << c;
  const cv::Vec3b before = pixel_at(none, px->x(), px->y());
  EXPECT_LT(before[2], 90) << before;  // the floor/table there without the racket
}

TEST(SimCamera, PlayerArmMovesAsADistractor) {
  const char* graph = R"(
settings: {clock: virtual, seed: 5, log_level: warn}
nodes:
  cam: {type: sim/Camera, params: {camera: cam0, frames: 40, background_samples: 1, shadows: false, noise: false, robot: none, player_arm: ARM}}
  frames: {type: test/Probe}
edges:
  - {from: cam.frames, to: frames.in}
)";
  for (const bool arm : {false, true}) {
    std::string g = graph;
    g.replace(g.find("ARM"), 3, arm ? "true" : "false");
    const RunResult r = bench().run_text(g);
    ASSERT_TRUE(r.ok) << r.error;
    const auto f = from("frames", "cam.frames");
    ASSERT_EQ(f.size(), 40u);
    // 0.2 s apart: a sixth of the swing period.
    const int changed = differing_pixels(f[0]->as<msg::CameraFrame>(), f[30]->as<msg::CameraFrame>());
    if (arm) {
      EXPECT_GT(changed, 300);
    } else {
      EXPECT_EQ(changed, 0);
    }
  }
}

TEST(SimCamera, WaitsForTruthCoveringTheExposureAndTimesOut) {
  const std::string rig = write_window_rig("wait");
  // Truth delayed by 30 ms on its way: frames wait for it (still see the ball) ...
  {
    std::string g = camera_graph(rig);
    g.replace(g.find("{from: world.truth, to: cam.truth}"), 34, "{from: world.truth, to: cam.truth, delay: 0.03}");
    const RunResult r = bench().run_text(g);
    ASSERT_TRUE(r.ok) << r.error;
    const auto frames = from("frames", "cam.frames");
    const auto truth = from("truth", "cam.truth_pixels");
    ASSERT_EQ(frames.size(), 120u);
    int found = 0;
    for (std::size_t k = 0; k < frames.size(); ++k) {
      const auto& t = truth[k]->as<msg::BallDetection>();
      found += t.found ? 1 : 0;
      // Published once the delayed truth covered its exposure end (30 ms + up to 1 ms of world update).
      if (frames[k]->stamp.to_seconds() > 0.25 && frames[k]->stamp.to_seconds() < 0.7) {
        EXPECT_GE(frames[k]->at, frames[k]->stamp + Duration::milliseconds(31)) << k;
        EXPECT_LE(frames[k]->at, frames[k]->stamp + Duration::milliseconds(32)) << k;
      }
    }
    EXPECT_GT(found, 40);
    EXPECT_EQ(r.summary["cam"]["late_frames"], 0);
  }
  // ... but never longer than input_timeout: truth 0.2 s late is too late.
  {
    std::string g = camera_graph(rig, ", input_timeout: 0.05");
    g.replace(g.find("{from: world.truth, to: cam.truth}"), 34, "{from: world.truth, to: cam.truth, delay: 0.2}");
    const RunResult r = bench().run_text(g);
    ASSERT_TRUE(r.ok) << r.error;
    const auto frames = from("frames", "cam.frames");
    ASSERT_EQ(frames.size(), 120u);
    for (const auto* f : frames) EXPECT_LE(f->at, f->stamp + Duration::milliseconds(52));
    EXPECT_GT(r.summary["cam"]["late_frames"].get<int>(), 10);
  }
}

TEST(SimCamera, RealTimeDropsFramesWhileTheRendererIsBehind) {
  // A full 1280 x 1024 camera in real time: its background set-up takes far longer than the
  // 6.7 ms frame period, so frames become ready while earlier ones wait for the renderer.
  const char* graph = R"(
settings: {clock: realtime, seed: 5, log_level: off}
nodes:
  cam: {type: sim/Camera, params: {camera: cam0, frames: 45, noise: false, robot: none, background_samples: 1, shadows: false, realtime_max_queue: QUEUE}}
  frames: {type: test/Probe}
edges:
  - {from: cam.frames, to: frames.in}
)";
  for (const int queue : {2, 0}) {
    std::string g = graph;
    g.replace(g.find("QUEUE"), 5, std::to_string(queue));
    const RunResult r = bench().run_text(g);
    ASSERT_TRUE(r.ok) << r.error;
    const int published = r.summary["cam"]["frames"].get<int>();
    const int dropped = r.summary["cam"]["dropped_frames"].get<int>();
    EXPECT_EQ(published + dropped, 45) << queue;
    EXPECT_EQ(static_cast<int>(from("frames", "cam.frames").size()), published);
    if (queue == 0) {
      EXPECT_EQ(dropped, 0);
    } else {
      EXPECT_GT(dropped, 0);
    }
    // Published frames keep their own sequence numbers and stamps, in order.
    std::int64_t last = -1;
    for (const auto* d : from("frames", "cam.frames")) {
      const auto& f = d->as<msg::CameraFrame>();
      EXPECT_GT(f.sequence, last);
      last = f.sequence;
      EXPECT_EQ(d->stamp, Time::from_seconds(f.sequence / 150.0 + 0.001));
    }
  }
}

std::string rig_error(const std::string& rig_text) {
  const auto dir = bench().temp_dir("bad_rig");
  const std::string path = (dir / "rig.yaml").string();
  write_file(path, rig_text);
  const RunResult r = bench().run_text(R"(
settings: {clock: virtual, log_level: off}
nodes:
  cam: {type: sim/Camera, params: {camera: cam0, rig: )" + path + R"(, frames: 1}}
)");
  EXPECT_FALSE(r.ok);
  return r.error;
}

TEST(SimCamera, BadCalibrationFilesFailAtStartNamingFileLineAndField) {
  const std::string good = domain::camera_rig_to_yaml(window_rig());
  // Singular camera matrix.
  {
    std::string t = good;
    const auto pos = t.find("fx: 1250");
    ASSERT_NE(pos, std::string::npos);
    t.replace(pos, 8, "fx: 0");
    const int line = static_cast<int>(std::count(t.begin(), t.begin() + static_cast<long>(pos), '\n')) + 1;
    const std::string e = rig_error(t);
    EXPECT_NE(e.find("rig.yaml:" + std::to_string(line) + ": field 'cameras[0].intrinsics.fx'"), std::string::npos) << e;
    EXPECT_NE(e.find("singular"), std::string::npos) << e;
    EXPECT_NE(e.find("cam"), std::string::npos) << e;  // the node
  }
  // A missing field.
  {
    std::string t = good;
    const auto pos = t.find("      cy:");
    t.erase(pos, t.find('\n', pos) - pos + 1);
    const std::string e = rig_error(t);
    EXPECT_NE(e.find("field 'cameras[0].intrinsics.cy': missing"), std::string::npos) << e;
    EXPECT_NE(e.find("rig.yaml:"), std::string::npos) << e;
  }
  // A camera the file does not have.
  {
    std::string t = good;
    for (std::string::size_type p; (p = t.find("\"cam0\"")) != std::string::npos;) t.replace(p, 6, "\"camX\"");
    const std::string e = rig_error(t);
    EXPECT_NE(e.find("no camera 'cam0'"), std::string::npos) << e;
    EXPECT_NE(e.find("camX"), std::string::npos) << e;
  }
  // No file at all.
  EXPECT_NE(rig_error("").find("rig.yaml"), std::string::npos);
}

// ---- the truth buffer ----------------------------------------------------------------------

using Sample = msg::BallState::Sample;
msg::BallState state(double x, double vx, std::int64_t flight, Sample sample = Sample::kGrid, std::string event = "") {
  msg::BallState s;
  s.valid = true;
  s.position = Eigen::Vector3d(x, 0, 0.3);
  s.velocity = Eigen::Vector3d(vx, 0, 0);
  s.flight = flight;
  s.sample = sample;
  s.event = std::move(event);
  return s;
}
Time ms(double v) { return Time::from_seconds(v / 1000.0); }

TEST(TruthBuffer, InterpolatesWithinAFlightAndNeverAcrossAJump) {
  TruthBuffer b;
  EXPECT_FALSE(b.at(ms(1)));
  ASSERT_EQ(b.push(state(2.0, -5, 1, Sample::kLaunch, "ball_machine"), ms(10)), TruthBuffer::Push::kAccepted);
  b.push(state(1.995, -5, 1), ms(11));
  b.push(state(1.99, -5, 1), ms(12));
  // Bounce at 12.5 ms: before/after pair with the same stamp, velocity jumps.
  b.push(state(1.9875, -5, 1, Sample::kBeforeContact, "bounce_robot_half"), ms(12.5));
  b.push(state(1.9875, -4, 1, Sample::kAfterContact, "bounce_robot_half"), ms(12.5));
  b.push(state(1.9855, -4, 1), ms(13));
  b.push(state(1.9815, -4, 1, Sample::kEnd, "floor"), ms(14));
  EXPECT_FALSE(b.at(ms(9)));  // before the launch
  ASSERT_TRUE(b.at(ms(10.5)));
  EXPECT_NEAR(b.at(ms(10.5))->state.position.x(), 1.9975, 1e-12);  // Hermite of a straight line
  EXPECT_EQ(b.at(ms(10.5))->flight, 1);
  // After the bounce: from the "after" sample, with its velocity.
  EXPECT_NEAR(b.at(ms(12.75))->state.position.x(), 1.9865, 1e-12);
  EXPECT_NEAR(b.at(ms(12.75))->state.velocity.x(), -4, 1e-12);
  EXPECT_NEAR(b.at(ms(12.25))->state.velocity.x(), -5, 1e-12);
  // Dead after the end sample.
  EXPECT_FALSE(b.at(ms(14)));
  EXPECT_FALSE(b.at(ms(20)));
  EXPECT_TRUE(b.covers(ms(14)));
  EXPECT_FALSE(b.covers(ms(14.1)));
  EXPECT_FALSE(b.in_play());
  // A new launch: no ball between the end and it.
  b.push(state(2.5, -6, 2, Sample::kLaunch, "ball_machine"), ms(30));
  EXPECT_FALSE(b.at(ms(25)));
  EXPECT_TRUE(b.in_play());
  // Past the newest sample: extrapolated, up to the limit.
  ASSERT_TRUE(b.at(ms(31), 0.005));
  EXPECT_NEAR(b.at(ms(31), 0.005)->state.position.x(), 2.494, 1e-12);
  EXPECT_TRUE(b.at(ms(31), 0.005)->extrapolated);
  EXPECT_FALSE(b.at(ms(40), 0.005));
  // Forgetting keeps the sample needed for later times.
  b.drop_before(ms(30.5));
  EXPECT_TRUE(b.at(ms(30.5)));
}

TEST(TruthBuffer, RefusesInvalidNonFiniteAndOutOfOrderSamples) {
  TruthBuffer b;
  msg::BallState bad = state(1, 1, 1);
  bad.valid = false;
  EXPECT_EQ(b.push(bad, ms(1)), TruthBuffer::Push::kInvalid);
  bad = state(1, 1, 1);
  bad.position.y() = std::nan("");
  EXPECT_EQ(b.push(bad, ms(1)), TruthBuffer::Push::kInvalid);
  bad = state(1, 1, 1);
  bad.spin.z() = INFINITY;
  EXPECT_EQ(b.push(bad, ms(1)), TruthBuffer::Push::kInvalid);
  EXPECT_TRUE(b.empty());
  EXPECT_EQ(b.push(state(1, 1, 1), ms(5)), TruthBuffer::Push::kAccepted);
  EXPECT_EQ(b.push(state(1, 1, 1), ms(4)), TruthBuffer::Push::kOutOfOrder);
  EXPECT_EQ(b.size(), 1u);
}

TEST(TruthBuffer, TableHidesBallsBelowItFromCeilingCameras) {
  using sim::nodes::camera::hidden_by_table;
  const Eigen::Vector3d cam(-1.6, 2.4, 1.99);
  EXPECT_TRUE(hidden_by_table(cam, Eigen::Vector3d(1.0, 0.0, -0.3)));
  EXPECT_FALSE(hidden_by_table(cam, Eigen::Vector3d(1.0, 0.0, 0.3)));    // above the table
  EXPECT_FALSE(hidden_by_table(cam, Eigen::Vector3d(-0.5, 0.0, -0.3)));  // below, but beside the table
}

}  // namespace
}  // namespace topspin::vision::test
