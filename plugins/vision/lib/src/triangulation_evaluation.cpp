// Triangulation accuracy evaluation (triangulation_evaluation.h).
#include "topspin/vision/triangulation_evaluation.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <optional>
#include <random>
#include <sstream>
#include <stdexcept>

namespace topspin::vision {

TriangulationEvalRow evaluate_triangulation(const domain::CameraRig& truth, const domain::CameraRig& estimate,
                                            const std::vector<Eigen::Vector3d>& points,
                                            const std::vector<std::string>& camera_ids, TriangulationMethod method,
                                            double noise_px, std::uint64_t seed) {
  TriangulationEvalConfig config;
  config.options.method = method;
  return evaluate_triangulation(truth, estimate, points, camera_ids, config, noise_px, seed);
}

TriangulationEvalRow evaluate_triangulation(const domain::CameraRig& truth, const domain::CameraRig& estimate,
                                            const std::vector<Eigen::Vector3d>& points,
                                            const std::vector<std::string>& camera_ids,
                                            const TriangulationEvalConfig& config, double noise_px, std::uint64_t seed) {
  if (camera_ids.size() < 2) throw std::invalid_argument("evaluate_triangulation: need >= 2 cameras");
  domain::CameraRig true_sel, est_sel;
  for (const auto& id : camera_ids) {
    const auto* t = truth.find(id);
    const auto* e = estimate.find(id);
    if (!t || !e) throw std::invalid_argument("evaluate_triangulation: camera '" + id + "' missing from a rig");
    true_sel.cameras.push_back(*t);
    est_sel.cameras.push_back(*e);
  }
  const TriangulationMethod method = config.options.method;
  const Triangulator tri(est_sel, config.options);
  std::optional<PixelNoiseEstimator> noise_estimate;
  if (config.estimate_noise) noise_estimate.emplace(est_sel.cameras.size(), config.options.pixel_noise_px, 2000);
  if (!config.noise_scale.empty() && config.noise_scale.size() != camera_ids.size()) {
    throw std::invalid_argument("evaluate_triangulation: noise_scale needs one value per camera");
  }
  TriangulationEvalRow row;
  row.cameras = static_cast<int>(camera_ids.size());
  row.method = method;
  row.noise_px = noise_px;
  row.label = !config.label.empty()
                  ? config.label
                  : std::to_string(row.cameras) + " cameras, " +
                        (method == TriangulationMethod::kLinear ? "linear" : "iterative");
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0.0, 1.0);
  std::vector<double> errors;
  double reproj_sum = 0;
  std::vector<PixelObservation> obs;
  for (const auto& p : points) {
    obs.clear();
    // Draw the noise for every camera first, so every method sees the same pixels.
    Eigen::Matrix<double, 2, Eigen::Dynamic> n(2, static_cast<Eigen::Index>(true_sel.cameras.size()));
    for (Eigen::Index c = 0; c < n.cols(); ++c) {
      const double scale = config.noise_scale.empty() ? 1.0 : config.noise_scale[static_cast<std::size_t>(c)];
      n.col(c) = Eigen::Vector2d(noise(rng), noise(rng)) * noise_px * scale;
    }
    bool visible = true;
    for (std::size_t c = 0; c < true_sel.cameras.size() && visible; ++c) {
      const auto px = true_sel.cameras[c].project(p);
      if (!px || !true_sel.cameras[c].in_image(*px)) {
        visible = false;
        break;
      }
      obs.push_back({c, *px + n.col(static_cast<Eigen::Index>(c))});
    }
    if (!visible) continue;
    ++row.attempted;
    const auto r = noise_estimate ? tri.triangulate(obs, noise_estimate->sigmas()) : tri.triangulate(obs);
    if (noise_estimate) noise_estimate->add(r);
    if (!r.ok()) continue;
    errors.push_back(1000 * (r.point - p).norm());
    reproj_sum += r.rms_error_px;
    if (!r.cameras_rejected.empty()) ++row.points_with_rejection;
    if (r.refinement == RefinementOutcome::kRefined) ++row.refined;
  }
  for (std::size_t c = 0; c < est_sel.cameras.size(); ++c) {
    row.sigma_px.push_back(noise_estimate ? noise_estimate->sigma(c) : config.options.pixel_noise_px);
  }
  row.points = static_cast<int>(errors.size());
  if (!errors.empty()) {
    double sum = 0, sum_sq = 0;
    for (double e : errors) {
      sum += e;
      sum_sq += e * e;
    }
    row.rms_mm = std::sqrt(sum_sq / errors.size());
    row.mean_mm = sum / errors.size();
    std::sort(errors.begin(), errors.end());
    auto rank = [&](double q) {
      return errors[std::min(errors.size() - 1, static_cast<std::size_t>(std::ceil(q * errors.size())) - 1)];
    };
    row.p95_mm = rank(0.95);
    row.p90_mm = rank(0.90);
    row.median_mm = errors.size() % 2 ? errors[errors.size() / 2]
                                      : 0.5 * (errors[errors.size() / 2 - 1] + errors[errors.size() / 2]);
    row.max_mm = errors.back();
    row.reprojection_rms_px = reproj_sum / errors.size();
  }
  return row;
}

domain::CameraRig broadcast_camera_rig() {
  domain::CameraRig rig;
  const Eigen::Vector3d target(1.37, 0.0, 0.2);
  const struct {
    const char* id;
    Eigen::Vector3d eye;
  } poses[] = {
      {"end_near", {1.37 - 25.0, 1.5, 7.0}},  // behind the robot's end, raised, a little off axis
      {"end_far", {1.37 + 24.0, -2.0, 8.0}},  // behind the far end
      {"side", {1.0, -24.5, 6.0}},            // at the side, across the net
  };
  for (const auto& p : poses) {
    domain::CameraModel c;
    c.id = p.id;
    c.description = "broadcast-style camera, 1920x1080, f = 5600 px (synthetic)";
    c.width = 1920;
    c.height = 1080;
    c.fps = 50;
    c.exposure_s = 0.002;
    c.intrinsics.fx = c.intrinsics.fy = 5600;
    c.intrinsics.cx = 959.5;
    c.intrinsics.cy = 539.5;
    c.table_from_camera = domain::look_at(p.eye, target);
    rig.cameras.push_back(c);
  }
  return rig;
}

double sigma_from_median_radial_error(double median_px) { return median_px / std::sqrt(2.0 * std::log(2.0)); }

std::string triangulation_gate_table_markdown(const std::vector<TriangulationEvalRow>& rows) {
  std::ostringstream o;
  o << "| configuration | attempted | solved | unsolved | gate dropped a camera | median (mm) | p90 (mm) | RMS (mm) | "
       "max (mm) |\n";
  o << "|---|---|---|---|---|---|---|---|---|\n";
  o << std::fixed;
  for (const auto& r : rows) {
    o << "| " << r.label << " | " << r.attempted << " | " << r.points << " | " << (r.attempted - r.points) << " | "
      << r.points_with_rejection << " | " << std::setprecision(2) << r.median_mm << " | " << r.p90_mm << " | "
      << r.rms_mm << " | " << r.max_mm << " |\n";
  }
  return o.str();
}

std::vector<Eigen::Vector3d> load_mpi_flight_points(const std::string& folder) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!fs::is_directory(folder, ec)) throw std::runtime_error(folder + ": not a directory");
  std::vector<fs::path> files;
  for (const auto& e : fs::recursive_directory_iterator(folder, ec)) {
    if (e.is_regular_file() && e.path().extension() == ".csv" && e.path().filename() != "index.csv") files.push_back(e.path());
  }
  std::sort(files.begin(), files.end());
  std::vector<Eigen::Vector3d> out;
  for (const auto& f : files) {
    std::ifstream in(f);
    std::string line;
    int line_no = 0;
    while (std::getline(in, line)) {
      ++line_no;
      if (line.empty() || line[0] == '#' || line.rfind("t,", 0) == 0) continue;
      double v[4];
      std::size_t start = 0;
      for (int k = 0; k < 4; ++k) {
        const std::size_t comma = line.find(',', start);
        const std::string field = line.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
        const auto res = std::from_chars(field.data(), field.data() + field.size(), v[k]);
        if (field.empty() || res.ec != std::errc() || !std::isfinite(v[k]) || (k < 3 && comma == std::string::npos)) {
          throw std::runtime_error(f.string() + ":" + std::to_string(line_no) + ": expected t,x,y,z");
        }
        start = comma + 1;
      }
      out.emplace_back(2.74 - v[1], -v[2], v[3] - 0.745);
    }
  }
  return out;
}

std::vector<Eigen::Vector3d> flight_volume_points(int n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> ux(0.0, 2.74), uy(-0.76, 0.76), uz(0.02, 0.6);
  std::vector<Eigen::Vector3d> out;
  out.reserve(static_cast<std::size_t>(std::max(n, 0)));
  for (int i = 0; i < n; ++i) out.emplace_back(ux(rng), uy(rng), uz(rng));
  return out;
}

std::string triangulation_table_markdown(const std::vector<TriangulationEvalRow>& rows) {
  std::ostringstream o;
  o << "| configuration | noise (px) | points | RMS (mm) | mean (mm) | p95 (mm) | max (mm) | reprojection (px) |\n";
  o << "|---|---|---|---|---|---|---|---|\n";
  o << std::fixed;
  for (const auto& r : rows) {
    o << "| " << r.label << " | " << std::setprecision(2) << r.noise_px << " | " << r.points << " | "
      << std::setprecision(2) << r.rms_mm << " | " << r.mean_mm << " | " << r.p95_mm << " | " << r.max_mm << " | "
      << std::setprecision(3) << r.reprojection_rms_px << " |\n";
  }
  return o.str();
}

}  // namespace topspin::vision
