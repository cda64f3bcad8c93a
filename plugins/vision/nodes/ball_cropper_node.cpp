// vision/BallCropper — the spin camera's ball cut out of its frames: the input of the logo methods
// (vision/LogoDetector, vision/LogoCnn) and of vision/CropWriter (docs/spin.md).
//
//   consumes  frames : topspin.CameraFrame  one calibrated camera's frames (bgr8; bayer_rggb8 is
//                      demosaiced, mono8 expanded to grey BGR), in time order
//   produces  crops  : topspin.BallCrop     one per frame that shows the ball, stamp = the
//                      frame's; table_from_view from the calibration, ball centre and radius
//                      from the detection (the logo methods refit them)
//             timing : topspin.Scalar       compute time of each frame [s] (label: node name)
//   params    rig + camera (the calibration: image size, intrinsics, pose), crop_size,
//             crop_scale, difference_threshold, min_area, max_area, background_rate,
//             background_every, search_step
//
// Library: plugins/vision/logo/include/topspin/logo/ball_cropper.h (background difference, a
// virtual camera looking straight at the ball). Frames of another camera, bad frames (no pixels,
// a header that does not match the buffer, an unknown encoding, a size other than the
// calibration's) are skipped with a warning "camera overhead, frame 17: <problem>" (the first
// 20, then every 100th) and counted; so are frames without a ball (no warning: most frames of
// the spin camera show none). Summary: frames, crops, no_ball, bad_frames, time_ms_mean.
#include <chrono>
#include <cstring>
#include <memory>
#include <optional>
#include <string>

#include <topspin/messages.h>
#include <topspin/plugin.h>

#include "topspin/logo/ball_cropper.h"
#include "vision_node_util.h"

namespace topspin::vision::nodes {
namespace {

constexpr Input<msg::CameraFrame> kFrames{"frames", "Frames of the calibrated camera `camera`."};
constexpr Output<msg::BallCrop> kCrops{"crops", "The ball cut out of each frame that shows it."};
constexpr Output<Scalar> kTiming{"timing", "Compute time of each frame [s] (label: node name)."};

class BallCropperNode final : public Node {
 public:
  static NodeSpec spec() {
    const logo::BallCropperOptions d;
    return NodeSpec("vision/BallCropper",
                    "Cuts the ball out of a calibrated camera's frames (background difference, virtual camera "
                    "looking at the ball): the logo methods' crops.")
        .input(kFrames)
        .output(kCrops)
        .output(kTiming)
        .param(ParamSpec::path("rig", "").doc("Calibration YAML; empty: the built-in lab rig."))
        .param(ParamSpec::text("camera", "overhead").doc("The camera (id in the rig) whose frames arrive."))
        .param(ParamSpec::integer("crop_size", d.crop_size).range(16, 1024).unit("px").doc("Side of the square crop."))
        .param(ParamSpec::real("crop_scale", d.crop_scale)
                   .range(0.05, 20)
                   .doc("Focal length of the crop's virtual camera over the real camera's fx."))
        .param(ParamSpec::real("difference_threshold", d.difference_threshold)
                   .range(1, 254)
                   .unit("DN")
                   .doc("A pixel moves when its largest channel differs from the background by more."))
        .param(ParamSpec::integer("min_area", d.min_area).range(1, 10000000).unit("px^2").doc("Ball blob area, from ..."))
        .param(ParamSpec::integer("max_area", d.max_area).range(1, 10000000).unit("px^2").doc("... to."))
        .param(ParamSpec::real("background_rate", d.background_rate)
                   .range(0.001, 1)
                   .doc("Weight of a new frame in the running-mean background."))
        .param(ParamSpec::integer("background_every", d.background_every)
                   .range(1, 1000)
                   .doc("A frame is blended into the background every this many frames."))
        .param(ParamSpec::integer("search_step", d.search_step)
                   .range(1, 64)
                   .unit("px")
                   .doc("The whole-frame search looks at every this-many-th pixel in x and y."))
        .doc("See docs/spin.md.");
  }

  void configure(NodeContext& ctx) override {
    const Params& p = ctx.params();
    const std::string rig_path = p.text("rig");
    const domain::CameraRig rig = rig_from_param(rig_path);  // throws "path:line: field: problem"
    const std::string camera = p.text("camera");
    const domain::CameraModel* cam = rig.find(camera);
    if (!cam)
      throw std::runtime_error("no camera '" + camera + "' in " + (rig_path.empty() ? "the built-in rig" : rig_path));
    logo::BallCropperOptions o;
    o.crop_size = static_cast<int>(p.integer("crop_size"));
    o.crop_scale = p.real("crop_scale");
    o.difference_threshold = p.real("difference_threshold");
    o.min_area = static_cast<int>(p.integer("min_area"));
    o.max_area = static_cast<int>(p.integer("max_area"));
    o.background_rate = p.real("background_rate");
    o.background_every = static_cast<int>(p.integer("background_every"));
    o.search_step = static_cast<int>(p.integer("search_step"));
    cropper_.emplace(*cam, o);  // throws std::invalid_argument naming the problem
    ctx.on_packet(kFrames.name, [this, &ctx](const Packet& packet) {
      on_frame(ctx, packet.get<msg::CameraFrame>(), packet.stamp);
    });
  }

  void stop(NodeContext& ctx) override {
    ctx.report("frames", frames_);
    ctx.report("crops", crops_);
    ctx.report("no_ball", no_ball_);
    ctx.report("bad_frames", bad_);
    ctx.report("time_ms_mean", frames_ ? 1e3 * time_total_s_ / static_cast<double>(frames_) : 0.0);
  }

 private:
  void on_frame(NodeContext& ctx, const msg::CameraFrame& f, Time stamp) {
    ++frames_;
    const auto t0 = std::chrono::steady_clock::now();
    std::string problem = check_frame(f);
    if (problem.empty() && f.camera_id != cropper_->camera().id)
      problem = "not this node's camera '" + cropper_->camera().id + "'";
    if (problem.empty()) {
      const cv::Mat bgr = frame_to_bgr(f);
      const logo::CropResult r = cropper_->process(bgr, f.sequence);
      if (r.status == logo::CropStatus::kBadFrame) {
        problem = r.problem;  // the warning below names camera and frame the node way
      } else if (r.status == logo::CropStatus::kNoBall) {
        ++no_ball_;
      } else {
        publish_crop(ctx, f, stamp, r);
      }
    }
    if (!problem.empty()) {
      ++bad_;
      if (bad_ <= 20 || bad_ % 100 == 0)
        ctx.log().warn("{}: skipped: {} ({} bad frames so far)", frame_name(f), problem, bad_);
    }
    const double dt = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    time_total_s_ += dt;
    if (ctx.connected(kTiming.name)) ctx.publish(kTiming, stamp, Scalar{dt, ctx.name()});
  }

  void publish_crop(NodeContext& ctx, const msg::CameraFrame& f, Time stamp, const logo::CropResult& r) {
    msg::BallCrop c;
    c.camera_id = f.camera_id;
    c.frame_sequence = f.sequence;
    c.width = r.image.cols;
    c.height = r.image.rows;
    c.step = c.width * 3;
    c.encoding = "bgr8";
    c.exposure = f.exposure;
    c.origin_px = r.origin_px;
    c.ball_center_px = r.crop_center_px;
    c.ball_radius_px = r.crop_radius_px;
    c.table_from_view = r.table_from_view;
    auto bytes = std::make_shared<std::vector<std::uint8_t>>(static_cast<std::size_t>(c.step) * c.height);
    for (int y = 0; y < c.height; ++y)
      std::memcpy(bytes->data() + static_cast<std::size_t>(y) * c.step, r.image.ptr(y), static_cast<std::size_t>(c.step));
    c.data = std::move(bytes);
    ++crops_;
    ctx.publish(kCrops, stamp, std::move(c));
  }

  std::optional<logo::BallCropper> cropper_;
  std::uint64_t frames_ = 0, crops_ = 0, no_ball_ = 0, bad_ = 0;
  double time_total_s_ = 0;
};

}  // namespace

TOPSPIN_REGISTER_NODE(BallCropperNode);

}  // namespace topspin::vision::nodes
