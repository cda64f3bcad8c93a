// vision/Triangulation — one 3D ball position from the 2D detections of several cameras
//.
//
//   consumes  detections   : topspin.Bundle[topspin.BallDetection]  the detections of one instant
//                            (core/Synchronizer's output, or vision/PixelDetectionsCsv.bundles);
//                            items with found = false are ignored
//   produces  observations : topspin.BallObservation  position (table frame, m), reprojection
//                            error (RMS over the cameras used, distorted px) and the ids of the
//                            cameras used; one per bundle that triangulated within the gate
//             timing       : topspin.Scalar  compute time of each bundle [s] (label: node name)
//   params    rig, method (linear | iterative), gate (chi_square | pixels), pixel_noise,
//             pixel_noise_mode (estimated | configured), gate_confidence, chi_square_test,
//             max_reprojection_error (pixels gate), refine, min_cameras; the rest rarely matter
//
// Algorithm: plugins/vision/lib/include/topspin/vision/triangulation.h — every pixel undistorted
// with the calibration, linear least squares (DLT) or the iterative N-view method of Appendix A
// section 3.1 (rows reweighted by the projective depth, Hartley & Sturm 1997), optionally
// (refine: true) the maximum-likelihood refinement (Levenberg-Marquardt on the point, distorted
// pixels weighted by 1/sigma^2; it pays where the cameras differ in noise), then gating: while a camera fails the gate and more than min_cameras remain, the
// worst camera is dropped and the point solved again. The default gate is the chi-square test
// on e^2 / sigma^2 with each camera's pixel noise sigma estimated online from the points
// (vision::PixelNoiseEstimator, `pixel_noise` as the prior); `gate: pixels` is the fixed
// threshold max_reprojection_error that earlier graphs and results used. Any subset of >= 2
// cameras works.
// Summary: per camera (by id) the observations it contributed to, the median and 90th
// percentile of its residual (px), how often the gate dropped it, and the sigma in use at the
// end (estimated or configured).
// Stamp: the mean of the stamps of the detections used (held at the previous stamp if that
// would go back in time: counted).
// Bad input: a detection of a camera that is not in the calibration, a non-finite pixel, or two
// detections of one camera in a bundle are ignored with a warning and counted; bundles with fewer
// than min_cameras usable detections, degenerate geometry, a point behind a camera or a gate that
// cannot be met produce no observation (counted by status). No NaN leaves this node.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <set>
#include <span>
#include <string>
#include <vector>

#include <topspin/messages.h>
#include <topspin/plugin.h>

#include "topspin/vision/triangulation.h"
#include "vision_node_util.h"

namespace topspin::vision::nodes {
namespace {

constexpr Input<BundleOf<msg::BallDetection>> kDetections{"detections", "Detections of one instant (a bundle)."};
constexpr Output<msg::BallObservation> kObservations{"observations", "Triangulated 3D ball positions."};
constexpr Output<Scalar> kTiming{"timing", "Compute time of each bundle [s] (label: node name)."};

class TriangulationNode final : public Node {
 public:
  static NodeSpec spec() {
    const TriangulationOptions d;
    return NodeSpec("vision/Triangulation",
                    "N-view triangulation of the ball (linear or iterative, Appendix A 3.1) with undistortion and "
                    "reprojection-error gating.")
        .input(kDetections)
        .output(kObservations)
        .output(kTiming)
        .param(ParamSpec::path("rig", "")
                   .doc("Calibration YAML (docs/calibration-format.md); empty = the built-in default lab rig."))
        .param(ParamSpec::choice("method", "iterative", {"linear", "iterative"})
                   .doc("Linear least squares (DLT), or the iterative method reweighted by projective depth."))
        .param(ParamSpec::integer("max_iterations", d.max_iterations)
                   .range(1, 1000)
                   .doc("Iterative: at most this many reweighted solves."))
        .param(ParamSpec::real("convergence", d.convergence_m)
                   .unit("m")
                   .positive()
                   .max(1)
                   .doc("Iterative: stop when the point moves less than this."))
        .param(ParamSpec::choice("gate", "chi_square", {"chi_square", "pixels"})
                   .doc("chi_square: test e^2/sigma^2 per camera (2 dof) and/or in total (2N-3 dof) at gate_confidence; "
                        "pixels: the fixed max_reprojection_error (earlier graphs)."))
        .param(ParamSpec::real("max_reprojection_error", d.max_reprojection_error_px)
                   .unit("px")
                   .range(0, 1e6)
                   .doc("gate pixels: drop the worst camera while its reprojection error exceeds this; 0 disables the gate."))
        .param(ParamSpec::reals("pixel_noise", {d.pixel_noise_px})
                   .unit("px")
                   .positive()
                   .max(1e4)
                   .doc("Detection noise sigma per image axis: one value for every camera, or one per camera of the rig "
                        "in its order; the prior when pixel_noise_mode is estimated."))
        .param(ParamSpec::choice("pixel_noise_mode", "estimated", {"estimated", "configured"})
                   .doc("estimated: each camera's sigma from the residuals of the points (online); configured: "
                        "pixel_noise throughout."))
        .param(ParamSpec::integer("noise_window", 2000)
                   .range(10, 10000000)
                   .doc("estimated: the estimate forgets with weight 1 - 1/noise_window per sample of a camera."))
        .param(ParamSpec::integer("noise_min_samples", 30)
                   .range(1, 1000000)
                   .doc("estimated: a camera keeps the prior until it has this many samples."))
        .param(ParamSpec::real("gate_confidence", d.gate_confidence)
                   .range(0.5, 0.9999999)
                   .doc("gate chi_square: confidence of the test (a correct camera fails it with at most 1 - this)."))
        .param(ParamSpec::choice("chi_square_test", "both", {"both", "per_camera", "total"})
                   .doc("gate chi_square: which test drops a camera."))
        .param(ParamSpec::boolean("refine", false)
                   .doc("Maximum-likelihood refinement of the point (distorted pixels, weights 1/sigma^2) after the solve."))
        .param(ParamSpec::integer("refine_max_iterations", d.refine_max_iterations)
                   .range(1, 1000)
                   .doc("refine: at most this many Levenberg-Marquardt steps."))
        .param(ParamSpec::integer("min_cameras", d.min_cameras)
                   .range(2, 64)
                   .doc("Never triangulate (or gate down to) fewer cameras than this."))
        .param(ParamSpec::real("min_depth", d.min_depth_m)
                   .unit("m")
                   .range(0, 100)
                   .doc("A point closer than this to a camera's image plane counts as behind it."))
        .param(ParamSpec::boolean("undistort", true)
                   .doc("Undistort the pixels with the calibration's distortion; false: the pixels are already "
                        "undistorted (the distortion coefficients are ignored)."))
        .doc("Output stamp: mean stamp of the detections used. See docs/vision-nodes.md.");
  }

  void configure(NodeContext& ctx) override {
    const Params& p = ctx.params();
    rig_path_ = p.text("rig").empty() ? std::string("the default rig") : p.text("rig");
    domain::CameraRig rig = rig_from_param(p.text("rig"));
    if (rig.cameras.size() < 2) throw std::invalid_argument(rig_path_ + ": needs at least two cameras to triangulate");
    if (!p.boolean("undistort"))
      for (auto& c : rig.cameras) c.intrinsics.distortion = {};
    TriangulationOptions o;
    o.method = p.text("method") == "linear" ? TriangulationMethod::kLinear : TriangulationMethod::kIterative;
    o.max_iterations = static_cast<int>(p.integer("max_iterations"));
    o.convergence_m = p.real("convergence");
    o.max_reprojection_error_px = p.real("max_reprojection_error");
    o.gate = p.text("gate") == "pixels" ? TriangulationGate::kPixels : TriangulationGate::kChiSquare;
    o.gate_confidence = p.real("gate_confidence");
    o.chi_square_test = p.text("chi_square_test") == "per_camera" ? ChiSquareTest::kPerCamera
                        : p.text("chi_square_test") == "total"    ? ChiSquareTest::kTotal
                                                                  : ChiSquareTest::kBoth;
    o.refine = p.boolean("refine");
    o.refine_max_iterations = static_cast<int>(p.integer("refine_max_iterations"));
    o.min_cameras = static_cast<int>(p.integer("min_cameras"));
    o.min_depth_m = p.real("min_depth");
    const std::vector<double>& noise = p.reals("pixel_noise");
    const std::size_t n_cams = rig.cameras.size();
    if (noise.size() != 1 && noise.size() != n_cams) {
      throw std::invalid_argument("pixel_noise: " + std::to_string(noise.size()) + " values; give one, or one per camera of " +
                                  rig_path_ + " (" + std::to_string(n_cams) + ")");
    }
    configured_sigma_.assign(n_cams, noise[0]);
    if (noise.size() == n_cams) configured_sigma_ = noise;
    o.pixel_noise_px = noise[0];
    if (p.text("pixel_noise_mode") == "estimated") {
      estimator_.emplace(configured_sigma_, static_cast<int>(p.integer("noise_window")),
                         static_cast<int>(p.integer("noise_min_samples")));
    }
    stats_.assign(n_cams, CameraStats{});
    triangulator_.emplace(std::move(rig), o);
    ctx.on(kDetections, [this, &ctx](const Bundle& b, Time stamp) { on_bundle(ctx, b, stamp); });
  }

  void stop(NodeContext& ctx) override {
    ctx.report("bundles", bundles_);
    ctx.report("observations", published_);
    Json status = Json::object();
    for (const auto& [k, v] : status_counts_) status[k] = v;
    ctx.report("status", status);
    ctx.report("detections_ignored", ignored_);
    ctx.report("cameras_rejected_by_gate", gate_rejections_);
    ctx.report("stamps_held", stamps_held_);
    ctx.report("reprojection_rms_px_mean", published_ ? reprojection_sum_ / static_cast<double>(published_) : 0.0);
    Json used = Json::object();
    for (const auto& [k, v] : cameras_used_) used[std::to_string(k)] = v;
    ctx.report("observations_by_camera_count", used);
    Json refinement = Json::object();
    for (const auto& [k, v] : refinement_counts_) refinement[k] = v;
    ctx.report("refinement", refinement);
    Json cameras = Json::object();
    for (std::size_t c = 0; c < stats_.size(); ++c) {
      const CameraStats& st = stats_[c];
      Json cam = Json::object();
      cam["observations"] = st.used;
      cam["residual_median_px"] = st.residuals.quantile(0.5);
      cam["residual_p90_px"] = st.residuals.quantile(0.9);
      cam["rejected_by_gate"] = st.rejected;
      cam["sigma_px"] = estimator_ ? estimator_->sigma(c) : configured_sigma_[c];
      cam["sigma_estimated"] = estimator_.has_value();
      cam["noise_samples"] = static_cast<std::uint64_t>(estimator_ ? estimator_->samples(c) : 0);
      cameras[triangulator_->rig().cameras[c].id] = cam;
    }
    ctx.report("cameras", cameras);
  }

 private:
  void warn_ignored(NodeContext& ctx, const std::string& what) {
    ++ignored_;
    if (ignored_ <= 20 || ignored_ % 1000 == 0) ctx.log().warn("{} ({} ignored so far)", what, ignored_);
  }

  void on_bundle(NodeContext& ctx, const Bundle& bundle, Time bundle_stamp) {
    const auto t0 = std::chrono::steady_clock::now();
    process(ctx, bundle, bundle_stamp);
    if (ctx.connected(kTiming.name)) {
      const double dt = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      ctx.publish(kTiming, bundle_stamp, Scalar{dt, ctx.name()});
    }
  }

  void process(NodeContext& ctx, const Bundle& bundle, Time bundle_stamp) {
    ++bundles_;
    std::vector<PixelObservation> obs;
    std::vector<Time> stamps;
    std::set<std::size_t> seen;
    for (const Packet& item : bundle.items) {
      const auto& d = item.get<msg::BallDetection>();
      if (!d.found) continue;
      const auto index = triangulator_->camera_index(d.camera_id);
      if (!index) {
        warn_ignored(ctx, "detection of camera '" + d.camera_id + "' (frame " + std::to_string(d.frame_sequence) +
                              ") ignored: not in the calibration " + rig_path_);
        continue;
      }
      if (!d.pixel.allFinite()) {
        warn_ignored(ctx, "detection of camera '" + d.camera_id + "' (frame " + std::to_string(d.frame_sequence) +
                              ") ignored: pixel is not finite");
        continue;
      }
      if (!seen.insert(*index).second) {
        warn_ignored(ctx, "detection of camera '" + d.camera_id + "' (frame " + std::to_string(d.frame_sequence) +
                              ") ignored: a second detection of that camera in one bundle at " + to_string(bundle_stamp));
        continue;
      }
      obs.push_back(PixelObservation{*index, d.pixel});
      stamps.push_back(item.stamp);
    }
    if (obs.size() < 2) {
      ++status_counts_["too_few_views"];
      return;
    }
    const TriangulationResult r =
        triangulator_->triangulate(obs, estimator_ ? estimator_->sigmas() : std::span<const double>(configured_sigma_));
    if (estimator_) estimator_->add(r);
    ++status_counts_[std::string(to_string(r.status))];
    gate_rejections_ += r.cameras_rejected.size();
    for (std::size_t c : r.cameras_rejected) ++stats_[c].rejected;
    if (r.refinement != RefinementOutcome::kOff) ++refinement_counts_[std::string(to_string(r.refinement))];
    if (r.ok()) {
      for (const auto& res : r.residuals) {
        ++stats_[res.camera].used;
        stats_[res.camera].residuals.add(res.error_px);
      }
    }
    if (!r.ok() || !r.point.allFinite() || !std::isfinite(r.rms_error_px)) return;
    // Stamp: mean over the detections used.
    std::int64_t sum_ns = 0;
    std::size_t n = 0;
    for (std::size_t i = 0; i < obs.size(); ++i) {
      if (std::find(r.cameras_used.begin(), r.cameras_used.end(), obs[i].camera) == r.cameras_used.end()) continue;
      sum_ns += stamps[i].ns - stamps[0].ns;
      ++n;
    }
    Time stamp = Time::from_nanoseconds(stamps[0].ns + (n ? sum_ns / static_cast<std::int64_t>(n) : 0));
    if (have_stamp_ && stamp < last_stamp_) {
      stamp = last_stamp_;
      ++stamps_held_;
    }
    have_stamp_ = true;
    last_stamp_ = stamp;
    msg::BallObservation o;
    o.position = r.point;
    o.reprojection_error_px = r.rms_error_px;
    for (std::size_t c : r.cameras_used) o.cameras.push_back(triangulator_->rig().cameras[c].id);
    reprojection_sum_ += r.rms_error_px;
    ++cameras_used_[static_cast<int>(r.cameras_used.size())];
    ++published_;
    ctx.publish(kObservations, stamp, std::move(o));
  }

  struct CameraStats {
    std::uint64_t used = 0, rejected = 0;
    ResidualHistogram residuals;  // of the observations it was used in
  };

  std::optional<Triangulator> triangulator_;
  std::optional<PixelNoiseEstimator> estimator_;
  std::vector<double> configured_sigma_;
  std::vector<CameraStats> stats_;
  std::map<std::string, std::uint64_t> refinement_counts_;
  std::string rig_path_;
  bool have_stamp_ = false;
  Time last_stamp_;
  std::uint64_t bundles_ = 0, published_ = 0, ignored_ = 0, gate_rejections_ = 0, stamps_held_ = 0;
  double reprojection_sum_ = 0;
  std::map<std::string, std::uint64_t> status_counts_;
  std::map<int, std::uint64_t> cameras_used_;
};

}  // namespace

TOPSPIN_REGISTER_NODE(TriangulationNode);

}  // namespace topspin::vision::nodes
