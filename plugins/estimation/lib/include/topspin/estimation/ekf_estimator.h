// EkfEstimator: extended Kalman filter on the ball state s = [p, v] with the physical flight
// model as state transition (dissertation Algorithm 2, ch. 3.2; Appendix A eq. 12).
//
// Consumes: Observations of one flight segment; the spin input (set_spin, rad/s), used in the
//           transition (Magnus term).
// Produces: StateEstimate with p, v at the latest observation; covariance() gives the 6x6 state
//           covariance.
//
// Algorithm: each observation at t_n: propagate x and P from t_{n-1} with the flight model in
// sub-steps of at most `max_step` (Euler as eq. 3.7 / Appendix A eq. 12, or RK4); the transition
// Jacobian A is the exact derivative of that discrete map (tangent-linear of the Euler or RK4
// step, using da/dv of eq. 3.1); P = A P A^T + Q; then the standard update with H = [I3 0],
// R = sigma_m^2 I3, in Joseph form. Q is the discretised white-noise acceleration model
// q * [[dt^3/3, dt^2/2], [dt^2/2, dt]] (x) I3 per propagation interval.
// Initialisation (Algorithm 2 lines 3-4): after `init_observations` observations, p and v come
// from a least-squares line through them with gravity removed; P0 = diag(sigma_p0^2, sigma_v0^2).
// Before that line is used, each initial observation must be predicted by the line through the
// others (leave-one-out, init_outlier_threshold); otherwise one more observation is awaited and
// the odd one dropped (a hand detection at the start of a rally stroke; docs/estimation.md).
//
// Tunable options that matter: process_noise (model error: drag/Magnus/spin mismatch),
// measurement_stddev (camera noise), initial_velocity_stddev. The filter is sensitive to them
// (ch. 3.2: "highly sensitive to the initialization and the model of process").
#pragma once

#include <vector>

#include <Eigen/Core>

#include "topspin/domain/ball_flight_model.h"
#include "topspin/estimation/state_estimator.h"

namespace topspin::estimation {

struct EkfOptions {
  // Standard deviation of the position measurement noise per axis [m] (R = sigma^2 I3).
  // Default 0.003 (triangulation error 2-3 mm, Appendix A Table 3).
  double measurement_stddev = 0.003;
  // White-noise acceleration spectral density q [m^2/s^3] of the process noise Q. Covers model
  // error (drag, Magnus, spin estimate). Default 0.5; 0 trusts the model completely.
  double process_noise = 0.5;
  // Initial standard deviation of the position [m] and velocity [m/s]. Defaults 0.005 / 1.0.
  double initial_position_stddev = 0.005;
  double initial_velocity_stddev = 1.0;
  // Observations used for the initial state (>= 2). Default 3.
  int init_observations = 3;
  // Consistency check of the initial observations [m]: each must be predicted within this
  // distance by the gravity line through the others (leave-one-out). If one is not (a hand
  // detection that reached the start of a flight), the filter waits for one more observation
  // and initialises from the best consistent subset of init_observations, dropping the odd one
  // (at most 2 extra observations are waited for; then the oldest is dropped). Costs one frame
  // only when the check fails. Default 0.03; 0 disables the check.
  double init_outlier_threshold = 0.03;
  // The filter reports kNoEstimate until it has used this many observations (>= init).
  // Default 3.
  int min_observations = 3;
  // Longest propagation sub-step [s] (> 0). Default 0.002.
  double max_step = 0.002;
  // Integrator of the transition. Default RK4; kEuler reproduces eq. 12 of Appendix A.
  domain::Integrator integrator = domain::Integrator::kRk4;
};

class EkfEstimator final : public StateEstimator {
 public:
  // Throws std::invalid_argument on invalid options.
  explicit EkfEstimator(const domain::BallFlightModel& model, const EkfOptions& options = {});

  std::string_view name() const override { return "ekf"; }
  const EkfOptions& options() const { return options_; }
  // State covariance of [p, v] (zero before initialisation).
  const Eigen::Matrix<double, 6, 6>& covariance() const { return p_; }

  // The discrete transition over dt (sub-stepped) and its Jacobian d x(t+dt) / d x(t);
  // exposed for tests.
  Eigen::Matrix<double, 6, 1> propagate(const Eigen::Matrix<double, 6, 1>& x, double dt,
                                        Eigen::Matrix<double, 6, 6>* jacobian) const;

 protected:
  StateEstimate accept(const Observation& obs) override;
  void on_reset() override;

 private:
  // Initialisation consistency (init_outlier_threshold): true if init_buffer_ (possibly reduced
  // to the best consistent subset) may initialise the filter now.
  bool choose_consistent_init();

  domain::BallFlightModel model_;
  EkfOptions options_;
  bool initialised_ = false;
  std::vector<Observation> init_buffer_;
  Eigen::Matrix<double, 6, 1> x_ = Eigen::Matrix<double, 6, 1>::Zero();
  Eigen::Matrix<double, 6, 6> p_ = Eigen::Matrix<double, 6, 6>::Zero();
  double t_ = 0;
  int used_ = 0;
};

}  // namespace topspin::estimation
