// Calibration of the ball model to observed flights (positions only, no truth velocities or
// spin): what a lab does with a folder of recorded flights of its own balls and table, and what
// `topspin calibrate-ball-model` and eval/ModelCalibrator (observations input) run.
//
// Consumes: flights as position tracks in the table frame (t [s] increasing, position [m]), e.g.
//           read by eval/CsvFlightSource, and a starting model (the nodes' defaults).
// Produces:
//   fit_ball_model    one Ceres least-squares problem over every usable flight: per flight its
//                     state at the first sample (position, velocity, spin; the spin with a
//                     zero-mean Gaussian prior, since a trajectory shows little of it), shared by
//                     all flights the drag and Magnus factors k_D, k_M of eq. 3.1, the table
//                     height offset (the contact is at ball-centre height table_z + r) and the
//                     bounce: the linear rows e, alpha (= alpha_x = alpha_y) and beta (spin_to_v)
//                     of eq. 3.8, or the friction model (e0 and mu, friction_bounce.h). The other
//                     linear rows (spin out of the contact) are kept: positions do not show them.
//                     The predicted track integrates eq. 3.1 (RK4, steps <= max_step) from the
//                     first sample through every downward crossing of the contact height.
//   score_ball_model  the before/after table: per flight the state fitted to the observations up
//                     to cutoff_x (the net) with the model fixed, the flight predicted to the
//                     hitting plane, against the flight's own later samples (measure_bounce,
//                     plane_crossing of flight_truth.h): bounce point error (horizontal), and
//                     after the bounce the hitting-plane time and position errors; mean, median.
// Bad input: check_flight names why a flight cannot be used (too few samples, too short, a
//   non-finite or huge value, a time step that is not positive, an implied speed above
//   max_speed, no sample above the contact height); such a flight is skipped with that reason
//   in the per-flight diagnostics and never enters the problem. Every parameter is bounded and
//   every flight is checked, so the residuals are finite for everything that is accepted; a
//   residual that would still come out non-finite is replaced by a large finite value and
//   counted (non_finite_residuals), never handed to Ceres.
#pragma once

#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "topspin/eval/flight_truth.h"

namespace topspin::eval {

struct BallModel {
  double k_d = 0.1201, k_m = 3.602e-3;  // eq. 3.1 [1/m], [-]
  double gravity = 9.81;                // m/s^2
  double radius = 0.02;                 // m
  double table_z = 0;                   // m, offset of the table surface in the flights' frame
  bool friction = false;                // bounce: friction model instead of the linear rows
  // Linear rows (ball_bounce.h): e, alpha, beta and the spin rows (kept).
  double restitution = 0.97, tangential = 0.75, spin_to_v = 0.0015;
  double vy_to_wx = -26.0, vx_to_wy = 25.0;
  Eigen::Vector3d spin_keep{0.53, 0.6, 0.9};
  // Friction model (friction_bounce.h): mu, e0, slope, I/(m r^2).
  double friction_mu = 0.25, friction_restitution = 0.93, restitution_slope = 0, inertia_factor = 2.0 / 3.0;
};

struct BallModelFitOptions {
  bool fit_drag = true, fit_magnus = true, fit_bounce = true, fit_table = true;
  double position_sigma = 0.002;  // m, observation noise (weights the position residuals)
  double spin_prior = 30;         // rad/s, stddev of the zero-mean spin prior; <= 0: none
  double max_step = 0.002;        // s, integration step
  int min_samples = 10;           // fewest samples of a usable flight
  double min_duration = 0.05;     // s
  double max_duration = 5.0;      // s
  double max_speed = 60;          // m/s, implied speed between samples
  double max_abs_position = 100;  // m
  int max_iterations = 100;
  // Score: observations up to x >= cutoff_x (the ball flies toward -x), hitting plane x.
  double cutoff_x = 1.37, plane_x = 0.1;
};

struct FlightDiagnostic {
  std::string flight;
  bool used = false;
  std::string reason;  // why skipped (used = false)
};

struct BallModelFitResult {
  bool ok = false;
  std::string message;  // Ceres' verdict or why there was no fit
  BallModel model;      // the fitted model (the initial one where !ok)
  std::vector<FlightDiagnostic> flights;
  int flights_used = 0, iterations = 0;
  double rms_before = 0, rms_after = 0;  // m, position residual over every used sample
  int non_finite_residuals = 0;          // replaced by a finite value (should stay 0)
};

struct ObservedFlight {
  std::string name;
  std::vector<TrackSample> samples;
};

// Empty when the flight is usable, else the reason.
std::string check_flight(const ObservedFlight& flight, const BallModelFitOptions& options, double contact_z);

BallModelFitResult fit_ball_model(std::span<const ObservedFlight> flights, const BallModel& initial,
                                  const BallModelFitOptions& options = {});

struct ScoreStats {
  int n = 0;
  double mean = 0, median = 0;
};
struct BallModelScore {
  int flights = 0, scored = 0;
  ScoreStats bounce_error_m, plane_time_error_s, plane_position_error_m;
};

BallModelScore score_ball_model(std::span<const ObservedFlight> flights, const BallModel& model,
                                const BallModelFitOptions& options = {});

// The predicted positions at `times` (increasing, >= t0) from a state at t0: the model's flight
// and bounces, as used by the fit (for tests and synthetic data).
std::vector<Eigen::Vector3d> simulate_ball(const BallModel& model, double t0, const Eigen::Vector3d& p0,
                                           const Eigen::Vector3d& v0, const Eigen::Vector3d& w0,
                                           std::span<const double> times, double max_step = 0.002);

// Every residual of the fit problem at the initial guess and at the fitted model (for tests):
// the count of values evaluated and of non-finite ones.
struct ResidualCheck {
  std::size_t evaluated = 0, non_finite = 0;
};
ResidualCheck check_fit_residuals(std::span<const ObservedFlight> flights, const BallModel& model,
                                  const BallModelFitOptions& options = {});

}  // namespace topspin::eval
