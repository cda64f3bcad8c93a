// vision/LogoCnn — the ball's logo and whole orientation in each spin-camera crop, by the logo
// CNN (method 2 of docs/spin.md; dissertation Appendix B III; plugins/vision/logo_cnn).
//
//   consumes  crops   : topspin.BallCrop  the ball cut out of a spin-camera frame (vision/
//                       BallCropper, or crops from a folder); bgr8 of the model's input size
//   produces  logo    : topspin.LogoObservation  one per crop, stamped as the crop, in crop
//                       order: status visible / not visible by the network's visibility score,
//                       for a visible logo logo_view (view frame) and view_from_ball; camera,
//                       frame, flight, table_from_view and the ball's crop centre and radius
//                       copied from the crop; kBadCrop (the problem in crop_problem, a note
//                       naming camera and frame) for a crop of another size, encoding or
//                       without pixels
//             timing  : topspin.Scalar  per network pass: its wall time / the crops in it [s]
//                       (label: node name), stamped as the pass's last crop
//   params    model (the model file of `topspin spin-train`; refused at configure with the file
//             name if corrupt or not a logo CNN), max_batch, max_wait, visibility_threshold
//
// Batching: crops wait until max_batch of them are there or the first has waited max_wait
// (ctx.call_at, so virtual time behaves as real time), then one forward pass serves them all:
// per crop that is several times cheaper than one pass each. max_wait 0 runs every crop alone.
// The node leaves torch's thread count to the process (environment, or the command line tool).
// No NaN leaves this node: a non-finite network output gives kBadCrop.
#ifdef TOPSPIN_HAVE_LOGO_CNN

#include <chrono>
#include <deque>
#include <memory>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <topspin/messages.h>
#include <topspin/plugin.h>

#include "topspin/logo_cnn/logo_cnn.h"
#include "vision_node_util.h"

namespace topspin::vision::nodes {
namespace {

constexpr Input<msg::BallCrop> kCrops{"crops", "Ball crops of the spin camera (bgr8, the model's input size)."};
constexpr Output<msg::LogoObservation> kLogo{"logo", "Logo visibility, position and ball orientation per crop."};
constexpr Output<Scalar> kTiming{"timing", "Network time per crop of each batch [s] (label: node name)."};

std::string crop_name(const msg::BallCrop& c) {
  return "camera " + (c.camera_id.empty() ? std::string("<no id>") : c.camera_id) + ", frame " +
         std::to_string(c.frame_sequence);
}

class LogoCnnNode final : public Node {
 public:
  static NodeSpec spec() {
    return NodeSpec("vision/LogoCnn",
                    "Logo visibility and ball orientation from spin-camera crops by the logo CNN (Appendix B III), "
                    "batched on the CPU.")
        .input(kCrops)
        .output(kLogo)
        .output(kTiming)
        .param(ParamSpec::path("model")
                   .required()
                   .must_exist()
                   .doc("Model file written by `topspin spin-train` (e.g. graphs/models/logo_cnn.pt)."))
        .param(ParamSpec::integer("max_batch", 5)
                   .range(1, 256)
                   .doc("Crops evaluated together in one network pass at most."))
        .param(ParamSpec::real("max_wait", 0.003)
                   .unit("s")
                   .range(0, 1)
                   .doc("A crop waits at most this long for the batch to fill; 0: every crop is evaluated at once."))
        .param(ParamSpec::real("visibility_threshold", 0.0)
                   .range(-1, 1)
                   .doc("The logo counts as visible where the network's score (-1..1) exceeds this."))
        .doc("One topspin.LogoObservation per crop, in crop order. See docs/spin.md.");
  }

  void configure(NodeContext& ctx) override {
    const Params& p = ctx.params();
    model_path_ = p.text("model");
    try {
      model_ = std::make_unique<logo_cnn::LogoCnn>(logo_cnn::LogoCnn::load(model_path_));
    } catch (const logo_cnn::ModelFileError& e) {
      throw std::invalid_argument(std::string("model: ") + e.what());
    }
    max_batch_ = static_cast<std::size_t>(p.integer("max_batch"));
    max_wait_ = Duration::seconds(p.real("max_wait"));
    threshold_ = p.real("visibility_threshold");
    input_size_ = model_->config().input_size;
    ctx.log().info("{}: logo CNN {} ({} parameters)", model_path_, model_->config().to_json(), model_->parameter_count());
    ctx.on(kCrops, [this, &ctx](const msg::BallCrop& c, Time stamp) { on_crop(ctx, c, stamp); });
  }

  void stop(NodeContext& ctx) override {
    flush(ctx);
    ctx.report("crops", crops_);
    ctx.report("visible", visible_);
    ctx.report("not_visible", not_visible_);
    ctx.report("bad_crops", bad_);
    ctx.report("batches", batches_);
    ctx.report("mean_batch", batches_ ? static_cast<double>(evaluated_) / static_cast<double>(batches_) : 0.0);
    ctx.report("seconds_per_crop_mean", evaluated_ ? network_seconds_ / static_cast<double>(evaluated_) : 0.0);
  }

 private:
  struct Pending {
    msg::BallCrop crop;
    Time stamp;
    CropCheck check;  // ok: the network evaluates it
  };

  // Whether the crop can go through the network; else why not.
  CropCheck check(const msg::BallCrop& c) const {
    using P = msg::LogoObservation::CropProblem;
    const std::string size = std::to_string(input_size_) + "x" + std::to_string(input_size_);
    if (c.encoding != "bgr8") return {P::kUnsupportedEncoding, "encoding '" + c.encoding + "'; the logo CNN takes bgr8"};
    if (c.width != input_size_ || c.height != input_size_)
      return {P::kWrongSize, "crop is " + std::to_string(c.width) + "x" + std::to_string(c.height) + "; the model " +
                                 model_path_ + " takes " + size};
    if (!c.data || c.data->empty()) return {P::kNoPixels, "no pixel data"};
    const std::int64_t row = static_cast<std::int64_t>(c.width) * 3;
    if (c.step < row)
      return {P::kStepTooShort, "step " + std::to_string(c.step) + " is shorter than a row (" + std::to_string(row) + " bytes)"};
    const std::int64_t need = static_cast<std::int64_t>(c.step) * (c.height - 1) + row;
    if (static_cast<std::int64_t>(c.data->size()) < need)
      return {P::kBufferTooSmall,
              "pixel buffer of " + std::to_string(c.data->size()) + " bytes is too small (needs " + std::to_string(need) + ")"};
    return {};
  }

  void on_crop(NodeContext& ctx, const msg::BallCrop& c, Time stamp) {
    ++crops_;
    Pending p{c, stamp, check(c)};
    if (!p.check.ok() && queue_.empty()) {
      publish_bad(ctx, p);
      return;
    }
    const bool good = p.check.ok();
    queue_.push_back(std::move(p));
    if (good) ++queued_good_;
    if (queued_good_ >= max_batch_ || max_wait_.ns <= 0) {
      flush(ctx);
    } else if (queue_.size() == 1) {
      const std::uint64_t generation = generation_;
      ctx.call_at(ctx.now() + max_wait_, [this, &ctx, generation] {
        if (generation == generation_) flush(ctx);
      });
    }
  }

  void publish_bad(NodeContext& ctx, const Pending& p) {
    ++bad_;
    if (bad_ <= 20 || bad_ % 1000 == 0) ctx.log().warn("{}: bad crop: {} ({} so far)", crop_name(p.crop), p.check.why, bad_);
    msg::LogoObservation o = observation_base(p.crop);
    o.status = msg::LogoObservation::Status::kBadCrop;
    o.crop_problem = p.check.problem;
    o.visibility = -1;
    o.note = crop_name(p.crop) + ": " + p.check.why;
    ctx.publish(kLogo, p.stamp, std::move(o));
  }

  static msg::LogoObservation observation_base(const msg::BallCrop& c) {
    msg::LogoObservation o;
    o.camera_id = c.camera_id;
    o.frame_sequence = c.frame_sequence;
    o.flight = c.flight;
    o.table_from_view = c.table_from_view;
    o.ball_center_px = c.ball_center_px;
    o.ball_radius_px = c.ball_radius_px;
    return o;
  }

  // Runs the network over the queued crops and publishes every queued observation in order.
  void flush(NodeContext& ctx) {
    ++generation_;  // a pending max_wait call for this batch becomes void
    if (queue_.empty()) return;
    std::deque<Pending> batch;
    batch.swap(queue_);
    queued_good_ = 0;
    std::vector<cv::Mat> images;
    Time last_good;
    for (const Pending& p : batch) {
      if (!p.check.ok()) continue;
      // Wraps the message's pixels without a copy; `batch` keeps the buffer alive.
      images.emplace_back(p.crop.height, p.crop.width, CV_8UC3, const_cast<std::uint8_t*>(p.crop.data->data()),
                          static_cast<std::size_t>(p.crop.step));
      last_good = p.stamp;
    }
    std::vector<logo_cnn::LogoPrediction> predictions;
    if (!images.empty()) {
      const auto t0 = std::chrono::steady_clock::now();
      predictions = model_->predict(images);
      const double dt = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      ++batches_;
      evaluated_ += images.size();
      network_seconds_ += dt;
      if (ctx.connected(kTiming.name))
        ctx.publish(kTiming, last_good, Scalar{dt / static_cast<double>(images.size()), ctx.name()});
    }
    std::size_t k = 0;
    for (const Pending& p : batch) {
      if (!p.check.ok()) {
        publish_bad(ctx, p);
        continue;
      }
      const logo_cnn::LogoPrediction& pr = predictions[k++];
      msg::LogoObservation o = observation_base(p.crop);
      if (!pr.finite) {
        ++bad_;
        o.status = msg::LogoObservation::Status::kBadCrop;
        o.crop_problem = msg::LogoObservation::CropProblem::kNonFiniteOutput;
        o.visibility = -1;
        o.note = crop_name(p.crop) + ": the network's output is not finite";
      } else if (pr.visibility > threshold_) {
        ++visible_;
        o.status = msg::LogoObservation::Status::kVisible;
        o.visibility = pr.visibility;
        o.logo_view = pr.logo_view;
        o.view_from_ball = pr.view_from_ball;
        o.note = "logo CNN";
      } else {
        // The pose head is not trained where the logo is hidden (conditional loss): no pose.
        ++not_visible_;
        o.status = msg::LogoObservation::Status::kNotVisible;
        o.visibility = pr.visibility;
        o.note = "logo CNN";
      }
      ctx.publish(kLogo, p.stamp, std::move(o));
    }
  }

  std::unique_ptr<logo_cnn::LogoCnn> model_;
  std::string model_path_;
  std::size_t max_batch_ = 5;
  Duration max_wait_{};
  double threshold_ = 0;
  int input_size_ = 64;
  std::deque<Pending> queue_;
  std::size_t queued_good_ = 0;
  std::uint64_t generation_ = 0;
  std::uint64_t crops_ = 0, visible_ = 0, not_visible_ = 0, bad_ = 0, batches_ = 0, evaluated_ = 0;
  double network_seconds_ = 0;
};

}  // namespace

TOPSPIN_REGISTER_NODE(LogoCnnNode);

}  // namespace topspin::vision::nodes

#endif  // TOPSPIN_HAVE_LOGO_CNN
