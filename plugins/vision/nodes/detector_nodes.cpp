// vision/Detector2018 and vision/DetectorUpdated — the two published ball detectors as nodes
//: camera frames in, one 2D ball detection per frame out.
//
//   consumes  frames     : topspin.CameraFrame    fan-in: frames of one or several cameras
//                                                  (bgr8; bayer_rggb8 and mono8 are converted)
//   produces  detections : topspin.BallDetection  one per frame, found or not (warm-up frames,
//                                                  frames without a ball and bad frames give
//                                                  found = false), stamp = the frame's stamp
//             timing     : topspin.Scalar         compute time of each frame [s] (label: node
//                                                  name), for eval/PredictionEvaluator's timing
//   params    rig (expected image size per camera), frame_gap, use_roi, roi_* (ROI tracking),
//             and every threshold of the pipeline (below)
//
// Algorithms: plugins/vision/lib — detector_2018.h (Tebbe et al. 2018, dissertation Appendix A
// section 2.1: HSV difference to frame n-7, colour threshold, AND, shape filter eq. 2, largest
// area) and detector_red_difference.h (dissertation section 3.1, Algorithm 1: red-channel difference,
// threshold, ranking of seven blob properties, minimal enclosing circle; plus our colour split of
// merged blobs, `split`), both with the 160 x 160 ROI tracking of section 3.1 (roi_tracker.h).
// docs/vision-detection.md has their evaluation (Table 4.1 analogue).
//
// State per camera: each camera id gets its own detector (frame history and ROI track), created
// at its first frame, so one node can serve a whole rig (fan-in) or one camera per node (as
// graphs/sim_vision.yaml does, to feed core/Synchronizer one input per camera). Frames are
// wrapped without copying; the node keeps the last frame_gap + 1 pixel buffers of a camera alive
// because the detector compares with frame n - frame_gap.
// Bad frames (no pixels, a header that does not match the buffer, an unknown encoding, a size
// that differs from the calibration or from the camera's earlier frames, a stamp that does not
// increase) are skipped with a warning "camera cam1, frame 17: <problem>" (the first 20, then
// every 100th) and still answered with a found = false detection, so a synchroniser never waits.
#include <algorithm>
#include <chrono>
#include <deque>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <topspin/messages.h>
#include <topspin/plugin.h>

#include "topspin/vision/detector_2018.h"
#include "topspin/vision/detector_red_difference.h"
#include "vision_node_util.h"

namespace topspin::vision::nodes {
namespace {

constexpr Output<msg::BallDetection> kDetections{"detections", "One detection per frame (found or not)."};
constexpr Output<Scalar> kTiming{"timing", "Compute time of each frame [s] (label: node name)."};

PortSpec frames_input() {
  PortSpec p{"frames", std::string(msg::CameraFrame::kTypeName), "Camera frames (one or several cameras)."};
  p.fan_in = true;
  return p;
}

ParamSpec rank_param(const std::string& name, const RankRange& r, const std::string& unit, const std::string& what) {
  return ParamSpec::reals(name, {r.zero_low, r.ideal_low, r.ideal_high, r.zero_high})
      .size(4)
      .unit(unit)
      .doc("Rank of " + what + ": [zero_low, ideal_low, ideal_high, zero_high], 1 inside the ideal range, falling "
           "linearly to 0 at the zero limits.");
}

RankRange rank_of(const Params& p, const std::string& name) {
  const auto& v = p.reals(name);
  RankRange r{v[0], v[1], v[2], v[3]};
  if (!r.valid()) {
    throw std::invalid_argument("parameter '" + name + "': needs zero_low <= ideal_low <= ideal_high <= zero_high");
  }
  return r;
}

// Parameters of the frame history and ROI tracking (detector.h, roi_tracker.h).
void add_common_params(NodeSpec& s) {
  const DetectorCommonOptions c;
  s.param(ParamSpec::path("rig", "")
              .doc("Calibration YAML: a frame whose size differs from its camera's calibration is skipped. Empty: "
                   "the size of each camera's first frame is expected."))
      .param(ParamSpec::integer("frame_gap", c.frame_gap)
                 .range(1, 100)
                 .doc("Frame n is compared with frame n - frame_gap (7: Appendix A section 2.1)."))
      .param(ParamSpec::boolean("use_roi", c.use_roi)
                 .doc("Search a window around the position predicted from earlier detections first (section 3.1)."))
      .param(ParamSpec::boolean("retry_full_frame_on_roi_miss", c.retry_full_frame_on_roi_miss)
                 .doc("If the window holds no ball, search the whole image in the same frame."))
      .param(ParamSpec::integer("roi_width", c.roi.roi_width).range(16, 4096).unit("px").doc("Search window width."))
      .param(ParamSpec::integer("roi_height", c.roi.roi_height).range(16, 4096).unit("px").doc("Search window height."))
      .param(ParamSpec::choice("roi_motion", "constant_acceleration", {"constant_acceleration", "constant_velocity"})
                 .doc("Extrapolation of the ball's image: parabola through the last three detections, or constant "
                      "velocity from the last two."))
      .param(ParamSpec::integer("roi_max_missed_frames", c.roi.max_missed_frames)
                 .range(0, 1000)
                 .doc("After this many frames without a detection the track is dropped (whole image)."))
      .param(ParamSpec::real("roi_max_track_gap", c.roi.max_track_gap_s)
                 .unit("s")
                 .positive()
                 .max(10)
                 .doc("Detections older than this are not used for the prediction."))
      .param(ParamSpec::real("roi_outside_margin", c.roi.outside_margin_px)
                 .unit("px")
                 .range(0, 10000)
                 .doc("A prediction up to this far outside the image still gives a (clamped) window."));
}

DetectorCommonOptions common_from(const Params& p) {
  DetectorCommonOptions c;
  c.frame_gap = static_cast<int>(p.integer("frame_gap"));
  c.use_roi = p.boolean("use_roi");
  c.retry_full_frame_on_roi_miss = p.boolean("retry_full_frame_on_roi_miss");
  c.roi.roi_width = static_cast<int>(p.integer("roi_width"));
  c.roi.roi_height = static_cast<int>(p.integer("roi_height"));
  c.roi.motion = p.text("roi_motion") == "constant_velocity" ? RoiMotionModel::kConstantVelocity
                                                             : RoiMotionModel::kConstantAcceleration;
  c.roi.max_missed_frames = static_cast<int>(p.integer("roi_max_missed_frames"));
  c.roi.max_track_gap_s = p.real("roi_max_track_gap");
  c.roi.outside_margin_px = p.real("roi_outside_margin");
  c.copy_frames = false;  // the node keeps the message buffers alive instead
  return c;
}

// The node logic shared by both pipelines; `Derived` provides spec_params(), make_factory().
class DetectorNodeBase : public Node {
 public:
  using Factory = std::function<std::unique_ptr<BallDetector>(const std::string& camera, DetectorCommonOptions)>;

  void configure(NodeContext& ctx) override {
    const Params& p = ctx.params();
    common_ = common_from(p);
    const std::string rig_path = p.text("rig");
    if (!rig_path.empty()) {
      rig_ = rig_from_param(rig_path);  // throws "path:line: field: problem"
      rig_path_ = rig_path;
    }
    factory_ = make_factory(p);
    (void)factory_("<check>", common_);  // invalid options fail now, naming the parameter
    ctx.on_packet("frames", [this, &ctx](const Packet& packet) {
      on_frame(ctx, packet.share<msg::CameraFrame>(), packet.stamp);
    });
  }

  void stop(NodeContext& ctx) override {
    ctx.report("frames", frames_);
    ctx.report("found", found_);
    ctx.report("bad_frames", bad_);
    ctx.report("warming_up", warming_);
    ctx.report("roi_found", roi_found_);
    ctx.report("full_frame_searches", full_searches_);
    ctx.report("cameras", static_cast<std::int64_t>(cameras_.size()));
    ctx.report("time_ms_mean", frames_ ? 1e3 * time_total_s_ / static_cast<double>(frames_) : 0.0);
    ctx.report("time_ms_max", 1e3 * time_max_s_);
  }

 protected:
  virtual Factory make_factory(const Params& p) = 0;

 private:
  struct CameraState {
    std::unique_ptr<BallDetector> detector;
    std::deque<SharedBytes> alive;  // pixel buffers the detector's history points into
  };

  void skip(NodeContext& ctx, const msg::CameraFrame& f, const std::string& problem) {
    ++bad_;
    if (bad_ <= 20 || bad_ % 100 == 0) {
      ctx.log().warn("{}: skipped: {} ({} bad frames so far)", frame_name(f), problem, bad_);
    }
  }

  void on_frame(NodeContext& ctx, const std::shared_ptr<const msg::CameraFrame>& fp, Time stamp) {
    const msg::CameraFrame& f = *fp;
    ++frames_;
    const auto t0 = std::chrono::steady_clock::now();
    msg::BallDetection det;
    det.camera_id = f.camera_id;
    det.frame_sequence = f.sequence;
    std::string problem = check_frame(f);
    CameraState* cam = nullptr;
    if (problem.empty()) {
      auto it = cameras_.find(f.camera_id);
      if (it == cameras_.end()) {
        DetectorCommonOptions c = common_;
        if (rig_) {
          const domain::CameraModel* model = rig_->find(f.camera_id);
          if (!model) {
            problem = "camera '" + f.camera_id + "' is not in the calibration " + rig_path_;
          } else {
            c.expected_width = model->width;
            c.expected_height = model->height;
          }
        }
        if (problem.empty()) it = cameras_.emplace(f.camera_id, CameraState{factory_(f.camera_id, c), {}}).first;
      }
      if (problem.empty()) cam = &it->second;
    }
    if (cam) {
      const cv::Mat bgr = frame_to_bgr(f);
      const DetectionResult r = cam->detector->detect(bgr, stamp.to_seconds());
      if (r.status == DetectionStatus::kBadFrame) {
        problem = r.problem;
      } else {
        if (f.encoding == "bgr8") {
          cam->alive.push_back(f.data);
          while (cam->alive.size() > static_cast<std::size_t>(common_.frame_gap) + 1) cam->alive.pop_front();
        }
        if (r.status == DetectionStatus::kWarmingUp) ++warming_;
        if (r.searched_full_frame) ++full_searches_;
        if (r.status == DetectionStatus::kFound && r.ball) {
          det.found = true;
          det.pixel = r.ball->pixel;
          det.radius_px = r.ball->radius_px;
          det.score = r.ball->score;
          det.from_roi = r.used_roi && !r.searched_full_frame;
          ++found_;
          if (det.from_roi) ++roi_found_;
        }
      }
    }
    if (!problem.empty()) skip(ctx, f, problem);
    const double dt = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    time_total_s_ += dt;
    time_max_s_ = std::max(time_max_s_, dt);
    ctx.publish(kDetections, stamp, std::move(det));
    if (ctx.connected(kTiming.name)) ctx.publish(kTiming, stamp, Scalar{dt, ctx.name()});
  }

  DetectorCommonOptions common_;
  std::optional<domain::CameraRig> rig_;
  std::string rig_path_;
  Factory factory_;
  std::map<std::string, CameraState> cameras_;
  std::uint64_t frames_ = 0, found_ = 0, bad_ = 0, warming_ = 0, roi_found_ = 0, full_searches_ = 0;
  double time_total_s_ = 0, time_max_s_ = 0;
};

class DetectorUpdatedNode final : public DetectorNodeBase {
 public:
  static NodeSpec spec() {
    const UpdatedDetectorOptions d;
    const BlobRankingOptions& r = d.ranking;
    NodeSpec s("vision/DetectorUpdated",
               "The updated ball detector (dissertation 3.1, Algorithm 1): red difference to frame n-7, blob ranking, "
               "ROI tracking.");
    s.add_input(frames_input()).output(kDetections).output(kTiming);
    add_common_params(s);
    s.param(ParamSpec::integer("red_difference_threshold", d.red_difference_threshold)
                .range(0, 255)
                .unit("DN")
                .doc("A pixel is foreground if its red value rose by more than this since frame n - frame_gap."))
        .param(ParamSpec::real("min_aspect", r.min_aspect).range(0, 100).doc("Hard limit: height / width of the blob's box, from ..."))
        .param(ParamSpec::real("max_aspect", r.max_aspect).range(0, 100).doc("... to."))
        .param(ParamSpec::real("min_area", r.min_area_px).unit("px^2").range(0, 1e7).doc("Hard limit: contour area, from ..."))
        .param(ParamSpec::real("max_area", r.max_area_px).unit("px^2").range(0, 1e7).doc("... to."))
        .param(ParamSpec::real("min_extent", r.min_extent).range(0, 2).doc("Hard limit: area / box area, from ..."))
        .param(ParamSpec::real("max_extent", r.max_extent).range(0, 2).doc("... to."))
        .param(ParamSpec::real("min_circularity", r.min_circularity).range(0, 10).doc("Hard limit: 4 pi A / L^2, from ..."))
        .param(ParamSpec::real("max_circularity", r.max_circularity).range(0, 10).doc("... to."))
        .param(rank_param("rank_aspect", r.aspect, "", "the aspect ratio"))
        .param(rank_param("rank_area", r.area, "px^2", "the area"))
        .param(rank_param("rank_extent", r.extent, "", "the extent"))
        .param(rank_param("rank_circularity", r.circularity, "", "the circularity"))
        .param(ParamSpec::real("ball_hue", r.ball_hue)
                   .range(0, 180)
                   .doc("Hue of the ball (OpenCV units, 0..180 for 0..360 degrees)."))
        .param(rank_param("rank_hue_distance", r.hue_distance, "OpenCV hue units",
                          "the median colour's hue distance to ball_hue"))
        .param(rank_param("rank_saturation", r.saturation, "0..255", "the median colour's saturation"))
        .param(rank_param("rank_difference", r.difference, "DN", "the median red difference"))
        .param(rank_param("rank_distance", r.distance, "px", "the distance to the predicted ball"))
        .param(ParamSpec::real("min_rank", r.min_rank)
                   .range(0, 7)
                   .doc("The best blob is the ball if its rank sum (0..7) exceeds this."))
        .param(ParamSpec::integer("max_feasible", r.max_feasible)
                   .range(1, 10000)
                   .doc("At most this many blobs (largest first) are ranked."))
        .param(ParamSpec::boolean("split", d.split.enabled)
                   .doc("Our extension: re-segment merged blobs by the ball's colour when no blob qualifies (false: "
                        "the dissertation's pipeline)."))
        .param(ParamSpec::real("split_hue_tolerance", d.split.hue_tolerance)
                   .range(0, 90)
                   .doc("Split: ball-coloured pixels are within this hue of ball_hue ..."))
        .param(ParamSpec::real("split_min_saturation", d.split.min_saturation).range(0, 255).doc("... at least this saturated ..."))
        .param(ParamSpec::real("split_min_value", d.split.min_value).range(0, 255).doc("... and at least this bright."))
        .param(ParamSpec::real("split_min_blob_area", d.split.min_blob_area_px)
                   .unit("px^2")
                   .range(0, 1e7)
                   .doc("Split: only blobs at least this large are split."))
        .param(ParamSpec::integer("split_max_blobs", d.split.max_blobs).range(0, 1000).doc("Split: at most this many blobs per region."))
        .doc("Thresholds and rank functions: plugins/vision/lib/include/topspin/vision/blob_ranking.h (defaults tuned "
             "on the rendered tuning set). See docs/vision-nodes.md.");
    s.rule([](const Params& p) {
      for (const char* name : {"rank_aspect", "rank_area", "rank_extent", "rank_circularity", "rank_hue_distance",
                               "rank_saturation", "rank_difference", "rank_distance"})
        (void)rank_of(p, name);
    });
    return s;
  }

 protected:
  Factory make_factory(const Params& p) override {
    UpdatedDetectorOptions o;
    o.red_difference_threshold = static_cast<int>(p.integer("red_difference_threshold"));
    BlobRankingOptions& r = o.ranking;
    r.min_aspect = p.real("min_aspect");
    r.max_aspect = p.real("max_aspect");
    r.min_area_px = p.real("min_area");
    r.max_area_px = p.real("max_area");
    r.min_extent = p.real("min_extent");
    r.max_extent = p.real("max_extent");
    r.min_circularity = p.real("min_circularity");
    r.max_circularity = p.real("max_circularity");
    r.aspect = rank_of(p, "rank_aspect");
    r.area = rank_of(p, "rank_area");
    r.extent = rank_of(p, "rank_extent");
    r.circularity = rank_of(p, "rank_circularity");
    r.ball_hue = p.real("ball_hue");
    r.hue_distance = rank_of(p, "rank_hue_distance");
    r.saturation = rank_of(p, "rank_saturation");
    r.difference = rank_of(p, "rank_difference");
    r.distance = rank_of(p, "rank_distance");
    r.min_rank = p.real("min_rank");
    r.max_feasible = static_cast<int>(p.integer("max_feasible"));
    o.split.enabled = p.boolean("split");
    o.split.hue_tolerance = p.real("split_hue_tolerance");
    o.split.min_saturation = p.real("split_min_saturation");
    o.split.min_value = p.real("split_min_value");
    o.split.min_blob_area_px = p.real("split_min_blob_area");
    o.split.max_blobs = static_cast<int>(p.integer("split_max_blobs"));
    return [o](const std::string& camera, DetectorCommonOptions c) -> std::unique_ptr<BallDetector> {
      UpdatedDetectorOptions oo = o;
      oo.common = c;
      return std::make_unique<RedDifferenceBallDetector>(camera, oo);
    };
  }
};

class Detector2018Node final : public DetectorNodeBase {
 public:
  static NodeSpec spec() {
    const Detector2018Options d;
    NodeSpec s("vision/Detector2018",
               "The 2018 ball detector (Appendix A 2.1): HSV difference to frame n-7, colour threshold, shape filter, "
               "largest blob, ROI tracking.");
    s.add_input(frames_input()).output(kDetections).output(kTiming);
    add_common_params(s);
    s.param(ParamSpec::reals("diff_lower", reals_of(d.diff_lower))
                .size(3)
                .range(0, 255)
                .doc("L of eq. 1: lower bound of the saturated HSV difference (H 0..180, S, V 0..255)."))
        .param(ParamSpec::reals("diff_upper", reals_of(d.diff_upper)).size(3).range(0, 255).doc("U of eq. 1: upper bound."))
        .param(ParamSpec::reals("color_lower", reals_of(d.color_lower))
                   .size(3)
                   .range(0, 255)
                   .doc("Ball colour in frame n (HSV), lower bound."))
        .param(ParamSpec::reals("color_upper", reals_of(d.color_upper)).size(3).range(0, 255).doc("Ball colour, upper bound."))
        .param(ParamSpec::real("shape_min_area", d.shape.min_area_px).unit("px^2").range(0, 1e7).doc("Eq. 2: area, from ..."))
        .param(ParamSpec::real("shape_max_area", d.shape.max_area_px).unit("px^2").range(0, 1e7).doc("... to."))
        .param(ParamSpec::real("shape_min_extent", d.shape.min_extent).range(0, 2).doc("Eq. 2: extent, from ..."))
        .param(ParamSpec::real("shape_max_extent", d.shape.max_extent).range(0, 2).doc("... to."))
        .param(ParamSpec::real("shape_min_aspect", d.shape.min_aspect).range(0, 100).doc("Eq. 2: aspect ratio, from ..."))
        .param(ParamSpec::real("shape_max_aspect", d.shape.max_aspect).range(0, 100).doc("... to."))
        .doc("Thresholds: plugins/vision/lib/include/topspin/vision/detector_2018.h. See docs/vision-nodes.md.");
    return s;
  }

 protected:
  Factory make_factory(const Params& p) override {
    Detector2018Options o;
    o.diff_lower = scalar3(p.reals("diff_lower"));
    o.diff_upper = scalar3(p.reals("diff_upper"));
    o.color_lower = scalar3(p.reals("color_lower"));
    o.color_upper = scalar3(p.reals("color_upper"));
    o.shape.min_area_px = p.real("shape_min_area");
    o.shape.max_area_px = p.real("shape_max_area");
    o.shape.min_extent = p.real("shape_min_extent");
    o.shape.max_extent = p.real("shape_max_extent");
    o.shape.min_aspect = p.real("shape_min_aspect");
    o.shape.max_aspect = p.real("shape_max_aspect");
    return [o](const std::string& camera, DetectorCommonOptions c) -> std::unique_ptr<BallDetector> {
      Detector2018Options oo = o;
      oo.common = c;
      return std::make_unique<BallDetector2018>(camera, oo);
    };
  }
};

}  // namespace

TOPSPIN_REGISTER_NODE(DetectorUpdatedNode);
TOPSPIN_REGISTER_NODE(Detector2018Node);

}  // namespace topspin::vision::nodes
