// EkfEstimator start-up with a hand detection at the start of a flight (EkfOptions::
// init_outlier_threshold): the estimators start a flight at the first observation of a new
// flight id, and when the player's hand is detected in the very first frame after the stroke
// where the old ball would have been, the outlier filter cannot tell it from the old flight
// going on (hand_outliers_test.cpp); the EKF's initial line then rested on the hand. The
// leave-one-out check waits for one more observation and drops the odd one.
#include <cmath>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "test_support.h"
#include "topspin/estimation/ekf_estimator.h"

namespace topspin::ball_test {
namespace {

using estimation::EkfEstimator;
using estimation::EkfOptions;

struct StartResult {
  int first_estimate_at = -1;      // index of the observation that gave the first estimate
  double velocity_error = 0;       // |v - v_true| of the first estimate [m/s]
};

// A stroke toward the robot, seeded; hand: the first observation is 5-25 cm off on the +x side.
StartResult start(std::uint64_t seed, bool hand, double threshold) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::normal_distribution<double> n01(0.0, 1.0);
  const domain::BallFlightModel m;
  BallState s0;
  s0.position = Eigen::Vector3d(2.8, 0.4 * u(rng) - 0.2, 0.3);
  s0.velocity = Eigen::Vector3d(-4.5 - 2.5 * u(rng), 0.8 * u(rng) - 0.4, 0.5 + 1.5 * u(rng));
  const TruthFlight truth = simulate_truth(m, s0, 0.1);
  std::vector<Observation> obs = observe(truth, 0.0025, seed + 1000);
  if (hand) {
    const Eigen::Vector3d dir = Eigen::Vector3d(1.0, 0.7 * n01(rng), 0.7 * n01(rng)).normalized();
    obs[0].position = truth.samples[0].state.position + (0.05 + 0.2 * u(rng)) * dir;
  }
  EkfOptions o;
  o.init_outlier_threshold = threshold;
  EkfEstimator ekf(m, o);
  StartResult r;
  for (std::size_t i = 0; i < obs.size(); ++i) {
    const auto e = ekf.update(obs[i]);
    if (e.has_estimate()) {
      r.first_estimate_at = static_cast<int>(i);
      r.velocity_error = (e.state.velocity - truth.samples[i].state.velocity).norm();
      break;
    }
  }
  return r;
}

TEST(EkfStartUp, AHandDetectionFirstDoesNotSetTheInitialVelocity) {
  int bad_with = 0, bad_without = 0, late = 0;
  for (std::uint64_t s = 1; s <= 100; ++s) {
    const StartResult with = start(s, true, 0.03);
    const StartResult without = start(s, true, 0.0);
    ASSERT_GE(with.first_estimate_at, 0);
    ASSERT_GE(without.first_estimate_at, 0);
    if (with.velocity_error > 1.0) ++bad_with;
    if (without.velocity_error > 1.0) ++bad_without;
    if (with.first_estimate_at > 3) ++late;  // the hand costs one frame, not more
  }
  std::printf("initial velocity error > 1 m/s: %d of 100 with the check, %d without; later than frame 3: %d\n",
              bad_with, bad_without, late);
  EXPECT_GT(bad_without, 80);  // the failure case: the hand sets the initial velocity
  EXPECT_LE(bad_with, 3);
  EXPECT_LE(late, 5);
}

TEST(EkfStartUp, ACleanStartIsNotDelayed) {
  int delayed = 0;
  double worst = 0;
  for (std::uint64_t s = 1; s <= 100; ++s) {
    const StartResult r = start(s, false, 0.03);
    const StartResult plain = start(s, false, 0.0);
    ASSERT_EQ(plain.first_estimate_at, 2);
    if (r.first_estimate_at != 2) ++delayed;
    else EXPECT_DOUBLE_EQ(r.velocity_error, plain.velocity_error);
    worst = std::max(worst, r.velocity_error);
  }
  EXPECT_LE(delayed, 5);  // a false alarm costs one frame
  EXPECT_LT(worst, 1.5);
}

}  // namespace
}  // namespace topspin::ball_test
