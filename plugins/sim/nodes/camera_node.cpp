// sim/Camera — one rendered camera of the lab: the Embree renderer of
// plugins/vision/render (camera_renderer.h) driven by sim/BallWorld's truth.
//
//   consumes  truth        : topspin.BallState    optional: sim/BallWorld.truth (1 kHz + contact
//                                                  samples), interpolated to the exposure
//             robot_state  : topspin.RobotState   optional: the arm is drawn at its measured joints
//                                                  (robot model), the racket at its `racket` pose
//             racket       : topspin.RacketPose   optional: a racket without arm (e.g.
//                                                  sim/ScriptedRacket); at most one of the two
//   produces  frames       : topspin.CameraFrame  one per frame (bgr8, or bayer_rggb8), stamp =
//                                                  middle of the exposure
//             truth_pixels : topspin.BallDetection the renderer's ground truth of the same frame:
//                                                  found = ball visible (visible fraction >=
//                                                  truth_min_visible), pixel = projected centre
//                                                  at mid-exposure, score = visible fraction
//             timing       : topspin.Scalar       render time of each frame [s] (wall, on the
//                                                  worker thread; label: node name), e.g. for
//                                                  eval/PredictionEvaluator's timing table
//   params    camera, rig (calibration YAML; empty = the built-in default lab rig, which
//             graphs/vision_rig.yaml holds as a file), start_time, frames, latency, truth_wait,
//             input_timeout, bayer, noise levels, render quality, robot drawing, player arm
//             (moving distractor), render_thread, realtime_max_queue (real time: drop frames
//             while the renderer is behind); logo + the logo group (the printed logo, turned by
//             the truth's orientation: the spin camera), frames_without_ball (skip: only frames
//             that show the ball)
//
// One node renders one camera; a rig is one node per camera (graphs/sim_vision.yaml). Each node
// renders on its own worker thread, so the four cameras of the rig render in parallel in both
// clocks: in virtual time a frame's render starts when its inputs are complete and the frame is
// published `latency` after the end of its exposure (the executor blocks for the result only
// then, while the other cameras' renders run); in real time the frame is published as soon as
// it is rendered, but not before end of exposure + latency, and a frame that becomes ready while
// `realtime_max_queue` frames are still rendering is dropped (counted). The images do not depend on the
// threads (the noise of frame k is a function of the seed, the camera id and k): two virtual-time
// runs of the same graph give the same frames bit for bit.
//
// Timing: frame k is exposed over [t0, t0 + e] with t0 = start_time + k / fps (fps and exposure e
// from the calibration), stamped t0 + e / 2. The ball moves linearly over the exposure for the
// motion blur: centre = the truth at mid-exposure, velocity = chord of the truth from t0 to
// t0 + e. The frame waits for truth that covers its exposure (camera_node_common.h).
// Moving objects: the robot arm from the kinematic model (plugins/domain robot_model.h: a capsule
// per link between the link frames, racket at the tool frame; at `robot_joints` when no
// robot_state is connected), or just the racket from a racket input; the player's arm and racket
// at the opponent's end swinging periodically (player_* parameters) as a distractor.
// Bad input: truth and robot states that are invalid, non-finite or out of order are ignored with
// a warning and counted; a bad calibration file fails at start naming file, line and field.
#include <chrono>
#include <condition_variable>
#include <cstring>
#include <deque>
#include <functional>
#include <future>
#include <memory>
#include <mutex>
#include <numbers>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <topspin/messages.h>
#include <topspin/plugin.h>

#include "camera_node_common.h"

#ifdef TOPSPIN_SIM_HAS_RENDER

#include "topspin/domain/robot_model.h"
#include "topspin/domain_params/ball_logo_params.h"
#include "topspin/domain_params/table_params.h"
#include "topspin/vision/render/camera_renderer.h"
#include "topspin/vision/render/eval_set.h"
#include "topspin/vision/render/lab_scene.h"
#include "topspin/vision/render/scene_objects.h"

namespace topspin::sim::nodes {
namespace {

using namespace topspin::sim::nodes::camera;
namespace vr = topspin::vision::render;

constexpr Input<msg::BallState> kTruth{"truth", "True ball state (sim/BallWorld.truth).", true};
constexpr Input<msg::RobotState> kRobotState{"robot_state", "Robot joints and racket pose (drawn).", true};
constexpr Input<msg::RacketPose> kRacket{"racket", "A racket pose without arm (drawn).", true};
constexpr Output<msg::CameraFrame> kFrames{"frames", "Rendered frames; stamp = middle of the exposure."};
constexpr Output<msg::BallDetection> kTruthPixels{"truth_pixels",
                                                  "Ground truth of each frame: the ball's projected centre and visibility."};
constexpr Output<Scalar> kTiming{"timing", "Render time of each frame [s], on the worker thread (label: node name)."};

// KUKA's home position A2 = -90 deg, A3 = +90 deg with the wrist bent down by 30 deg: the racket
// stands above the robot's end of the table, its red face toward the opponent.
const std::vector<double> kDefaultRobotJoints{0.0, -1.5708, 1.5708, 0.0, 0.5236, 0.0};

// A single background thread that runs jobs in order.
class Worker {
 public:
  Worker() : thread_([this] { loop(); }) {}
  ~Worker() {
    {
      std::lock_guard lock(mutex_);
      stop_ = true;
    }
    cv_.notify_all();
    thread_.join();
  }
  Worker(const Worker&) = delete;
  Worker& operator=(const Worker&) = delete;
  template <class F>
  auto submit(F&& f) -> std::future<decltype(f())> {
    using R = decltype(f());
    auto task = std::make_shared<std::packaged_task<R()>>(std::forward<F>(f));
    std::future<R> fut = task->get_future();
    {
      std::lock_guard lock(mutex_);
      jobs_.emplace_back([task] { (*task)(); });
    }
    cv_.notify_one();
    return fut;
  }

 private:
  void loop() {
    for (;;) {
      std::function<void()> job;
      {
        std::unique_lock lock(mutex_);
        cv_.wait(lock, [this] { return stop_ || !jobs_.empty(); });
        if (stop_) return;  // pending jobs are abandoned (their futures report broken promises)
        job = std::move(jobs_.front());
        jobs_.pop_front();
      }
      job();
    }
  }
  std::mutex mutex_;
  std::condition_variable cv_;
  std::deque<std::function<void()>> jobs_;
  bool stop_ = false;
  std::thread thread_;
};

struct RenderOutput {
  msg::CameraFrame frame;
  std::optional<vr::BallTruth> truth;
  double render_ms = 0;
};

class CameraNode final : public Node {
 public:
  static NodeSpec spec() {
    const vr::RenderOptions r;
    const domain::RobotModelOptions robot = domain::kr6r900sixx_default_options();
    const Eigen::Vector3d base = robot.table_from_base.translation();
    // The parameters both camera nodes have first (CameraStream, camera_node_common.h), then this one's.
    NodeSpec s = add_params<CameraStream>(NodeSpec("sim/Camera",
                    "One rendered camera of the lab (Embree): ball with motion blur, robot, player's arm, noise, "
                    "optional Bayer; frames stamped at mid-exposure.")
        .input(kTruth)
        .input(kRobotState)
        .input(kRacket)
        .output(kFrames)
        .output(kTruthPixels)
        .output(kTiming))
        .param(ParamSpec::boolean("bayer", false).doc("Publish the RGGB Bayer mosaic (bayer_rggb8) instead of bgr8."))
        .param(ParamSpec::boolean("noise", true).doc("Add sensor noise (seeded by the node's seed, camera and frame)."))
        .param(ParamSpec::real("read_noise_dn", 1.5).unit("DN").range(0, 7).doc("Noise standard deviation at black."))
        .param(ParamSpec::real("shot_noise_at_white_dn", 2.5)
                   .unit("DN")
                   .range(0, 7)
                   .doc("Additional noise standard deviation at full white (affine in the value)."))
        .param(ParamSpec::integer("background_samples", r.background_samples_per_axis)
                   .range(1, 8)
                   .doc("n: n x n rays per pixel for the static background."))
        .param(ParamSpec::integer("ball_samples", r.ball_samples_per_axis)
                   .range(1, 16)
                   .doc("m: m x m sub-pixel rays per pixel of the ball (motion blur, anti-aliasing)."))
        .param(ParamSpec::boolean("shadows", r.shadows).doc("Shadow rays for the static background."))
        .param(ParamSpec::real("ball_radius", 0.02).unit("m").range(0.005, 0.1).doc("Ball radius (40 mm ball)."))
        .param(ParamSpec::boolean("logo", false)
                   .doc("Draw the ball's printed logo where the truth's orientation has turned it (the spin camera; "
                        "the corner cameras' 2 ms exposure blurs it into the ball)."))
        .param(ParamSpec::choice("frames_without_ball", "render", {"render", "skip"})
                   .doc("skip: render and publish only frame 0, the frames that show the ball and the one after each "
                        "pass (a fast spin camera in long runs: nothing else moves in its view)."))
        .param(ParamSpec::real("truth_min_visible", 0.5)
                   .range(0, 1)
                   .doc("truth_pixels.found when at least this fraction of the ball's image is visible."))
        .param(ParamSpec::choice("robot", "model", {"model", "none"})
                   .doc("Draw the robot arm from the kinematic model (KR6 R900 sixx), or not at all."))
        .param(ParamSpec::reals("robot_joints", kDefaultRobotJoints)
                   .size(6)
                   .unit("rad")
                   .range(-7, 7)
                   .doc("Joint angles the arm is drawn at while no robot_state is connected."))
        .param(ParamSpec::reals("robot_base", {base.x(), base.y(), base.z()})
                   .size(3)
                   .unit("m")
                   .range(-5, 5)
                   .doc("Robot base position in the table frame (axes parallel to the table's); the pedestal is drawn "
                        "under it."))
        .param(ParamSpec::boolean("player_arm", false)
                   .doc("Draw the player's arm and racket at the opponent's end, swinging (a moving distractor)."))
        .param(ParamSpec::reals("player_shoulder", {3.30, 0.45, 0.62})
                   .size(3)
                   .unit("m")
                   .range(-10, 10)
                   .doc("Shoulder of the player's racket arm."))
        .param(ParamSpec::reals("player_swing_center", {2.95, 0.30, 0.25})
                   .size(3)
                   .unit("m")
                   .range(-10, 10)
                   .doc("Centre of the racket's swing."))
        .param(ParamSpec::reals("player_swing_amplitude", {0.10, 0.30, 0.12})
                   .size(3)
                   .unit("m")
                   .range(0, 2)
                   .doc("Amplitude of the swing per axis: racket centre = centre + amplitude * sin(2 pi t / period)."))
        .param(ParamSpec::real("player_swing_period", 1.2).unit("s").range(0.1, 100).doc("Period of the swing."))
        .param(ParamSpec::reals("player_racket_normal", {-1.0, 0.0, 0.35})
                   .size(3)
                   .range(-1, 1)
                   .doc("Direction of the red face of the player's racket (normalised)."))
        .param(ParamSpec::boolean("render_thread", true)
                   .doc("Render on this node's own worker thread (cameras in parallel); false renders inside the "
                        "callback."))
        .param(ParamSpec::integer("setup_threads", 1)
                   .range(1, 64)
                   .doc("Threads for precomputing the rays and the static background at start."))
        .param(ParamSpec::integer("realtime_max_queue", 2)
                   .range(0, 1000)
                   .doc("Real time only: a frame whose inputs are complete while this many frames are still "
                        "rendering is dropped (counted in dropped_frames), as a camera driver drops frames its "
                        "host cannot take, so the latency stays bounded; 0 = never drop. Virtual time never drops."))
        .doc("One node per camera. Frame k is exposed from start_time + k / fps for the calibration's exposure "
             "and published latency after it (in real time: when rendered, not earlier). See docs/vision-nodes.md.");
    domain_params::add_ball_logo_params(s);
    domain_params::add_table_params(s, /*surface_z_supported=*/false);  // the rendered table and net
    s.rule([](const RuleContext& c) {
      if (c.connected(kRobotState.name) && c.connected(kRacket.name))
        throw std::invalid_argument("connect either robot_state or racket, not both");
    });
    s.rule([](const Params& p) {
      const auto& n = p.reals("player_racket_normal");
      if (Eigen::Vector3d(n[0], n[1], n[2]).norm() < 1e-6)
        throw std::invalid_argument("parameter 'player_racket_normal' must not be zero");
    });
    return s;
  }

  void configure(NodeContext& ctx) override {
    const Params& p = ctx.params();
    const CameraStream stream = params_as<CameraStream>(p);
    camera_ = camera_from_rig(stream.rig, stream.camera);
    if (p.boolean("logo")) logo_ = domain_params::ball_logo_from_params(p, ctx.name());
    skip_without_ball_ = p.text("frames_without_ball") == "skip";
    clock_ = FrameClock{stream.start_time, camera_.fps, camera_.exposure_s};
    max_frames_ = stream.frames;
    max_queue_ = static_cast<std::size_t>(p.integer("realtime_max_queue"));
    latency_ = Duration::seconds(stream.latency);
    truth_wait_ = Duration::seconds(stream.truth_wait);
    input_timeout_ = Duration::seconds(stream.input_timeout);
    truth_min_visible_ = p.real("truth_min_visible");
    ball_radius_ = p.real("ball_radius");
    truth_connected_ = ctx.connected(kTruth.name);
    robot_connected_ = ctx.connected(kRobotState.name) || ctx.connected(kRacket.name);
    draw_arm_ = p.text("robot") == "model" && !ctx.connected(kRacket.name);

    const auto& j = p.reals("robot_joints");
    for (int i = 0; i < 6; ++i) rest_joints_[i] = j[static_cast<std::size_t>(i)];
    const auto& b = p.reals("robot_base");
    domain::RobotModelOptions ro = domain::kr6r900sixx_default_options();
    ro.table_from_base.translation() = Eigen::Vector3d(b[0], b[1], b[2]);
    robot_model_.emplace(ro);

    player_ = p.boolean("player_arm");
    auto v3 = [&p](const char* name) {
      const auto& v = p.reals(name);
      return Eigen::Vector3d(v[0], v[1], v[2]);
    };
    player_shoulder_ = v3("player_shoulder");
    player_center_ = v3("player_swing_center");
    player_amplitude_ = v3("player_swing_amplitude");
    player_period_ = p.real("player_swing_period");
    player_normal_ = v3("player_racket_normal");
    player_normal_.normalize();  // not zero: a rule of the spec

    vr::LabOptions lab;
    {
      const domain::TableGeometry t = domain_params::table_from_params(p);
      lab.table.length = t.length;
      lab.table.width = t.width;
      lab.table.net_x = t.net_x;
      lab.table.net_height = t.net_height;
      lab.table.net_overhang = t.net_overhang;
    }
    const double floor_z = -lab.table.surface_height;
    if (p.text("robot") == "model" && b[2] > floor_z + 0.02) {
      lab.pedestal_center = Eigen::Vector3d(b[0], b[1], (floor_z + b[2]) / 2);
      lab.pedestal_half_extents = Eigen::Vector3d(0.16, 0.16, (b[2] - floor_z) / 2);
    } else {
      lab.robot_pedestal = false;
    }
    vr::RenderOptions ro2;
    ro2.background_samples_per_axis = static_cast<int>(p.integer("background_samples"));
    ro2.ball_samples_per_axis = static_cast<int>(p.integer("ball_samples"));
    ro2.shadows = p.boolean("shadows");
    ro2.bayer_rggb = p.boolean("bayer");
    ro2.noise.enabled = p.boolean("noise");
    ro2.noise.read_noise_dn = p.real("read_noise_dn");
    ro2.noise.shot_noise_at_white_dn = p.real("shot_noise_at_white_dn");
    ro2.noise.seed = ctx.seed();
    ro2.threads = static_cast<int>(p.integer("setup_threads"));
    if (const std::string problem = ro2.validate(); !problem.empty()) throw std::invalid_argument(problem);

    // The background is rendered at construction (the expensive part): on the worker thread, so
    // the cameras of a rig set up in parallel.
    auto build = [this, lab, ro2] {
      const auto t0 = std::chrono::steady_clock::now();
      lab_ = std::make_unique<vr::LabScene>(lab);
      renderer_ = std::make_unique<vr::CameraRenderer>(*lab_, camera_, ro2);
      setup_s_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    };
    if (p.boolean("render_thread")) {
      worker_ = std::make_unique<Worker>();
      setup_ = worker_->submit(build).share();
    } else {
      build();
    }

    ctx.on(kTruth, [this, &ctx](const msg::BallState& m, Time stamp) {
      const auto r = truth_.push(m, stamp);
      if (r != TruthBuffer::Push::kAccepted) {
        ++truth_ignored_;
        if (truth_ignored_ <= 3 || truth_ignored_ % 1000 == 0) {
          ctx.log().warn("camera {}: truth at {} ignored: {} ({} so far)", camera_.id, to_string(stamp),
                         r == TruthBuffer::Push::kInvalid ? "not valid or not finite" : "older than the previous",
                         truth_ignored_);
        }
      }
      make_ready_frames(ctx);
    });
    ctx.on(kRobotState, [this, &ctx](const msg::RobotState& s, Time stamp) {
      on_robot(ctx, stamp, s.position, s.racket.position, s.racket.orientation);
    });
    ctx.on(kRacket, [this, &ctx](const msg::RacketPose& r, Time stamp) {
      on_robot(ctx, stamp, rest_joints_, r.position, r.orientation);
    });
  }

  void start(NodeContext& ctx) override { schedule_exposure_end(ctx, 0); }

  void stop(NodeContext& ctx) override {
    // Let a render in flight finish before the worker is destroyed with the node.
    if (setup_.valid()) setup_.wait();
    for (auto& f : in_flight_)
      if (f.result.valid()) f.result.wait();
    ctx.report("camera", camera_.id);
    ctx.report("frames", published_);
    ctx.report("frames_with_ball", frames_with_ball_);
    ctx.report("frames_ball_visible", frames_visible_);
    ctx.report("late_frames", late_frames_);
    ctx.report("dropped_frames", dropped_frames_);
    if (skip_without_ball_) ctx.report("skipped_frames", skipped_frames_);
    ctx.report("truth_ignored", truth_ignored_);
    ctx.report("robot_ignored", robot_ignored_);
    ctx.report("setup_s", setup_s_);
    ctx.report("render_ms_mean", published_ ? render_ms_total_ / static_cast<double>(published_) : 0.0);
    ctx.report("render_ms_max", render_ms_max_);
    ctx.report("image", Json::array({camera_.width, camera_.height}));
  }

 private:
  struct InFlight {
    std::int64_t k = 0;
    Time publish_at;
    std::shared_future<RenderOutput> result;
  };

  void schedule_exposure_end(NodeContext& ctx, std::int64_t k) {
    if (max_frames_ > 0 && k >= max_frames_) return;
    ctx.call_at(std::max(ctx.now(), clock_.end(k)), [this, &ctx, k] {
      waiting_.push_back(k);
      const Time t1 = clock_.end(k);
      // Re-check when a frame without a ball in play may go, and when it must go anyway.
      if (truth_connected_) ctx.call_at(t1 + truth_wait_, [this, &ctx] { make_ready_frames(ctx); });
      if (truth_connected_ || robot_connected_)
        ctx.call_at(t1 + input_timeout_, [this, &ctx] { make_ready_frames(ctx); });
      make_ready_frames(ctx);
      schedule_exposure_end(ctx, k + 1);
    });
  }

  void on_robot(NodeContext& ctx, Time stamp, const Eigen::Matrix<double, 6, 1>& joints, const Eigen::Vector3d& pos,
                const Eigen::Quaterniond& q) {
    if (!robot_.push(stamp, joints, pos, q)) {
      ++robot_ignored_;
      if (robot_ignored_ <= 3 || robot_ignored_ % 1000 == 0) {
        ctx.log().warn("camera {}: robot state at {} ignored: not finite or out of order ({} so far)", camera_.id,
                       to_string(stamp), robot_ignored_);
      }
    }
    make_ready_frames(ctx);
  }

  bool ready(std::int64_t k, Time now, bool* late) const {
    const Time t1 = clock_.end(k), mid = clock_.stamp(k);
    const bool timed_out = now >= t1 + input_timeout_;
    *late = false;
    if (truth_connected_ && !truth_.covers(t1)) {
      const bool idle_ok = !truth_.in_play() && now >= t1 + truth_wait_;
      if (!idle_ok) {
        if (!timed_out) return false;
        *late = true;
      }
    }
    if (robot_connected_ && !robot_.covers(mid)) {
      if (!timed_out) return false;
      *late = true;
    }
    return true;
  }

  void make_ready_frames(NodeContext& ctx) {
    while (!waiting_.empty()) {
      bool late = false;
      const std::int64_t k = waiting_.front();
      if (!ready(k, ctx.now(), &late)) break;
      waiting_.pop_front();
      if (late) ++late_frames_;
      if (ctx.realtime() && max_queue_ > 0 && rendering() >= max_queue_) {
        drop_frame(ctx, k);
        continue;
      }
      if (skip_without_ball_) {
        const bool in_view = ball_in_view(k);
        const bool keep = k == 0 || in_view || previous_in_view_;
        previous_in_view_ = in_view;
        if (!keep) {
          ++skipped_frames_;
          if (truth_connected_) truth_.drop_before(clock_.start(k + 1));
          if (robot_connected_) robot_.drop_before(clock_.stamp(k + 1));
          continue;
        }
      }
      make_frame(ctx, k);
    }
  }

  // The ball (from the truth) is inside frame k's image, or within its radius of the border.
  bool ball_in_view(std::int64_t k) const {
    if (!truth_connected_) return false;
    const auto b = truth_.at(clock_.stamp(k));
    if (!b) return false;
    const Eigen::Vector3d pc = camera_.camera_from_table() * b->state.position;
    if (!(pc.z() > ball_radius_)) return false;
    const auto px = camera_.project(b->state.position);
    const double r = camera_.intrinsics.fx * ball_radius_ / pc.z();
    return px && px->x() > -r && px->y() > -r && px->x() < camera_.width + r && px->y() < camera_.height + r;
  }

  // Frames submitted to the worker and not rendered yet.
  std::size_t rendering() const {
    std::size_t n = 0;
    for (const auto& f : in_flight_)
      if (f.result.wait_for(std::chrono::seconds(0)) != std::future_status::ready) ++n;
    return n;
  }

  void drop_frame(NodeContext& ctx, std::int64_t k) {
    ++dropped_frames_;
    if (dropped_frames_ <= 3 || dropped_frames_ % 100 == 0) {
      ctx.log().warn("camera {}: frame {} dropped: {} frames still rendering ({} dropped so far)", camera_.id, k,
                     rendering(), dropped_frames_);
    }
    if (truth_connected_) truth_.drop_before(clock_.start(k + 1));
    if (robot_connected_) robot_.drop_before(clock_.stamp(k + 1));
  }

  vr::SceneObjects scene_at(std::int64_t k) {
    vr::SceneObjects objects;
    const Time t0 = clock_.start(k), t1 = clock_.end(k), mid = clock_.stamp(k);
    if (truth_connected_) {
      if (const auto b = truth_.at(mid)) {
        vr::BallObject ball;
        ball.position = b->state.position;
        ball.velocity = b->state.velocity;
        ball.time_s = mid.to_seconds();
        ball.radius = ball_radius_;
        const auto a = truth_.at(t0), c = truth_.at(t1);
        if (a && c && a->flight == c->flight && clock_.exposure > 0) {
          ball.velocity = (c->state.position - a->state.position) / (t1 - t0).to_seconds();
        }
        if (logo_ && b->orientation) {
          ball.logo = logo_;
          ball.orientation = *b->orientation;
          ball.angular_velocity = b->state.spin;
        }
        objects.ball = ball;
        ++frames_with_ball_;
      }
      truth_.drop_before(clock_.start(k + 1));
    }
    std::optional<RobotPose> pose;
    if (robot_connected_) {
      pose = robot_.at(mid);
      robot_.drop_before(clock_.stamp(k + 1));
    }
    if (draw_arm_) {
      const Eigen::Matrix<double, 6, 1> q = pose ? pose->joints : rest_joints_;
      add_arm(q, objects);
      if (!robot_connected_) {
        // No racket input: the racket sits on the tool frame of the drawn arm.
        const Eigen::Isometry3d tool = robot_model_->tool_in_table(q);
        vr::Racket racket;
        // Tool x = hitting-face normal (red), y/z in the blade: racket z = tool x.
        Eigen::Matrix3d r;
        r.col(0) = tool.linear().col(1);
        r.col(1) = tool.linear().col(2);
        r.col(2) = tool.linear().col(0);
        racket.pose.linear() = r;
        racket.pose.translation() = tool.translation();
        objects.rackets.push_back(racket);
      }
    }
    if (pose) {
      vr::Racket racket;
      racket.pose.linear() = pose->racket_orientation.toRotationMatrix();
      racket.pose.translation() = pose->racket_position;
      objects.rackets.push_back(racket);
    }
    if (player_) {
      const double phase = 2 * std::numbers::pi * mid.to_seconds() / player_period_;
      const Eigen::Vector3d c = player_center_ + player_amplitude_ * std::sin(phase);
      vr::add_player_arm(player_shoulder_, c, player_normal_, objects);
    }
    return objects;
  }

  void add_arm(const Eigen::Matrix<double, 6, 1>& q, vr::SceneObjects& out) const {
    const domain::LinkFrames f = robot_model_->link_frames_in_table(q);
    // Capsules between consecutive frame origins: A1 column, shoulder, upper arm, elbow, forearm,
    // wrist, racket adapter; radii of the KR6 R900 sixx's links (approximate).
    static constexpr double kRadius[7] = {0.10, 0.09, 0.07, 0.065, 0.055, 0.045, 0.02};
    for (int i = 0; i < 7; ++i) {
      vr::Capsule c;
      c.a = f[static_cast<std::size_t>(i)].translation();
      c.b = f[static_cast<std::size_t>(i) + 1].translation();
      if ((c.b - c.a).norm() < 1e-4) continue;
      c.radius = kRadius[i];
      c.albedo = (i == 0 || i == 6) ? vr::albedo::robot_dark() : vr::albedo::kuka_orange();
      c.group = vr::ObjectGroup::kRobot;
      out.capsules.push_back(c);
    }
  }

  RenderOutput render(std::int64_t k, const vr::SceneObjects& objects) {
    const auto t0 = std::chrono::steady_clock::now();
    vr::DynamicScene dynamic(*lab_, objects);
    vr::RenderedFrame rf = renderer_->render(dynamic, k, clock_.exposure_start(k));
    RenderOutput out;
    msg::CameraFrame& f = out.frame;
    f.camera_id = camera_.id;
    f.sequence = k;
    f.width = rf.image.cols;
    f.height = rf.image.rows;
    f.step = static_cast<int>(rf.image.cols * rf.image.elemSize());
    f.encoding = rf.bayer_rggb ? "bayer_rggb8" : "bgr8";
    f.exposure = Duration::seconds(camera_.exposure_s);
    auto bytes = std::make_shared<std::vector<std::uint8_t>>(static_cast<std::size_t>(f.step) * f.height);
    for (int y = 0; y < rf.image.rows; ++y)
      std::memcpy(bytes->data() + static_cast<std::size_t>(y) * f.step, rf.image.ptr(y), static_cast<std::size_t>(f.step));
    f.data = std::move(bytes);
    out.truth = rf.ball;
    out.render_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    return out;
  }

  void make_frame(NodeContext& ctx, std::int64_t k) {
    vr::SceneObjects objects = scene_at(k);
    InFlight f;
    f.k = k;
    f.publish_at = std::max(ctx.now(), clock_.end(k) + latency_);
    if (worker_) {
      f.result = worker_->submit([this, k, objects = std::move(objects)] {
        setup_.get();  // rethrows a failed setup
        return render(k, objects);
      }).share();
    } else {
      std::promise<RenderOutput> p;
      p.set_value(render(k, objects));
      f.result = p.get_future().share();
    }
    in_flight_.push_back(f);
    ctx.call_at(f.publish_at, [this, &ctx] { publish_due(ctx); });
  }

  void publish_due(NodeContext& ctx) {
    while (!in_flight_.empty() && in_flight_.front().publish_at <= ctx.now()) {
      InFlight& f = in_flight_.front();
      if (ctx.realtime() &&
          f.result.wait_for(std::chrono::seconds(0)) != std::future_status::ready) {
        // Real time: never block a framework worker; look again shortly.
        ctx.call_at(ctx.now() + Duration::microseconds(500), [this, &ctx] { publish_due(ctx); });
        return;
      }
      RenderOutput out = f.result.get();  // virtual time: wait for the render (rethrows its error)
      const std::int64_t k = f.k;
      in_flight_.pop_front();
      render_ms_total_ += out.render_ms;
      render_ms_max_ = std::max(render_ms_max_, out.render_ms);
      const Time stamp = clock_.stamp(k);
      msg::BallDetection truth;
      truth.camera_id = camera_.id;
      truth.frame_sequence = k;
      if (out.truth && out.truth->in_front && out.truth->visible_fraction >= truth_min_visible_ &&
          out.truth->pixel.allFinite()) {
        truth.found = true;
        truth.pixel = out.truth->pixel;
        truth.radius_px = out.truth->radius_px;
        truth.score = out.truth->visible_fraction;
        ++frames_visible_;
      }
      ctx.publish(kTruthPixels, stamp, std::move(truth));
      ctx.publish(kFrames, stamp, std::move(out.frame));
      if (ctx.connected(kTiming.name)) ctx.publish(kTiming, stamp, Scalar{out.render_ms / 1000.0, ctx.name()});
      ++published_;
    }
  }

  domain::CameraModel camera_;
  FrameClock clock_;
  std::int64_t max_frames_ = 0;
  Duration latency_{}, truth_wait_{}, input_timeout_{};
  double truth_min_visible_ = 0.5, ball_radius_ = 0.02;
  std::optional<domain::BallLogo> logo_;
  bool skip_without_ball_ = false, previous_in_view_ = false;
  std::uint64_t skipped_frames_ = 0;
  bool truth_connected_ = false, robot_connected_ = false, draw_arm_ = true;
  Eigen::Matrix<double, 6, 1> rest_joints_ = Eigen::Matrix<double, 6, 1>::Zero();
  std::optional<domain::RobotModel> robot_model_;
  bool player_ = false;
  Eigen::Vector3d player_shoulder_, player_center_, player_amplitude_, player_normal_;
  double player_period_ = 1.2;

  TruthBuffer truth_;
  RobotBuffer robot_;
  std::deque<std::int64_t> waiting_;   // exposed, waiting for their inputs
  std::deque<InFlight> in_flight_;     // rendering or rendered, not yet published

  std::unique_ptr<vr::LabScene> lab_;
  std::unique_ptr<vr::CameraRenderer> renderer_;
  std::shared_future<void> setup_;
  double setup_s_ = 0;
  // Declared last: destroyed first, so its thread stops before the renderer it uses goes.
  std::unique_ptr<Worker> worker_;

  std::uint64_t published_ = 0, frames_with_ball_ = 0, frames_visible_ = 0, late_frames_ = 0, dropped_frames_ = 0;
  std::size_t max_queue_ = 2;
  std::uint64_t truth_ignored_ = 0, robot_ignored_ = 0;
  double render_ms_total_ = 0, render_ms_max_ = 0;
};

}  // namespace

TOPSPIN_REGISTER_NODE(CameraNode);

}  // namespace topspin::sim::nodes

#endif  // TOPSPIN_SIM_HAS_RENDER
