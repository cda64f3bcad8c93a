// vision/Footage — real recordings of one camera as camera frames: a video file
// or an image folder read through OpenCV, so the detectors run on recordings exactly as on
// rendered frames.
//
//   produces  frames : topspin.CameraFrame  bgr8 (grey, BGRA and 16-bit input converted), one per
//                      readable frame, stamped with its timestamp, published at that time
//   params    camera, path, timestamps, fps, start_time, exposure, rig, on_bad_frame,
//             max_decode_failures, time_origin
//
// Library: plugins/vision/lib/include/topspin/vision/footage_source.h. Timestamps come from a CSV
// file (`t` or `frame,t` per line, seconds, strictly increasing) or a fixed rate (`fps`; 0 = the
// calibration's rate when `rig` is set, else the video container's). With `rig`, the camera's
// image size is checked and its exposure stamped on the frames. Run time of frame i: its
// timestamp - the first frame's + start_time (time_origin = first), or the timestamp itself +
// start_time (time_origin = file). The node reads one frame ahead: frame i + 1 is decoded when
// frame i is published.
// Bad input: a path that does not exist, a video that cannot be opened, a folder without images,
// a bad timestamp file fail at start naming camera and file. An empty or corrupt frame or one
// whose size does not match the calibration is a logged skip ("camera cam1, frame 4 (f004.png):
// size 64x40 does not match the calibration's 64x48") with on_bad_frame = skip, or stops the run
// with that message with on_bad_frame = error; so is a frame without a timestamp.
#include <cstring>
#include <memory>
#include <optional>
#include <string>

#include <topspin/messages.h>
#include <topspin/plugin.h>

#include "topspin/vision/footage_source.h"
#include "vision_node_util.h"

namespace topspin::vision::nodes {
namespace {

constexpr Output<msg::CameraFrame> kFrames{"frames", "Frames of the recording (bgr8)."};

class FootageNode final : public Node {
 public:
  static NodeSpec spec() {
    const FootageOptions d;
    return NodeSpec("vision/Footage", "Source: a video file or an image folder of one camera as camera frames.")
        .output(kFrames)
        .param(ParamSpec::text("camera", "cam0").doc("Camera id stamped on the frames (and looked up in `rig`)."))
        .param(ParamSpec::path("path").required().must_exist().doc("Video file, or a folder of images (file-name order)."))
        .param(ParamSpec::path("timestamps", "")
                   .doc("Optional CSV of frame times (`t` or `frame,t`, seconds); empty: a fixed rate."))
        .param(ParamSpec::real("fps", 0.0)
                   .unit("Hz")
                   .range(0, 100000)
                   .doc("Fixed frame rate without a timestamp file; 0: the calibration's (with rig), else the video's."))
        .param(ParamSpec::real("start_time", 0.0).unit("s").range(0, 1e9).doc("Run time of the time origin."))
        .param(ParamSpec::real("exposure", d.exposure_s)
                   .unit("s")
                   .range(0, 10)
                   .doc("Exposure time stamped on the frames (the calibration's when rig is set)."))
        .param(ParamSpec::path("rig", "")
                   .doc("Calibration YAML: the camera's image size is checked, its fps and exposure used. Empty: no "
                        "check."))
        .param(ParamSpec::choice("on_bad_frame", "skip", {"skip", "error"})
                   .doc("A bad frame (unreadable, wrong size) is skipped with a warning, or stops the run."))
        .param(ParamSpec::integer("max_decode_failures", d.max_consecutive_decode_failures)
                   .range(1, 1000000)
                   .doc("Video: this many consecutive undecodable frames end the source with an error."))
        .param(ParamSpec::choice("time_origin", "first", {"first", "file"})
                   .doc("first: the first frame is published at start_time; file: at its own timestamp + start_time."))
        .param(ParamSpec::integer("frames", 0).min(0).doc("Publish at most this many frames; 0 = all."))
        .doc("See docs/vision-nodes.md.");
  }

  void configure(NodeContext& ctx) override {
    const Params& p = ctx.params();
    FootageOptions o;
    const std::string camera = p.text("camera");
    if (!p.text("rig").empty()) {
      const domain::CameraRig rig = rig_from_param(p.text("rig"));
      const domain::CameraModel* cam = rig.find(camera);
      if (!cam) throw std::runtime_error(p.text("rig") + ": no camera '" + camera + "'");
      o = footage_options_for(*cam, p.text("path"));
    } else {
      o.camera_id = camera;
      o.path = p.text("path");
      o.exposure_s = p.real("exposure");
    }
    if (p.real("fps") > 0) o.fps = p.real("fps");
    o.timestamps_csv = p.text("timestamps");
    o.on_bad_frame = p.text("on_bad_frame") == "error" ? FootageOptions::BadFrame::kError : FootageOptions::BadFrame::kSkip;
    o.max_consecutive_decode_failures = static_cast<int>(p.integer("max_decode_failures"));
    o.start_time_s = 0;
    source_.emplace(o);  // throws, naming camera and path
    start_ = p.real("start_time");
    rebase_ = p.text("time_origin") == "first";
    max_frames_ = p.integer("frames");
  }

  void start(NodeContext& ctx) override { read_and_schedule(ctx); }

  void stop(NodeContext& ctx) override {
    ctx.report("frames", published_);
    ctx.report("skipped", skipped_);
    ctx.report("frame_count", source_ ? source_->frame_count() : -1);
  }

 private:
  void read_and_schedule(NodeContext& ctx) {
    if (max_frames_ > 0 && published_ >= static_cast<std::uint64_t>(max_frames_)) {
      ctx.finish();
      return;
    }
    for (;;) {
      FootageResult r = source_->next();
      if (r.status == FootageStatus::kEnd) {
        ctx.finish();
        return;
      }
      if (r.status == FootageStatus::kError) throw std::runtime_error(r.message);
      if (r.status == FootageStatus::kSkipped) {
        ++skipped_;
        ctx.log().warn("skipped: {} ({} so far)", r.message, skipped_);
        continue;
      }
      FootageFrame& f = r.frame;
      if (!origin_) origin_ = rebase_ ? f.t : 0.0;
      const double t = f.t - *origin_ + start_;
      if (!(t >= 0) || t > 1e9) {
        throw std::runtime_error("camera " + f.camera_id + ", frame " + std::to_string(f.index) + " (" + f.name +
                                 "): time " + std::to_string(f.t) + " s lies before the run's start (use time_origin: first)");
      }
      Time stamp = Time::from_seconds(t);
      if (have_last_ && stamp <= last_) {
        throw std::runtime_error("camera " + f.camera_id + ", frame " + std::to_string(f.index) + " (" + f.name +
                                 "): timestamp does not increase");
      }
      msg::CameraFrame m;
      m.camera_id = f.camera_id;
      m.sequence = f.index;
      m.width = f.bgr.cols;
      m.height = f.bgr.rows;
      m.step = m.width * 3;
      m.encoding = "bgr8";
      m.exposure = Duration::seconds(f.exposure_s);
      auto bytes = std::make_shared<std::vector<std::uint8_t>>(static_cast<std::size_t>(m.step) * m.height);
      for (int y = 0; y < m.height; ++y)
        std::memcpy(bytes->data() + static_cast<std::size_t>(y) * m.step, f.bgr.ptr(y), static_cast<std::size_t>(m.step));
      m.data = std::move(bytes);
      have_last_ = true;
      last_ = stamp;
      ctx.call_at(std::max(ctx.now(), stamp), [this, &ctx, stamp, m = std::move(m)]() mutable {
        ctx.publish(kFrames, stamp, std::move(m));
        ++published_;
        read_and_schedule(ctx);
      });
      return;
    }
  }

  std::optional<FootageSource> source_;
  double start_ = 0;
  bool rebase_ = true;
  std::optional<double> origin_;
  std::int64_t max_frames_ = 0;
  bool have_last_ = false;
  Time last_;
  std::uint64_t published_ = 0, skipped_ = 0;
};

}  // namespace

TOPSPIN_REGISTER_NODE(FootageNode);

}  // namespace topspin::vision::nodes
