// N-view triangulation of one ball centre: linear least squares (DLT) and the iterative
// reweighted method of Appendix A section 3.1, with undistortion, reprojection-error gating (a
// fixed pixel threshold or a chi-square test scaled by the pixel noise) and an optional
// maximum-likelihood refinement of the point.
//
// Consumes: a calibrated rig (topspin::domain::CameraRig) and, for one instant, the distorted
// pixel position of the ball in any subset of >= 2 of its cameras (PixelObservation).
// Produces: TriangulationResult: status, the 3D point in the table frame (m), the reprojection
// error per used camera and overall (distorted pixels, i.e. in the space the detector measured),
// the cameras used and the cameras the gate rejected.
//
// Algorithm (dissertation Appendix A eq. 20; Hartley & Sturm, "Triangulation", CVIU 1997):
//   Every pixel is first undistorted (CameraModel::undistort_pixel). For camera j with projection
//   matrix P = K [R|t] and undistorted pixel (u, v), the homogeneous point X satisfies
//     u P3 X - P1 X = 0,   v P3 X - P2 X = 0.
//   kLinear stacks these 2N rows and takes X as the right singular vector of the smallest
//   singular value (OpenCV's triangulatePoints, "Linear-Eigen"). kIterative repeats the solve
//   with every camera's rows divided by w_j = P3 X_(i-1) (its projective depth from the previous
//   estimate, w_0 = 1), so the minimised residual e_u / w approaches the reprojection error
//   u - P1 X / P3 X; it stops when X moves less than convergence_m or after max_iterations.
//   Gating: while the largest per-camera reprojection error exceeds max_reprojection_error_px
//   and more than min_cameras cameras remain, the worst camera is dropped and the point solved
//   again. A point behind a used camera counts as an infinite error.
//
//   Chi-square gate (gate = kChiSquare): with the pixel noise sigma_j of camera j (standard
//   deviation per image axis, configured or estimated online by PixelNoiseEstimator), camera j's
//   normalised residual e_j^2 / sigma_j^2 is tested against the chi-square quantile with 2
//   degrees of freedom at gate_confidence, and/or the total sum_j e_j^2 / sigma_j^2 against the
//   quantile with 2N - 3 degrees of freedom (2 measurements per camera, 3 for the point). While a
//   test fails and more than min_cameras remain, the camera with the largest normalised residual
//   is dropped. The per-camera test uses 2 degrees of freedom although the fitted point absorbs
//   part of each camera's error, so its false-rejection rate is below 1 - gate_confidence. The
//   threshold in pixels thus scales with the noise: a rig with 2 px detection noise gets a gate of
//   about 7.4 px at 0.999, one with 0.3 px gets about 1.1 px.
//   Maximum-likelihood refinement (refine = true): after the linear or iterative solve,
//   Levenberg-Marquardt on the 3D point minimises sum_j |pi_j(X) - u_j|^2 / sigma_j^2 with pi_j
//   the distorted projection (the detector's pixel space, so no undistortion error enters), the
//   Jacobian analytic. Guard: a start point outside a camera's field or behind it, or a
//   non-finite or ill-conditioned normal matrix there, keeps the unrefined point (kGuarded); a
//   step that would leave a camera's field or raise the cost is refused and the damping grows,
//   so the refined point is never worse in the weighted reprojection error than the solve's.
//
// Parameters that matter: method, gate (kPixels: max_reprojection_error_px, the library default,
// kept so that earlier results reproduce; kChiSquare: pixel_noise_px, gate_confidence,
// chi_square_test), refine, min_cameras.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "topspin/domain/camera_model.h"

namespace topspin::vision {

enum class TriangulationMethod {
  kLinear,     // DLT, one SVD (baseline; what OpenCV does)
  kIterative,  // reweighted by projective depth (Appendix A 3.1), the default
};

enum class TriangulationGate {
  kPixels,     // worst camera's reprojection error above max_reprojection_error_px
  kChiSquare,  // normalised residuals fail a chi-square test (pixel_noise_px, gate_confidence)
};

enum class ChiSquareTest {
  kPerCamera,  // each camera: e^2 / sigma^2 against chi-square(2)
  kTotal,      // sum over the used cameras against chi-square(2N - 3)
  kBoth,       // either failing drops the worst camera
};

struct TriangulationOptions {
  TriangulationMethod method = TriangulationMethod::kIterative;
  // Iterative method: at most this many reweighted solves after the linear one. Default 10;
  // 3 to 4 are usually enough to converge to 1e-9 m.
  int max_iterations = 10;
  // Iterative method: stop when the point moves less than this between iterations (m).
  // Default 1e-9 m.
  double convergence_m = 1e-9;
  // Gate (distorted pixels): while the worst camera's reprojection error is above this, drop
  // that camera and triangulate again. Default 4 px (a correct detection of a 40 mm ball is
  // within ~1.5 px, a wrong blob is usually tens of pixels away). <= 0 or infinity disables
  // the gate.
  double max_reprojection_error_px = 4.0;
  // Which gate. Default kPixels, the plain threshold above; the node chooses its own default.
  TriangulationGate gate = TriangulationGate::kPixels;
  // Chi-square gate: pixel noise (standard deviation per image axis, distorted px) of every
  // camera when triangulate() is given no per-camera values. Default 1 px.
  double pixel_noise_px = 1.0;
  // Chi-square gate: confidence of the test, in (0, 1). Default 0.999.
  double gate_confidence = 0.999;
  ChiSquareTest chi_square_test = ChiSquareTest::kBoth;
  // Maximum-likelihood refinement of the point after the solve. Default off.
  bool refine = false;
  // Refinement: at most this many Levenberg-Marquardt steps. Default 10.
  int refine_max_iterations = 10;
  // Never drop below this many cameras (>= 2). Default 2.
  int min_cameras = 2;
  // A solution closer than this to a camera's image plane (projective depth, m) counts as
  // behind the camera. Default 0.05 m.
  double min_depth_m = 0.05;
};

// One detection: which camera of the rig (index into CameraRig::cameras) and where (distorted
// pixels, as the detector reports them).
struct PixelObservation {
  std::size_t camera = 0;
  Eigen::Vector2d pixel = Eigen::Vector2d::Zero();
};

enum class TriangulationStatus {
  kOk,                    // point is valid, all used cameras within the gate
  kTooFewViews,           // fewer than 2 (or min_cameras) valid observations
  kInvalidInput,          // unknown camera index, duplicate camera, non-finite pixel
  kDegenerate,            // rays (nearly) parallel or solve failed; no point
  kBehindCamera,          // the only solution lies behind a used camera
  kReprojectionTooLarge,  // gate could not get below the threshold with min_cameras cameras
};
std::string_view to_string(TriangulationStatus status);

struct CameraResidual {
  std::size_t camera = 0;      // index into the rig
  double error_px = 0;         // distorted-pixel distance between detection and reprojection;
                               // +infinity if the point lies behind this camera
  double sigma_px = 0;         // pixel noise the gate and the refinement used for this camera
  double normalized = 0;       // error_px^2 / sigma_px^2 (the chi-square gate's statistic)
  // Leverage: the share of the point's 3 degrees of freedom this camera's 2 measurements carry
  // (trace of its block of the hat matrix at the point, 0..2); E[error^2] = (2 - leverage)
  // sigma^2 at the maximum-likelihood point. NaN where it could not be computed.
  double leverage = 0;
  // Detection minus reprojection (distorted px) and d reprojection / d point (px/m); zero where
  // the point is behind the camera. The noise estimator works on these.
  Eigen::Vector2d residual_px = Eigen::Vector2d::Zero();
  Eigen::Matrix<double, 2, 3> jacobian = Eigen::Matrix<double, 2, 3>::Zero();
};

enum class RefinementOutcome {
  kOff,        // refine = false
  kRefined,    // the cost decreased; the point is the refined one
  kUnchanged,  // the solve was already at the minimum (no step decreased the cost)
  kGuarded,    // the start point lies behind or outside the field of a camera, or the system is
               // non-finite or ill-conditioned there: the unrefined point is kept
};
std::string_view to_string(RefinementOutcome outcome);

struct TriangulationResult {
  TriangulationStatus status = TriangulationStatus::kTooFewViews;
  std::string message;                      // why, for every status but kOk
  Eigen::Vector3d point = Eigen::Vector3d::Zero();  // table frame, m; valid for kOk and
                                            // kReprojectionTooLarge (the best attempt)
  std::vector<CameraResidual> residuals;    // one per used camera, in input order
  double rms_error_px = 0;                  // over the used cameras (+infinity for kBehindCamera)
  double max_error_px = 0;
  std::vector<std::size_t> cameras_used;    // rig indices, input order
  std::vector<std::size_t> cameras_rejected;  // dropped by the gate, in drop order
  // The dropped cameras' residuals to the final point (same order; error +infinity and zero
  // vectors where the point is behind that camera). Valid for kOk.
  std::vector<CameraResidual> rejected_residuals;
  int iterations = 0;                       // reweighted solves of the last attempt
  double chi_square = 0;                    // sum of residuals[].normalized
  RefinementOutcome refinement = RefinementOutcome::kOff;  // of the last attempt
  int refine_iterations = 0;                // accepted Levenberg-Marquardt steps of the last attempt
  bool ok() const { return status == TriangulationStatus::kOk; }
};

// Holds the rig and per-camera projection matrices; triangulate() is const and thread-safe.
class Triangulator {
 public:
  // Throws std::invalid_argument if a camera of the rig does not validate.
  explicit Triangulator(domain::CameraRig rig, TriangulationOptions options = {});

  TriangulationResult triangulate(std::span<const PixelObservation> observations) const;
  // With per-camera pixel noise: sigma_px[i] for rig camera i (all finite and > 0, one per rig
  // camera; otherwise the result is kInvalidInput). Empty: options().pixel_noise_px for all.
  TriangulationResult triangulate(std::span<const PixelObservation> observations,
                                  std::span<const double> sigma_px) const;
  // The chi-square gate's thresholds at the configured confidence, by degrees of freedom.
  double chi_square_threshold(int dof) const;
  // Index of the camera with this id, or nullopt.
  std::optional<std::size_t> camera_index(std::string_view id) const;

  const domain::CameraRig& rig() const { return rig_; }
  const TriangulationOptions& options() const { return options_; }

 private:
  domain::CameraRig rig_;
  TriangulationOptions options_;
  std::vector<Eigen::Matrix<double, 3, 4>> projections_;
  std::vector<Eigen::Isometry3d> cam_from_table_;
  std::vector<double> chi2_by_dof_;  // index = degrees of freedom
};

// Online per-camera pixel noise from the residuals of accepted points (variance-component
// estimation). For an ok result, the residual vector r of the used cameras (2 per camera) is
// projected to the residual of their unweighted least-squares point, r_u = (I - H) r with
// H = J (J^T J)^-1 J^T (J: the stacked Jacobians of the reprojection), whose expectation obeys
// E|r_u,j|^2 = sum_i sigma_i^2 |(I - H)_ji|_F^2; a camera the gate dropped gives its residual to
// that point, E|r_k|^2 = 2 sigma_k^2 + sum_i sigma_i^2 |J_k (J^T J)^-1 J_i^T|_F^2. Each sample is
// capped at 9 (a used camera) or 4 (a dropped one) times its expectation under the current
// estimate: a wrong blob moves a camera's estimate by a bounded amount, the cap removes well
// under 1 % of the mean of a correct used camera, and a dropped camera's capped samples still
// pull an underestimated sigma up.
// The equations are accumulated per camera with exponential forgetting (weight 1 - 1/window per
// new sample of that camera) and solved for the sigma_i^2 after every sample, with a pull
// towards the pooled (common) variance that fades as samples accumulate (cameras seen only
// in pairs or from similar directions are otherwise hard to tell apart). The equations are
// unbiased (to first order) for any geometry and mix of noises and independent of the weights
// the triangulator used (the simpler E|r_j|^2 = (2 - leverage) sigma_j^2 holds only with the
// true weights, and fed back it is unstable: a camera given too much weight looks ever less
// noisy); a camera much less noisy than those it is seen with is estimated with a large spread,
// because its residual is mostly theirs (docs/vision-geometry.md has the figures). Dropped
// cameras must take part: a camera whose sigma was underestimated is dropped ever more often,
// and from accepted points alone it could never recover. Until a camera has min_samples samples
// its sigma is the prior. Not thread-safe; one per stream of points. Cost: O(n^3) per sample in
// the number of cameras of the rig.
class PixelNoiseEstimator {
 public:
  // Throws std::invalid_argument for prior_px <= 0 or non-finite, window < 1, min_samples < 1.
  PixelNoiseEstimator(std::size_t cameras, double prior_px, int window = 2000, int min_samples = 30);
  // One prior per camera (each finite and > 0).
  PixelNoiseEstimator(std::vector<double> priors_px, int window = 2000, int min_samples = 30);
  void add(const TriangulationResult& result);  // ignored unless result.ok()
  double sigma(std::size_t camera) const { return sigma_[camera]; }
  std::span<const double> sigmas() const { return sigma_; }
  std::size_t samples(std::size_t camera) const { return count_[camera]; }

 private:
  void solve();
  std::vector<double> prior_;
  double decay_;
  std::size_t min_samples_;
  Eigen::MatrixXd coef_;
  Eigen::VectorXd err2_;
  std::vector<std::size_t> count_;
  std::vector<double> sigma_;
};

// Residual statistics of one camera over a run: count and quantiles from a histogram of 0.01 px
// bins up to 100 px (larger values fall into the last bin), so memory stays bounded.
class ResidualHistogram {
 public:
  void add(double error_px);
  std::uint64_t count() const { return count_; }
  // q in [0, 1]; 0 when empty. Resolution 0.01 px (linear within a bin).
  double quantile(double q) const;

 private:
  static constexpr double kBin = 0.01;
  static constexpr std::size_t kBins = 10000;
  std::vector<std::uint64_t> bins_;
  std::uint64_t count_ = 0;
};

// Quantile of the chi-square distribution with `dof` (>= 1) degrees of freedom at probability
// p in (0, 1) (regularised incomplete gamma, inverted by bisection to 1e-12 relative).
double chi_square_quantile(int dof, double p);

// Refines `point` to the maximum-likelihood point of the distorted-pixel observations
// (Levenberg-Marquardt, see the header comment): cameras[k] observed pixels[k] with noise
// sigma_px[k]. Returns the outcome; `point` is changed only for kRefined.
RefinementOutcome refine_point(std::span<const domain::CameraModel* const> cameras,
                               std::span<const Eigen::Vector2d> pixels, std::span<const double> sigma_px,
                               Eigen::Vector3d& point, int max_iterations, double min_depth_m,
                               int* iterations = nullptr);

// The solvers on their own, on undistorted pixels: `projections[k]` and `pixels[k]` belong
// together. Returns nullopt if the system is degenerate (fewer than 2 views, parallel rays,
// point at infinity). `iterations` (optional) receives the number of reweighted solves.
std::optional<Eigen::Vector3d> triangulate_linear(
    std::span<const Eigen::Matrix<double, 3, 4>> projections, std::span<const Eigen::Vector2d> pixels);
std::optional<Eigen::Vector3d> triangulate_iterative(
    std::span<const Eigen::Matrix<double, 3, 4>> projections, std::span<const Eigen::Vector2d> pixels,
    int max_iterations, double convergence_m, int* iterations = nullptr);

}  // namespace topspin::vision
