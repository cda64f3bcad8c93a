// libFuzzer target: arbitrary observation streams through the whole estimation pipeline
// (OutlierFilter -> FlightSegmenter -> spin fit -> each estimator -> predict_to_plane, and the
// curve fit's polynomial prediction). Invariant: no crash, no non-finite number in any output.
//
// Input: byte 0 selects the estimator (bits 0-1), the outlier filter (bit 2) and the spin source
// (bit 3); then records of 9 bytes: a mode byte, dt (uint16, 0.1 ms units), x, y, z (int16, mm).
// Mode values inject bad data: 1 NaN position, 2 infinite position, 3 huge position (1e300),
// 4 time going back by dt, 5 repeated time, 6 NaN time; everything else is a normal sample.
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <memory>
#include <vector>

#include "topspin/domain/ball_physics.h"
#include "topspin/estimation/curve_fit_estimator.h"
#include "topspin/estimation/ekf_estimator.h"
#include "topspin/estimation/flight_tracker.h"
#include "topspin/estimation/lm_state_estimator.h"
#include "topspin/domain/ball_bounce.h"
#include "topspin/estimation/magnus_spin_fit.h"
#include "topspin/estimation/polynomial_state_estimator.h"

namespace {

using topspin::estimation::Observation;

void require(bool ok) {
  if (!ok) std::abort();
}

void check_state(const topspin::domain::BallState& s) { require(s.is_finite()); }

void check_prediction(const topspin::domain::BallPrediction& p) {
  check_state(p.final_state);
  if (p.hit) check_state(*p.hit);
  for (const auto& c : p.contacts) {
    check_state(c.before);
    check_state(c.after);
  }
  for (const auto& s : p.samples) check_state(s);
  require(!p.message.empty());
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  const std::uint8_t config = data[0];
  const topspin::domain::BallFlightModel model;
  std::unique_ptr<topspin::estimation::StateEstimator> est;
  topspin::estimation::LmStateOptions lm;
  lm.max_iterations = 5;  // keep each input fast
  lm.window = 12;
  switch (config & 3) {
    case 0: est = std::make_unique<topspin::estimation::EkfEstimator>(model); break;
    case 1: est = std::make_unique<topspin::estimation::PolynomialStateEstimator>(); break;
    case 2: est = std::make_unique<topspin::estimation::LmStateEstimator>(model, lm); break;
    default: est = std::make_unique<topspin::estimation::CurveFitEstimator>(model); break;
  }
  topspin::estimation::FlightTrackerOptions opts;
  opts.use_outlier_filter = (config & 4) != 0;
  opts.outlier.startup_count = 8;
  opts.spin_source = (config & 8) ? topspin::estimation::SpinSource::kMagnusFit
                                  : topspin::estimation::SpinSource::kConstant;
  opts.spin_fit.max_observations = 40;
  opts.prediction.max_duration = 0.5;
  opts.prediction.step = 5e-3;
  opts.prediction.record_samples = (config & 16) != 0;
  topspin::estimation::FlightTracker tracker(std::move(est), model, opts);
  topspin::estimation::CurveFitEstimator curve(model);
  std::vector<Observation> all;

  double t = 0;
  std::size_t count = 0;
  for (std::size_t i = 1; i + 9 <= size && count < 150; i += 9, ++count) {
    const std::uint8_t mode = data[i];
    std::uint16_t dt_raw;
    std::int16_t xyz[3];
    std::memcpy(&dt_raw, data + i + 1, 2);
    std::memcpy(xyz, data + i + 3, 6);
    const double dt = dt_raw * 1e-4;
    Observation o;
    o.position = Eigen::Vector3d(xyz[0], xyz[1], xyz[2]) * 1e-3;
    switch (mode) {
      case 1: o.position.y() = std::numeric_limits<double>::quiet_NaN(); o.t = t + dt; break;
      case 2: o.position.z() = std::numeric_limits<double>::infinity(); o.t = t + dt; break;
      case 3: o.position.x() = 1e300; o.t = t + dt; break;
      case 4: o.t = t - dt; break;
      case 5: o.t = t; break;
      case 6: o.t = std::numeric_limits<double>::quiet_NaN(); break;
      default: o.t = t + dt; break;
    }
    if (std::isfinite(o.t) && o.t > t) t = o.t;
    for (const auto& u : tracker.add(o)) {
      check_state(u.estimate.state);
      require(u.spin_used.allFinite());
      require(u.spin_fit.spin.allFinite());
      if (u.estimate.status == topspin::estimation::EstimateStatus::kNoEstimate)
        require(u.estimate.state.velocity == Eigen::Vector3d::Zero());
      if (u.prediction) check_prediction(*u.prediction);
    }
    const auto e = curve.update(o);
    check_state(e.state);
    if (e.has_estimate() && (count % 8) == 0) check_prediction(curve.predict());
    all.push_back(o);
  }
  for (const auto& u : tracker.flush()) check_state(u.estimate.state);
  const auto spin = topspin::estimation::fit_spin(all, model);
  require(spin.spin.allFinite());
  require(std::isfinite(spin.confidence) && spin.confidence >= 0 && spin.confidence <= 1);
  // The prior's weight by cross-validation, and the fit through a bounce at the middle time.
  topspin::estimation::SpinFitOptions cv;
  cv.prior_weight = topspin::estimation::SpinPriorWeight::kCrossValidation;
  const auto cv_spin = topspin::estimation::fit_spin(all, model, cv);
  require(cv_spin.spin.allFinite());
  require(std::isfinite(cv_spin.confidence) && cv_spin.confidence >= 0 && cv_spin.confidence <= 1);
  if (!all.empty()) {
    const std::size_t half = all.size() / 2;
    topspin::estimation::BounceConstraint bc;
    bc.time = all[half].t;
    bc.velocity_before = Eigen::Vector3d(-4.0, 0.1, -2.0);
    bc.bounce = [](const topspin::domain::BallState& b) { return topspin::domain::apply_bounce(b); };
    const auto pre = topspin::estimation::fit_spin(std::span(all).first(half), model);
    const auto tb = topspin::estimation::fit_spin_through_bounce(pre, std::span(all).subspan(half), model, bc);
    require(tb.before.spin.allFinite() && tb.spin_after.allFinite());
    require(std::isfinite(tb.before.confidence) && tb.before.confidence >= 0 && tb.before.confidence <= 1);
    if (tb.before.status == topspin::estimation::SpinFitStatus::kNoEstimate)
      require(tb.before.confidence == 0 && !tb.before.warning.empty());
  }
  return 0;
}
