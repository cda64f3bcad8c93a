// Spin from a sequence of logo positions (dissertation Appendix B = Tebbe et al. ICRA 2020,
// section II-E; used for both logo methods, II and III).
//
// Consumes: the logo centre of one pass of the ball under the spin camera, frame by frame: the
// frame's time and, where the logo method found it, the logo's direction on the unit sphere in
// one fixed frame (the table frame, or a camera's view frame: the spin comes out in that frame).
// Frames without a visible logo are kept too: they tell the fit where the logo was hidden.
// Produces: LogoSpinEstimate: the angular velocity w [rad/s], its covariance, a confidence in
// [0, 1] and a status with the reason when there is no estimate.
//
// Algorithm (II-E, with the choices the paper leaves open):
//  1. Plane through the visible positions (least squares: the normal is the eigenvector of the
//     smallest eigenvalue of their scatter): the logo turns on a circle of the sphere, its
//     plane's normal is the rotation axis.
//  2. Angles of the positions about the normal; the change between consecutive visible frames
//     in (-pi, pi]. The normal's sign is chosen so that the median change is positive (the
//     right-hand rule: w = rate * normal).
//  3. Hidden frames: where the logo was not found on two or more frames in a row, the ball
//     turned through the hidden side and the change is the long way round (2 pi - |change|, the
//     paper's rule); where consecutive frames give a rate, every change is instead unwrapped to
//     the multiple of 2 pi nearest that rate's prediction (the paper's rule is the special case).
//  4. A line through the accumulated angles over time; its slope is the rate.
//  5. Outliers (a crop over the net's white tape, a logo method's mistake): positions farther
//     from the fitted circle at their time than three robust standard deviations (and than three
//     position_noise) are left out and the fit repeated (twice at most).
// Uncertainty: the rate's from the line's residuals; the axis's from the plane: tilting the
// normal toward the k-th in-plane direction costs the points' spread along it, so its variance
// is (lambda_0 + position_noise^2) / (n lambda_k). A logo that turns about itself (close to the
// axis: sidespin seen from above) spreads little, and its axis variance is large: a fusing node
// then leans on the trajectory. confidence = exp(-sqrt(trace(covariance)) / confidence_scale).
// No estimate (confidence 0, a status that names the reason, never a made-up spin): fewer than
// min_visible visible positions; a logo visible in every second frame only (the rotation per
// frame is near half a turn: above the camera's Nyquist limit the sense is ambiguous); a rate
// beyond max_rate; non-finite input.
#pragma once

#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

namespace topspin::estimation {

struct LogoPoint {
  double t = 0;                                        // s, frame time
  bool visible = false;                                // the method found the logo
  Eigen::Vector3d direction = Eigen::Vector3d::Zero(); // unit, where visible
};

struct LogoSpinFitOptions {
  // Fewest visible positions for an estimate. Default 6.
  int min_visible = 6;
  // Standard deviation of one logo position [rad]: the floor of the axis uncertainty. Default
  // 0.06 (3.4 deg; a loose bound on the logo methods' error, docs/spin.md).
  double position_noise = 0.06;
  // Scale of the confidence [rad/s]. Default 30 (the Magnus fit's).
  double confidence_scale = 30.0;
  // Rates above this are refused [rad/s]. Default 1500.
  double max_rate = 1500.0;
  // Fraction of the pass's frames that must alternate visible / hidden for the pass to count as
  // aliased (logo only in every second frame). Default 0.8.
  double aliasing_fraction = 0.8;
  // Throws std::invalid_argument when out of range.
  void validate() const;
};

enum class LogoSpinStatus {
  kEstimate,
  kTooFewVisible,   // fewer than min_visible visible positions
  kAliased,         // visible in every second frame only: above the Nyquist limit
  kTooFast,         // the fitted rate exceeds max_rate
  kBadInput,        // non-finite or non-increasing times, or non-unit directions
};
std::string_view to_string(LogoSpinStatus status);

struct LogoSpinEstimate {
  LogoSpinStatus status = LogoSpinStatus::kTooFewVisible;
  Eigen::Vector3d spin = Eigen::Vector3d::Zero();             // rad/s (zero without an estimate)
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();       // rad^2/s^2
  double confidence = 0;                                      // [0, 1]
  double rate = 0;                                            // rad/s (signed along axis)
  Eigen::Vector3d axis = Eigen::Vector3d::Zero();             // unit
  double plane_rms = 0;                                       // rad, distance of the positions to the plane
  double rate_rms = 0;                                        // rad, residual of the angle line
  int visible = 0, frames = 0;
  int outliers = 0;                                           // visible positions left out of the fit
  std::string reason;                                         // why there is no estimate
  bool has_estimate() const { return status == LogoSpinStatus::kEstimate; }
};

// Fits the spin to one pass (points in time order).
LogoSpinEstimate fit_logo_spin(std::span<const LogoPoint> points, const LogoSpinFitOptions& options = {});

// The logo positions of a stream, split into passes of the ball under the camera: a point more
// than `pass_gap` [s] after the previous one, or after a split() (a bounce: the spin changed),
// starts a new pass. Refits the current pass on every point.
class LogoPassTracker {
 public:
  // Throws std::invalid_argument on bad options or a pass_gap <= 0.
  LogoPassTracker(LogoSpinFitOptions options, double pass_gap);
  // Adds a point; returns the current pass's estimate. Points not later than the previous one
  // are refused (status kBadInput, the pass is unchanged).
  const LogoSpinEstimate& add(const LogoPoint& point);
  // The next point starts a new pass.
  void split() { split_ = true; }
  const LogoSpinEstimate& current() const { return current_; }
  // Time of the current pass's first and last point (nothing before the first point).
  std::optional<double> pass_start() const;
  std::optional<double> pass_end() const;
  int passes() const { return passes_; }

 private:
  LogoSpinFitOptions options_;
  double pass_gap_;
  std::vector<LogoPoint> pass_;
  LogoSpinEstimate current_;
  bool split_ = false;
  int passes_ = 0;
};

}  // namespace topspin::estimation
