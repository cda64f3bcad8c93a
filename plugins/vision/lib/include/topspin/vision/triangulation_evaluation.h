// Triangulation accuracy against ground truth: the Appendix A Table 3 / Table 4.2 analogue.
//
// Consumes: the true rig (generates the pixels), the rig used to triangulate (the true one, or
// one produced by the calibration), a set of true 3D ball positions (real flights from the
// MPI-IS ball-trajectory data set brought into the table frame, or random points of the flight
// volume), the cameras to use, the method and the pixel noise (Gaussian, per image axis).
// Produces: one row per configuration: points evaluated, 3D error RMS / mean / 95th percentile /
// max (mm), mean reprojection RMS (px) and the fraction the gate rejected, plus a markdown table.
// Deterministic for a seed: linear and iterative rows with the same seed see identical noisy
// pixels, so their difference is the methods' alone.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "topspin/domain/camera_model.h"
#include "topspin/vision/triangulation.h"

namespace topspin::vision {

struct TriangulationEvalRow {
  std::string label;          // e.g. "4 cameras, iterative"
  int cameras = 0;
  TriangulationMethod method = TriangulationMethod::kIterative;
  double noise_px = 0;
  int points = 0;             // triangulated (ok) points
  int attempted = 0;          // points visible in all requested cameras
  double rms_mm = 0, mean_mm = 0, p95_mm = 0, max_mm = 0;
  double median_mm = 0, p90_mm = 0;
  double reprojection_rms_px = 0;  // mean over points of the per-point RMS
  int points_with_rejection = 0;   // solved points from which the gate dropped a camera
  int refined = 0;                 // solved points whose refinement outcome is kRefined
  std::vector<double> sigma_px;    // per requested camera: the pixel noise in use at the end
};

// One configuration of the triangulator for evaluate_triangulation().
struct TriangulationEvalConfig {
  std::string label;                // row label; empty: "<n> cameras, <method>"
  TriangulationOptions options;     // method, gate, refinement...
  // Chi-square gate: estimate each camera's pixel noise online from the accepted points
  // (PixelNoiseEstimator with options.pixel_noise_px as the prior, window 2000) instead of using
  // options.pixel_noise_px throughout.
  bool estimate_noise = false;
  // The true pixel noise of requested camera k is noise_px * noise_scale[k] (empty: all 1), for
  // rigs whose cameras differ in detection noise.
  std::vector<double> noise_scale;
};

// Throws std::invalid_argument if a camera id is in neither rig or fewer than 2 ids are given.
TriangulationEvalRow evaluate_triangulation(const domain::CameraRig& truth, const domain::CameraRig& estimate,
                                            const std::vector<Eigen::Vector3d>& points,
                                            const std::vector<std::string>& camera_ids, TriangulationMethod method,
                                            double noise_px, std::uint64_t seed);

// The same with any options (evaluate_triangulation above uses TriangulationOptions{} with the
// given method: the fixed 4 px gate, no refinement). Points are triangulated in order, so an
// online noise estimate sees them as a run would.
TriangulationEvalRow evaluate_triangulation(const domain::CameraRig& truth, const domain::CameraRig& estimate,
                                            const std::vector<Eigen::Vector3d>& points,
                                            const std::vector<std::string>& camera_ids,
                                            const TriangulationEvalConfig& config, double noise_px, std::uint64_t seed);

// A broadcast-style rig: three 1920x1080 cameras with f = 5600 px about 25 m from the table
// (one behind each end, raised, and one at the side), no distortion: 1 px is about 4.5 mm at
// the ball, so the detection noise of such footage (a few px) is far above the lab's.
domain::CameraRig broadcast_camera_rig();

// Per-axis Gaussian standard deviation whose radial error has the given median
// (median |n| = sigma sqrt(2 ln 2) for a 2D isotropic Gaussian).
double sigma_from_median_radial_error(double median_px);

// Markdown table for the gate comparison: | configuration | attempted | solved | unsolved |
// gate dropped a camera | median | p90 | RMS | max (mm) |
std::string triangulation_gate_table_markdown(const std::vector<TriangulationEvalRow>& rows);

// Every sample of every flight CSV (`t,x,y,z`, metres) under `folder` and its subfolders,
// converted from the data set's frame (x from the launcher end, z up from the floor, table at
// z = 0.745 m) into the table frame: x' = 2.74 - x, y' = -y, z' = z - 0.745 (the conversion the
// data set's README gives). Throws std::runtime_error naming file and line for a bad row.
std::vector<Eigen::Vector3d> load_mpi_flight_points(const std::string& folder);

// Uniform random points in the flight volume: x in [0, 2.74], y in [-0.76, 0.76], z in
// [0.02, 0.6] m.
std::vector<Eigen::Vector3d> flight_volume_points(int n, std::uint64_t seed);

// Markdown table of rows: | configuration | points | RMS | mean | p95 | max | reproj. |
std::string triangulation_table_markdown(const std::vector<TriangulationEvalRow>& rows);

}  // namespace topspin::vision
