// sim/PixelCamera — a camera without image formation or image processing: the
// true ball centre projected with the calibration, plus what a detector does to it (Gaussian
// pixel noise, missed detections, false detections), as topspin.BallDetection. For experiments
// that skip rendering and detection (triangulation and estimator studies, fast graph tests).
// Library: plugins/vision/render/include/topspin/vision/render/pixel_camera.h.
//
//   consumes  truth        : topspin.BallState      sim/BallWorld.truth, interpolated to the
//                                                    middle of each exposure
//   produces  detections   : topspin.BallDetection  one per frame, found or not (so a
//                                                    synchroniser never waits); stamp = middle of
//                                                    the exposure; score 1, radius = projected
//                                                    ball radius
//             truth_pixels : topspin.BallDetection  the noise-free projection of the same frame
//                                                    (found = the ball is in the image and not
//                                                    below the table)
//   params    camera, rig, start_time, frames, latency, truth_wait, input_timeout,
//             pixel_noise_sigma, miss_probability, false_detection_probability, border,
//             ball_radius, table_occludes
//
// Defaults follow the dissertation's Table 4.1 for the updated detector (recall 92.8 %,
// precision 100 %, centre error 1.53 px): sigma 0.5 px per axis, 5 % misses, 0.2 % false
// detections at a uniformly random pixel. A frame's outcome is a function of (node seed, camera
// id, frame index) only. The frame timing and the wait for truth are sim/Camera's
// (camera_node_common.h). Occlusion: without an image, only the table top is known to hide the
// ball (`table_occludes`: the line of sight passes through the playing surface).
#include <cmath>
#include <deque>
#include <optional>
#include <string>

#include <topspin/messages.h>
#include <topspin/plugin.h>

#include "camera_node_common.h"

#ifdef TOPSPIN_SIM_HAS_RENDER

#include "topspin/vision/render/pixel_camera.h"

namespace topspin::sim::nodes {
namespace {

using namespace topspin::sim::nodes::camera;
namespace vr = topspin::vision::render;

constexpr Input<msg::BallState> kTruth{"truth", "True ball state (sim/BallWorld.truth)."};
constexpr Output<msg::BallDetection> kDetections{"detections", "One detection per frame (found or not)."};
constexpr Output<msg::BallDetection> kTruthPixels{"truth_pixels", "Noise-free projection of the true ball."};

class PixelCameraNode final : public Node {
 public:
  static NodeSpec spec() {
    const vr::PixelCameraOptions d;
    // The parameters both camera nodes have first (CameraStream, camera_node_common.h), then this one's.
    return add_params<CameraStream>(NodeSpec("sim/PixelCamera",
                    "True ball centre projected with pixel noise, misses and false detections -> BallDetection "
                    "(no rendering, no image processing).")
        .input(kTruth)
        .output(kDetections)
        .output(kTruthPixels))
        .param(ParamSpec::real("pixel_noise_sigma", d.pixel_noise_sigma_px)
                   .unit("px")
                   .range(0, 100)
                   .doc("Standard deviation of the pixel noise, per image axis."))
        .param(ParamSpec::real("miss_probability", d.miss_probability)
                   .range(0, 1)
                   .doc("Probability that a visible ball is not detected."))
        .param(ParamSpec::real("false_detection_probability", d.false_detection_probability)
                   .range(0, 1)
                   .doc("Probability per frame of a detection at a uniformly random pixel (replaces the true one)."))
        .param(ParamSpec::real("border", d.border_px)
                   .unit("px")
                   .range(0, 1000)
                   .doc("A ball projected closer than this to the image border is not detected."))
        .param(ParamSpec::real("ball_radius", 0.02).unit("m").range(0.005, 0.1).doc("Ball radius (for radius_px)."))
        .param(ParamSpec::boolean("table_occludes", true)
                   .doc("A ball whose line of sight passes through the table top is not seen."))
        .doc("One node per camera; frame timing as sim/Camera. See docs/vision-nodes.md.");
  }

  void configure(NodeContext& ctx) override {
    const Params& p = ctx.params();
    const CameraStream stream = params_as<CameraStream>(p);
    const domain::CameraModel cam = camera_from_rig(stream.rig, stream.camera);
    clock_ = FrameClock{stream.start_time, cam.fps, cam.exposure_s};
    max_frames_ = stream.frames;
    latency_ = Duration::seconds(stream.latency);
    truth_wait_ = Duration::seconds(stream.truth_wait);
    input_timeout_ = Duration::seconds(stream.input_timeout);
    ball_radius_ = p.real("ball_radius");
    table_occludes_ = p.boolean("table_occludes");
    vr::PixelCameraOptions o;
    o.pixel_noise_sigma_px = p.real("pixel_noise_sigma");
    o.miss_probability = p.real("miss_probability");
    o.false_detection_probability = p.real("false_detection_probability");
    o.border_px = p.real("border");
    o.seed = ctx.seed();
    camera_.emplace(cam, o);
    ctx.on(kTruth, [this, &ctx](const msg::BallState& m, Time stamp) {
      const auto r = truth_.push(m, stamp);
      if (r != TruthBuffer::Push::kAccepted) {
        ++truth_ignored_;
        if (truth_ignored_ <= 3 || truth_ignored_ % 1000 == 0) {
          ctx.log().warn("camera {}: truth at {} ignored: {} ({} so far)", camera_->camera().id, to_string(stamp),
                         r == TruthBuffer::Push::kInvalid ? "not valid or not finite" : "older than the previous",
                         truth_ignored_);
        }
      }
      decide_ready_frames(ctx);
    });
  }

  void start(NodeContext& ctx) override { schedule_exposure_end(ctx, 0); }

  void stop(NodeContext& ctx) override {
    ctx.report("camera", camera_->camera().id);
    ctx.report("frames", frames_);
    ctx.report("found", found_);
    ctx.report("false_detections", false_detections_);
    ctx.report("late_frames", late_frames_);
    ctx.report("truth_ignored", truth_ignored_);
  }

 private:
  void schedule_exposure_end(NodeContext& ctx, std::int64_t k) {
    if (max_frames_ > 0 && k >= max_frames_) return;
    ctx.call_at(std::max(ctx.now(), clock_.end(k)), [this, &ctx, k] {
      waiting_.push_back(k);
      const Time t1 = clock_.end(k);
      ctx.call_at(t1 + truth_wait_, [this, &ctx] { decide_ready_frames(ctx); });
      ctx.call_at(t1 + input_timeout_, [this, &ctx] { decide_ready_frames(ctx); });
      decide_ready_frames(ctx);
      schedule_exposure_end(ctx, k + 1);
    });
  }

  void decide_ready_frames(NodeContext& ctx) {
    while (!waiting_.empty()) {
      const std::int64_t k = waiting_.front();
      const Time t1 = clock_.end(k);
      const bool covered = truth_.covers(t1);
      const bool idle = !truth_.in_play() && ctx.now() >= t1 + truth_wait_;
      const bool timed_out = ctx.now() >= t1 + input_timeout_;
      if (!covered && !idle && !timed_out) break;
      if (!covered && !idle) ++late_frames_;
      waiting_.pop_front();
      decide(ctx, k);
    }
  }

  void decide(NodeContext& ctx, std::int64_t k) {
    const Time mid = clock_.stamp(k);
    const auto ball = truth_.at(mid);
    truth_.drop_before(clock_.start(k + 1));
    const domain::CameraModel& cam = camera_->camera();
    std::optional<Eigen::Vector3d> position;
    bool visible = true;
    if (ball) {
      position = ball->state.position;
      if (table_occludes_ && hidden_by_table(cam.camera_center(), *position)) visible = false;
    }
    msg::BallDetection det, truth;
    det.camera_id = truth.camera_id = cam.id;
    det.frame_sequence = truth.frame_sequence = k;
    double radius_px = 0;
    if (position) {
      const Eigen::Vector3d pc = cam.camera_from_table() * *position;
      if (pc.z() > 0) radius_px = cam.intrinsics.fx * ball_radius_ / pc.z();
      if (const auto px = cam.project(*position); px && visible && cam.in_image(*px)) {
        truth.found = true;
        truth.pixel = *px;
        truth.radius_px = radius_px;
        truth.score = 1;
      }
    }
    if (const auto d = camera_->observe(k, mid.to_seconds(), position, visible)) {
      det.found = true;
      det.pixel = d->pixel;
      det.radius_px = d->false_detection ? cam.intrinsics.fx * ball_radius_ / 4.0 : radius_px;
      det.score = 1;
      ++found_;
      if (d->false_detection) ++false_detections_;
    }
    ++frames_;
    const Time when = std::max(ctx.now(), clock_.end(k) + latency_);
    ctx.call_at(when, [this, &ctx, mid, det = std::move(det), truth = std::move(truth)]() mutable {
      ctx.publish(kTruthPixels, mid, std::move(truth));
      ctx.publish(kDetections, mid, std::move(det));
    });
  }

  std::optional<vr::PixelCamera> camera_;
  FrameClock clock_;
  std::int64_t max_frames_ = 0;
  Duration latency_{}, truth_wait_{}, input_timeout_{};
  double ball_radius_ = 0.02;
  bool table_occludes_ = true;
  TruthBuffer truth_;
  std::deque<std::int64_t> waiting_;
  std::uint64_t frames_ = 0, found_ = 0, false_detections_ = 0, late_frames_ = 0, truth_ignored_ = 0;
};

}  // namespace

TOPSPIN_REGISTER_NODE(PixelCameraNode);

}  // namespace topspin::sim::nodes

#endif  // TOPSPIN_SIM_HAS_RENDER
