// Ground truth of a recorded flight from its own samples ("the later part of a recorded
// flight"): where and when it bounced, where and when it crossed the hitting plane, and when it
// passed an x position (the cutoffs "observations up to the first quarter / the net").
//
// Consumes: the samples of one flight (t [s], position [m], table frame, time increasing), e.g.
//           the observations of a real flight, or dense simulator truth states.
// Produces:
//   measure_bounce   the first table contact: local polynomial fits on both sides of the lowest
//                    sample (before: a quadratic per axis over up to pre_window samples; after:
//                    x, y linear and z a parabola with the pre-contact curvature over up to
//                    post_window samples); the contact time is where the two z curves meet, the
//                    samples are re-split at that time and the fit repeated (4 passes). The
//                    contact point is the pre-contact fit at that time (ball centre); valid only
//                    if the ball falls before and rises after, and the point lies over the table
//                    at most max_height above it. Noise of 2 mm gives ~1-2 mm and ~0.5 ms.
//   crossing_time    the first time the ball, flying toward -x, is at x <= x_c (linear
//                    interpolation between the samples around it); from a given index on.
//   plane_crossing   time and point of the first crossing of x = plane_x toward -x after an
//                    index (linear interpolation).
// Used by eval/PredictionEvaluator when no simulator labels give the truth (real flights).
#pragma once

#include <optional>
#include <span>

#include <Eigen/Core>

#include "topspin/domain/table.h"

namespace topspin::eval {

struct TrackSample {
  double t = 0;                                        // s
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  // m
};

struct BounceMeasureOptions {
  int pre_window = 12;       // samples fitted before the contact
  int post_window = 8;       // samples fitted after it
  int min_pre = 6;           // fewest samples before
  int min_post = 3;          // fewest samples after
  double max_height = 0.1;   // m, highest contact point (ball centre) above the surface
  double table_margin = 0.05;  // m, around the table
  domain::TableGeometry table;
};

struct MeasuredBounce {
  bool valid = false;
  double t = 0;                                          // s, contact time
  Eigen::Vector3d point = Eigen::Vector3d::Zero();       // m, ball centre at contact
  Eigen::Vector3d v_before = Eigen::Vector3d::Zero();    // m/s
  Eigen::Vector3d v_after = Eigen::Vector3d::Zero();     // m/s
  std::size_t first_post_index = 0;                      // first sample after the contact
};

MeasuredBounce measure_bounce(std::span<const TrackSample> track, const BounceMeasureOptions& options = {});

std::optional<double> crossing_time(std::span<const TrackSample> track, double x, std::size_t from = 0);

std::optional<TrackSample> plane_crossing(std::span<const TrackSample> track, double plane_x, std::size_t from = 0);

}  // namespace topspin::eval
