// Seeded synthetic flights of a known ball model (ball_model_fit.h's own flight and bounce),
// for the fit's and the calibrate-ball-model command's tests.
#pragma once

#include <random>
#include <string>
#include <vector>

#include "topspin/eval/ball_model_fit.h"

namespace topspin::eval::test {

inline BallModel synthetic_truth_model() {
  BallModel m;
  m.k_d = 0.14;
  m.k_m = 0.0045;
  m.table_z = 0.012;
  m.restitution = 0.9;
  m.tangential = 0.62;
  m.spin_to_v = 0.0025;
  return m;
}

// Launcher-like flights from x ~ 2.9 m toward -x, 100 Hz, 1 mm Gaussian noise, until x < -0.1.
inline std::vector<ObservedFlight> synthetic_flights(const BallModel& model, int count, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  std::normal_distribution<double> noise(0, 0.001);
  std::vector<ObservedFlight> out;
  for (int k = 0; k < count; ++k) {
    const Eigen::Vector3d p0(2.9, 0.3 * u(rng), 0.3 + 0.05 * u(rng));
    const Eigen::Vector3d v0(-5.5 + 0.8 * u(rng), 0.4 * u(rng), 0.8 + 0.4 * u(rng));
    const Eigen::Vector3d w0(60 * u(rng), 120 * u(rng), 40 * u(rng));
    std::vector<double> times;
    for (int i = 0; i < 120; ++i) times.push_back(0.01 * i);
    const auto p = simulate_ball(model, 0.0, p0, v0, w0, times, 0.0005);
    ObservedFlight f;
    f.name = "flight_" + std::to_string(k);
    for (std::size_t i = 0; i < p.size() && p[i].x() > -0.1; ++i)
      f.samples.push_back({times[i], p[i] + Eigen::Vector3d(noise(rng), noise(rng), noise(rng))});
    out.push_back(std::move(f));
  }
  return out;
}

}  // namespace topspin::eval::test
