// The dissertation's published figures that the evaluation compares against (facts from
// J. Tebbe, dissertation, Tuebingen 2022), keyed by the ball-machine setting names of
// plugins/sim ("backspin_low" ... "topspin_high").
//   Table 4.6  hitting-point error, observations up to the middle of the table (the net), 50
//              machine balls per setting: position [mm] and time [ms] for the polynomial state
//              fit, the Levenberg-Marquardt optimisation and the EKF;
//   Table III  (Appendix B) bounce-point error [mm] with the fitted spin and without spin, 10
//              trajectories per setting (mean and standard deviation);
//   Table 4.4  spin classification accuracy [%] of the four methods: background subtraction,
//              background subtraction + segment fit, CNN, trajectory (Magnus) fitting;
//   Table 4.3  per-image logo results: vector angle error [deg] of the image processing
//              pipeline (with the segment fit; 5.77 without it, Appendix B V) and of the CNN,
//              the CNN's geodesic error [deg], time per image [ms].
#pragma once

#include <optional>
#include <string>

namespace topspin::eval {

struct Table46Row {
  double poly_pos, poly_t, lm_pos, lm_t, ekf_pos, ekf_t;  // mm, ms
  double best_pos() const;  // the best of the three positions: the per-setting goal
};
struct Table3Row {
  double with_spin, with_spin_std, without_spin, without_spin_std;  // mm
};

std::optional<Table46Row> dissertation_table_4_6(const std::string& setting);
std::optional<Table3Row> dissertation_table_iii(const std::string& setting);
std::optional<double> dissertation_table_4_4_trajectory(const std::string& setting);  // percent

enum class SpinMethod { kBackgroundSubtraction, kSegmentFit, kCnn, kTrajectory };
// Table 4.4 [%] for a method and a setting, or "all" for the method's total.
std::optional<double> dissertation_table_4_4(SpinMethod method, const std::string& setting);
struct Table43Row {
  std::optional<double> geodesic_deg;
  double vector_angle_deg;
  double time_ms;
  const char* hardware;
};
Table43Row dissertation_table_4_3(SpinMethod method);  // kBackgroundSubtraction, kSegmentFit or kCnn

}  // namespace topspin::eval
