// OrientationTrack: the ball's true orientation along its truth samples, so that a rendered
// camera can draw the printed logo (topspin/domain/ball_logo.h) where the spin has turned it.
//
// Consumes: the truth samples in time order (time, spin); new_ball() when a ball is put into
// play (a ball machine ball or a serve; a rally stroke keeps turning the same ball).
// Produces: table_from_ball at each sample. A new ball starts at a uniformly random orientation
// (seeded); between two samples the ball turns at the mean of their spins (the midpoint rule:
// the spin changes slowly in flight, and a contact gives two samples at the same instant, so the
// step over a contact has zero length).
#pragma once

#include <cstdint>
#include <optional>
#include <random>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "topspin/domain/ball_logo.h"

namespace topspin::sim {

class OrientationTrack {
 public:
  explicit OrientationTrack(std::uint64_t seed) : rng_(seed) {}

  void new_ball() { orientation_.reset(); }

  // The orientation at time t [s] (t not before the previous sample's; an older one is treated
  // as the same instant).
  Eigen::Quaterniond advance(double t, const Eigen::Vector3d& spin) {
    if (!orientation_) {
      std::normal_distribution<double> n;
      Eigen::Quaterniond q(n(rng_), n(rng_), n(rng_), n(rng_));
      orientation_ = q.norm() > 1e-9 ? q.normalized() : Eigen::Quaterniond::Identity();
    } else if (t > t_) {
      orientation_ = domain::rotate_by_spin(*orientation_, 0.5 * (spin_ + spin), t - t_);
    }
    if (t > t_ || !started_) t_ = t;
    started_ = true;
    spin_ = spin;
    return *orientation_;
  }

 private:
  std::mt19937_64 rng_;
  std::optional<Eigen::Quaterniond> orientation_;
  double t_ = 0;
  bool started_ = false;
  Eigen::Vector3d spin_ = Eigen::Vector3d::Zero();
};

}  // namespace topspin::sim
