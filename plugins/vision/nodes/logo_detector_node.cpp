// vision/LogoDetector — the ball's printed logo in each spin-camera crop by image processing
// (method 1 of docs/spin.md; dissertation Appendix B II-B to II-D): median reference, colour and
// difference thresholds, projection onto the unit sphere, circular segment fit.
//
//   consumes  crops  : topspin.BallCrop         bgr8 or mono8 (vision/BallCropper,
//                                                vision/CropFolderSource), any cameras
//   produces  logo   : topspin.LogoObservation  one per crop, same stamp; status visible / not
//                                                visible / no ball / bad crop, the logo centre
//                                                in the crop's view frame; camera_id,
//                                                frame_sequence, flight, table_from_view copied
//             timing : topspin.Scalar           compute time of each crop [s] (label: node name)
//   params    segment_fit (the segment correction of II-D), the logo group (logo_angular_radius,
//             logo_key_half_width), dark_fraction, difference_fraction, reference_crops,
//             min_reference_crops, min_logo_pixels, rim_band_px and the circle fit's options
//
// Library: plugins/vision/logo/include/topspin/logo/logo_image_processing.h (the pipeline, our
// reading of the paper's segment formulas, every option). Each camera id gets its own method
// instance: the median reference is one camera's ball. A crop whose header does not match its
// pixel buffer, of an unknown encoding or an unusable size gives status bad crop, the problem in
// crop_problem, a note "camera overhead, frame 17: <problem>" and a warning (the first 20, then
// every 100th).
// Summary: crops, visible, not_visible, no_ball, bad_crops, time_ms_mean, time_ms_max.
#include <chrono>
#include <map>
#include <memory>
#include <string>

#include <topspin/messages.h>
#include <topspin/plugin.h>

#include "topspin/domain_params/ball_logo_params.h"
#include "topspin/logo/logo_image_processing.h"
#include "vision_node_util.h"

namespace topspin::vision::nodes {
namespace {

constexpr Output<msg::LogoObservation> kLogo{"logo", "The logo in each crop (visible or not, centre on the unit sphere)."};
constexpr Output<Scalar> kTiming{"timing", "Compute time of each crop [s] (label: node name)."};

PortSpec crops_input() {
  PortSpec p{"crops", std::string(msg::BallCrop::kTypeName), "Ball crops (one or several cameras)."};
  p.fan_in = true;
  return p;
}

std::string crop_name(const msg::BallCrop& c) {
  return "camera " + (c.camera_id.empty() ? std::string("<no id>") : c.camera_id) + ", frame " +
         std::to_string(c.frame_sequence);
}

// Whether the crop's header and buffer agree; else the problem.
CropCheck check_crop(const msg::BallCrop& c) {
  using P = msg::LogoObservation::CropProblem;
  const int ch = c.encoding == "bgr8" ? 3 : c.encoding == "mono8" ? 1 : 0;
  if (ch == 0) return {P::kUnsupportedEncoding, "unknown encoding '" + c.encoding + "' (expected bgr8 or mono8)"};
  if (!c.data || c.data->empty()) return {P::kNoPixels, "empty crop (no pixel data)"};
  if (c.width <= 0 || c.height <= 0 || c.width > 100000 || c.height > 100000)
    return {P::kBadSize, "bad size " + std::to_string(c.width) + "x" + std::to_string(c.height)};
  const std::int64_t row = static_cast<std::int64_t>(c.width) * ch;
  if (c.step < row)
    return {P::kStepTooShort, "step " + std::to_string(c.step) + " is shorter than a row (" + std::to_string(row) + " bytes)"};
  const std::int64_t need = static_cast<std::int64_t>(c.step) * (c.height - 1) + row;
  if (static_cast<std::int64_t>(c.data->size()) < need)
    return {P::kBufferTooSmall, "pixel buffer of " + std::to_string(c.data->size()) + " bytes is too small for " +
                                    std::to_string(c.width) + "x" + std::to_string(c.height) + " " + c.encoding +
                                    " (needs " + std::to_string(need) + ")"};
  return {};
}

class LogoDetectorNode final : public Node {
 public:
  static NodeSpec spec() {
    const logo::LogoImageProcessingOptions d;
    NodeSpec s("vision/LogoDetector",
               "The ball's logo in each crop by image processing (Appendix B II-B..D): median reference, "
               "thresholds, unit sphere, circular segment fit.");
    s.add_input(crops_input()).output(kLogo).output(kTiming);
    domain_params::add_ball_logo_params(s);
    s.param(ParamSpec::boolean("segment_fit", d.segment_fit)
                .doc("Correct the centre of logos cut by the limb with the circular segment fit (II-D)."))
        .param(ParamSpec::real("dark_fraction", d.dark_fraction)
                   .range(0.01, 0.99)
                   .doc("Colour threshold: ink is darker than this fraction of the ball's median level."))
        .param(ParamSpec::real("difference_fraction", d.difference_fraction)
                   .range(0.01, 0.99)
                   .doc("Difference threshold: ink is darker than the median reference by more than this fraction "
                        "of it."))
        .param(ParamSpec::integer("reference_crops", d.reference_crops)
                   .range(3, 255)
                   .doc("The reference is the pixel-wise median of the last this many crops (the paper's 50)."))
        .param(ParamSpec::integer("min_reference_crops", d.min_reference_crops)
                   .range(1, 255)
                   .doc("The difference test is used once the reference holds this many crops; before, the "
                        "colour threshold alone."))
        .param(ParamSpec::integer("min_logo_pixels", d.min_logo_pixels)
                   .range(1, 100000)
                   .doc("The logo is visible with at least this many logo pixels (ball normalised to "
                        "reference_radius_px)."))
        .param(ParamSpec::real("max_centre_beyond_limb", d.max_centre_beyond_limb)
                   .unit("rad")
                   .range(0, 1.6)
                   .doc("Segment fit: a logo whose corrected centre lies further behind the limb is not visible."))
        .param(ParamSpec::real("rim_band_px", d.rim_band_px)
                   .unit("px")
                   .range(0, 9.9)
                   .doc("Band inside the ball's rim not searched for ink (the rim's pixels mix ball and "
                        "background)."))
        .param(ParamSpec::integer("closing_px", d.closing_px)
                   .range(0, 15)
                   .unit("px")
                   .doc("Closing of the ink marks (fills the key stripe and holes); 0 = none."))
        .param(ParamSpec::real("reference_radius_px", d.reference_radius_px)
                   .unit("px")
                   .range(8, 128)
                   .doc("Ball radius of the normalised image the reference and the thresholds work in."))
        .param(ParamSpec::integer("edge_rays", d.edge_rays).range(8, 1024).doc("Circle fit: rays searched for the ball's edge."))
        .param(ParamSpec::real("edge_outlier_px", d.edge_outlier_px)
                   .unit("px")
                   .range(0.06, 19)
                   .doc("Circle fit: edge points further from the circle are dropped before the refit."))
        .param(ParamSpec::real("min_ball_contrast", d.min_ball_contrast)
                   .unit("DN")
                   .range(1, 254)
                   .doc("Red minus blue of the ball above the crop border's; less: no ball."))
        .param(ParamSpec::real("min_ball_radius_px", d.min_ball_radius_px).unit("px").range(2, 1000).doc("Ball radius, from ..."))
        .param(ParamSpec::real("max_ball_radius_px", d.max_ball_radius_px)
                   .unit("px")
                   .range(0, 4000)
                   .doc("... to (0: 0.75 of the crop's shorter side)."))
        .doc("Pipeline and options: plugins/vision/logo/include/topspin/logo/logo_image_processing.h. See docs/spin.md.");
    s.rule([](const Params& p) {
      if (const std::string why = options_from(p).validate(); !why.empty()) throw std::invalid_argument(why);
    });
    return s;
  }

  // The image processing's options for validated parameters.
  static logo::LogoImageProcessingOptions options_from(const Params& p) {
    logo::LogoImageProcessingOptions o;
    o.segment_fit = p.boolean("segment_fit");
    o.dark_fraction = p.real("dark_fraction");
    o.difference_fraction = p.real("difference_fraction");
    o.reference_crops = static_cast<int>(p.integer("reference_crops"));
    o.min_reference_crops = static_cast<int>(p.integer("min_reference_crops"));
    o.min_logo_pixels = static_cast<int>(p.integer("min_logo_pixels"));
    o.max_centre_beyond_limb = p.real("max_centre_beyond_limb");
    o.rim_band_px = p.real("rim_band_px");
    o.closing_px = static_cast<int>(p.integer("closing_px"));
    o.reference_radius_px = p.real("reference_radius_px");
    o.edge_rays = static_cast<int>(p.integer("edge_rays"));
    o.edge_outlier_px = p.real("edge_outlier_px");
    o.min_ball_contrast = p.real("min_ball_contrast");
    o.min_ball_radius_px = p.real("min_ball_radius_px");
    o.max_ball_radius_px = p.real("max_ball_radius_px");
    return o;
  }

  void configure(NodeContext& ctx) override {
    const Params& p = ctx.params();
    logo_ = domain_params::ball_logo_from_params(p, ctx.name());
    options_ = options_from(p);  // valid: a rule of the spec
    ctx.on_packet("crops", [this, &ctx](const Packet& packet) {
      on_crop(ctx, packet.get<msg::BallCrop>(), packet.stamp);
    });
  }

  void stop(NodeContext& ctx) override {
    ctx.report("crops", crops_);
    ctx.report("visible", visible_);
    ctx.report("not_visible", not_visible_);
    ctx.report("no_ball", no_ball_);
    ctx.report("bad_crops", bad_);
    ctx.report("cameras", static_cast<std::int64_t>(methods_.size()));
    ctx.report("time_ms_mean", crops_ ? 1e3 * time_total_s_ / static_cast<double>(crops_) : 0.0);
    ctx.report("time_ms_max", 1e3 * time_max_s_);
  }

 private:
  void on_crop(NodeContext& ctx, const msg::BallCrop& c, Time stamp) {
    ++crops_;
    const auto t0 = std::chrono::steady_clock::now();
    msg::LogoObservation o;
    o.camera_id = c.camera_id;
    o.frame_sequence = c.frame_sequence;
    o.flight = c.flight;
    o.table_from_view = c.table_from_view;
    const std::string name = crop_name(c);
    if (const CropCheck check = check_crop(c); !check.ok()) {
      o.status = msg::LogoObservation::Status::kBadCrop;
      o.crop_problem = check.problem;
      o.visibility = -1;
      o.note = name + ": " + check.why;
    } else {
      auto it = methods_.find(c.camera_id);
      if (it == methods_.end()) it = methods_.emplace(c.camera_id, logo::LogoImageProcessing(logo_, options_)).first;
      const cv::Mat img(c.height, c.width, c.encoding == "bgr8" ? CV_8UC3 : CV_8UC1,
                        const_cast<std::uint8_t*>(c.data->data()), static_cast<std::size_t>(c.step));
      logo::BallSeed seed;
      if (c.ball_center_px.allFinite()) seed.center_px = c.ball_center_px;
      seed.radius_px = std::isfinite(c.ball_radius_px) ? c.ball_radius_px : 0.0;
      const logo::LogoResult r = it->second.process(img, seed, name);
      o.status = status_of(r.status);
      o.crop_problem = crop_problem_of(r.crop_problem);
      o.logo_view = r.logo_view;
      o.visibility = r.visibility;
      o.logo_pixels = r.logo_pixels;
      o.ball_center_px = r.ball_center_px;
      o.ball_radius_px = r.ball_radius_px;
      o.note = r.message;
    }
    switch (o.status) {
      case msg::LogoObservation::Status::kVisible: ++visible_; break;
      case msg::LogoObservation::Status::kNotVisible: ++not_visible_; break;
      case msg::LogoObservation::Status::kNoBall: ++no_ball_; break;
      case msg::LogoObservation::Status::kBadCrop:
        ++bad_;
        if (bad_ <= 20 || bad_ % 100 == 0) ctx.log().warn("{} ({} bad crops so far)", o.note, bad_);
        break;
    }
    const double dt = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    time_total_s_ += dt;
    time_max_s_ = std::max(time_max_s_, dt);
    ctx.publish(kLogo, stamp, std::move(o));
    if (ctx.connected(kTiming.name)) ctx.publish(kTiming, stamp, Scalar{dt, ctx.name()});
  }

  static msg::LogoObservation::Status status_of(logo::LogoStatus s) {
    switch (s) {
      case logo::LogoStatus::kVisible: return msg::LogoObservation::Status::kVisible;
      case logo::LogoStatus::kNotVisible: return msg::LogoObservation::Status::kNotVisible;
      case logo::LogoStatus::kNoBall: return msg::LogoObservation::Status::kNoBall;
      case logo::LogoStatus::kBadCrop: return msg::LogoObservation::Status::kBadCrop;
    }
    return msg::LogoObservation::Status::kBadCrop;
  }

  // The node hands the image processing only 8-bit BGR or grey images, so its pixel type
  // problem is an encoding the method does not take.
  static msg::LogoObservation::CropProblem crop_problem_of(logo::CropProblem p) {
    using P = msg::LogoObservation::CropProblem;
    switch (p) {
      case logo::CropProblem::kNone: return P::kNone;
      case logo::CropProblem::kNoPixels: return P::kNoPixels;
      case logo::CropProblem::kPixelType: return P::kUnsupportedEncoding;
      case logo::CropProblem::kWrongSize: return P::kWrongSize;
    }
    return P::kNone;  // not reached: the switch names every value
  }

  domain::BallLogo logo_;
  logo::LogoImageProcessingOptions options_;
  std::map<std::string, logo::LogoImageProcessing> methods_;
  std::uint64_t crops_ = 0, visible_ = 0, not_visible_ = 0, no_ball_ = 0, bad_ = 0;
  double time_total_s_ = 0, time_max_s_ = 0;
};

}  // namespace

TOPSPIN_REGISTER_NODE(LogoDetectorNode);

}  // namespace topspin::vision::nodes
