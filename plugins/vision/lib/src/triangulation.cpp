// Linear (DLT) and iterative reweighted N-view triangulation with reprojection gating (fixed
// pixels or chi-square), maximum-likelihood refinement, online pixel-noise estimation.
// See triangulation.h for the method and its sources.
#include "topspin/vision/triangulation.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <Eigen/QR>
#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace topspin::vision {
namespace {

// Smallest-eigenvalue eigenvector of A^T A for the weighted stacked rows of every view, i.e. the
// homogeneous least-squares solution of eq. 20. Returns nullopt for a rank-deficient system
// (parallel rays) or a point at infinity.
std::optional<Eigen::Vector3d> solve_weighted(std::span<const Eigen::Matrix<double, 3, 4>> projections,
                                              std::span<const Eigen::Vector2d> pixels,
                                              std::span<const double> inv_weights) {
  Eigen::Matrix4d ata = Eigen::Matrix4d::Zero();
  for (std::size_t k = 0; k < projections.size(); ++k) {
    const auto& p = projections[k];
    const double s = inv_weights[k];
    const Eigen::RowVector4d ru = s * (pixels[k].x() * p.row(2) - p.row(0));
    const Eigen::RowVector4d rv = s * (pixels[k].y() * p.row(2) - p.row(1));
    ata.noalias() += ru.transpose() * ru;
    ata.noalias() += rv.transpose() * rv;
  }
  if (!ata.allFinite()) return std::nullopt;
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d> eig(ata);
  if (eig.info() != Eigen::Success) return std::nullopt;
  const Eigen::Vector4d& ev = eig.eigenvalues();  // ascending
  // A second (near) null direction means the rays do not pin down a point.
  if (!(ev(1) > 1e-14 * ev(3))) return std::nullopt;
  const Eigen::Vector4d x = eig.eigenvectors().col(0);
  if (!(std::abs(x(3)) > 1e-12 * x.head<3>().norm())) return std::nullopt;  // at infinity
  const Eigen::Vector3d point = x.head<3>() / x(3);
  if (!point.allFinite()) return std::nullopt;
  return point;
}


// Regularised lower incomplete gamma P(a, x) (series below a + 1, continued fraction above;
// Numerical Recipes 6.2).
double gamma_p(double a, double x) {
  if (x <= 0) return 0;
  const double gln = std::lgamma(a);
  if (x < a + 1) {
    double ap = a, sum = 1.0 / a, del = sum;
    for (int n = 0; n < 10000; ++n) {
      ap += 1;
      del *= x / ap;
      sum += del;
      if (std::abs(del) < std::abs(sum) * 1e-16) break;
    }
    return sum * std::exp(-x + a * std::log(x) - gln);
  }
  constexpr double kTiny = 1e-300;
  double b = x + 1 - a, c = 1 / kTiny, d = 1 / b, h = d;
  for (int i = 1; i < 10000; ++i) {
    const double an = -i * (i - a);
    b += 2;
    d = an * d + b;
    if (std::abs(d) < kTiny) d = kTiny;
    c = b + an / c;
    if (std::abs(c) < kTiny) c = kTiny;
    d = 1 / d;
    const double del = d * c;
    h *= del;
    if (std::abs(del - 1) < 1e-16) break;
  }
  return 1 - std::exp(-x + a * std::log(x) - gln) * h;
}

// Distorted pixel of a table-frame point and its Jacobian d pixel / d point. False where the
// point is closer than min_depth_m to the camera's image plane or outside the field where the
// distortion is monotonic (CameraModel::project refuses it).
bool project_with_jacobian(const domain::CameraModel& cam, const Eigen::Isometry3d& cam_from_table,
                           const Eigen::Vector3d& x_table, double min_depth_m, Eigen::Vector2d& pixel,
                           Eigen::Matrix<double, 2, 3>& jacobian) {
  const Eigen::Vector3d p = cam_from_table * x_table;
  if (!(p.z() > min_depth_m)) return false;
  const auto px = cam.project(x_table);
  if (!px) return false;
  pixel = *px;
  const auto& k = cam.intrinsics;
  const double x = p.x() / p.z(), y = p.y() / p.z();
  const double r2 = x * x + y * y;
  const double radial = 1 + r2 * (k.k1() + r2 * (k.k2() + r2 * k.k3()));
  const double dradial = k.k1() + r2 * (2 * k.k2() + r2 * 3 * k.k3());
  Eigen::Matrix2d jd;
  jd(0, 0) = radial + 2 * x * x * dradial + 2 * k.p1() * y + 6 * k.p2() * x;
  jd(0, 1) = 2 * x * y * dradial + 2 * k.p1() * x + 2 * k.p2() * y;
  jd(1, 0) = jd(0, 1);
  jd(1, 1) = radial + 2 * y * y * dradial + 6 * k.p1() * y + 2 * k.p2() * x;
  jd.row(0) *= k.fx;
  jd.row(1) *= k.fy;
  Eigen::Matrix<double, 2, 3> dn;
  dn << 1 / p.z(), 0, -x / p.z(), 0, 1 / p.z(), -y / p.z();
  jacobian = jd * dn * cam_from_table.linear();
  return jacobian.allFinite();
}

// Weighted cost sum |pi_k(X) - u_k|^2 / sigma_k^2, its Gauss-Newton normal matrix and gradient.
bool ml_cost(std::span<const domain::CameraModel* const> cams, std::span<const Eigen::Isometry3d> cam_from_table,
             std::span<const Eigen::Vector2d> pixels, std::span<const double> sigma, const Eigen::Vector3d& x,
             double min_depth_m, double& cost, Eigen::Matrix3d& normal, Eigen::Vector3d& gradient) {
  cost = 0;
  normal.setZero();
  gradient.setZero();
  Eigen::Vector2d px;
  Eigen::Matrix<double, 2, 3> j;
  for (std::size_t k = 0; k < cams.size(); ++k) {
    if (!project_with_jacobian(*cams[k], cam_from_table[k], x, min_depth_m, px, j)) return false;
    const Eigen::Vector2d r = (px - pixels[k]) / sigma[k];
    j /= sigma[k];
    cost += r.squaredNorm();
    normal.noalias() += j.transpose() * j;
    gradient.noalias() += j.transpose() * r;
  }
  return std::isfinite(cost) && normal.allFinite() && gradient.allFinite();
}

bool well_conditioned(const Eigen::Matrix3d& normal) {
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(normal, Eigen::EigenvaluesOnly);
  if (es.info() != Eigen::Success) return false;
  const Eigen::Vector3d ev = es.eigenvalues();  // ascending
  return ev(2) > 0 && std::isfinite(ev(2)) && ev(0) > 1e-12 * ev(2);
}

RefinementOutcome refine_impl(std::span<const domain::CameraModel* const> cams,
                              std::span<const Eigen::Isometry3d> cam_from_table, std::span<const Eigen::Vector2d> pixels,
                              std::span<const double> sigma, Eigen::Vector3d& point, int max_iterations,
                              double min_depth_m, int* iterations) {
  if (iterations) *iterations = 0;
  if (cams.size() < 2 || pixels.size() != cams.size() || sigma.size() != cams.size() || !point.allFinite()) {
    return RefinementOutcome::kGuarded;
  }
  double cost = 0;
  Eigen::Matrix3d normal;
  Eigen::Vector3d gradient;
  if (!ml_cost(cams, cam_from_table, pixels, sigma, point, min_depth_m, cost, normal, gradient) ||
      !well_conditioned(normal)) {
    return RefinementOutcome::kGuarded;
  }
  Eigen::Vector3d x = point;
  double lambda = 1e-3;
  int accepted = 0;
  for (int it = 0; it < max_iterations; ++it) {
    Eigen::Matrix3d a = normal;
    a.diagonal() *= 1 + lambda;
    const Eigen::Vector3d dx = a.ldlt().solve(-gradient);
    if (!dx.allFinite()) break;
    double c2 = 0;
    Eigen::Matrix3d n2;
    Eigen::Vector3d g2;
    if (ml_cost(cams, cam_from_table, pixels, sigma, x + dx, min_depth_m, c2, n2, g2) && c2 < cost &&
        well_conditioned(n2)) {
      x += dx;
      const double decrease = cost - c2;
      cost = c2;
      normal = n2;
      gradient = g2;
      lambda = std::max(lambda * 0.1, 1e-9);
      ++accepted;
      if (dx.norm() < 1e-10 || decrease < 1e-14 * (1 + cost)) break;
    } else {
      lambda *= 10;
      if (lambda > 1e8) break;
    }
  }
  if (iterations) *iterations = accepted;
  if (accepted == 0) return RefinementOutcome::kUnchanged;
  point = x;
  return RefinementOutcome::kRefined;
}

}  // namespace

std::string_view to_string(RefinementOutcome outcome) {
  switch (outcome) {
    case RefinementOutcome::kOff: return "off";
    case RefinementOutcome::kRefined: return "refined";
    case RefinementOutcome::kUnchanged: return "unchanged";
    case RefinementOutcome::kGuarded: return "guarded";
  }
  return "unknown";
}

double chi_square_quantile(int dof, double p) {
  if (dof < 1 || !(p > 0 && p < 1)) throw std::invalid_argument("chi_square_quantile: need dof >= 1 and 0 < p < 1");
  const double a = 0.5 * dof;
  double lo = 0, hi = std::max(1.0, 2.0 * dof);
  while (gamma_p(a, 0.5 * hi) < p) hi *= 2;
  for (int i = 0; i < 200 && hi - lo > 1e-12 * hi; ++i) {
    const double mid = 0.5 * (lo + hi);
    (gamma_p(a, 0.5 * mid) < p ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

RefinementOutcome refine_point(std::span<const domain::CameraModel* const> cameras,
                               std::span<const Eigen::Vector2d> pixels, std::span<const double> sigma_px,
                               Eigen::Vector3d& point, int max_iterations, double min_depth_m, int* iterations) {
  std::vector<Eigen::Isometry3d> cft;
  for (const auto* c : cameras) cft.push_back(c->camera_from_table());
  for (double s : sigma_px)
    if (!(s > 0) || !std::isfinite(s)) return RefinementOutcome::kGuarded;
  return refine_impl(cameras, cft, pixels, sigma_px, point, max_iterations, min_depth_m, iterations);
}

std::string_view to_string(TriangulationStatus status) {
  switch (status) {
    case TriangulationStatus::kOk: return "ok";
    case TriangulationStatus::kTooFewViews: return "too_few_views";
    case TriangulationStatus::kInvalidInput: return "invalid_input";
    case TriangulationStatus::kDegenerate: return "degenerate";
    case TriangulationStatus::kBehindCamera: return "behind_camera";
    case TriangulationStatus::kReprojectionTooLarge: return "reprojection_too_large";
  }
  return "unknown";
}

std::optional<Eigen::Vector3d> triangulate_linear(std::span<const Eigen::Matrix<double, 3, 4>> projections,
                                                  std::span<const Eigen::Vector2d> pixels) {
  if (projections.size() != pixels.size() || projections.size() < 2) return std::nullopt;
  constexpr std::size_t kStack = 16;
  double ones_stack[kStack];
  std::vector<double> ones_heap;
  double* ones = ones_stack;
  if (pixels.size() > kStack) {
    ones_heap.assign(pixels.size(), 1.0);
    ones = ones_heap.data();
  } else {
    std::fill(ones, ones + pixels.size(), 1.0);
  }
  return solve_weighted(projections, pixels, std::span<const double>(ones, pixels.size()));
}

std::optional<Eigen::Vector3d> triangulate_iterative(std::span<const Eigen::Matrix<double, 3, 4>> projections,
                                                     std::span<const Eigen::Vector2d> pixels,
                                                     int max_iterations, double convergence_m,
                                                     int* iterations) {
  if (iterations) *iterations = 0;
  if (projections.size() != pixels.size() || projections.size() < 2) return std::nullopt;
  const std::size_t n = pixels.size();
  constexpr std::size_t kStack = 16;
  double w_stack[kStack];
  std::vector<double> w_heap;
  double* inv_w = w_stack;
  if (n > kStack) {
    w_heap.resize(n);
    inv_w = w_heap.data();
  }
  std::fill(inv_w, inv_w + n, 1.0);  // w_0 = 1
  std::optional<Eigen::Vector3d> x = solve_weighted(projections, pixels, std::span<const double>(inv_w, n));
  if (!x) return std::nullopt;
  for (int it = 0; it < max_iterations; ++it) {
    for (std::size_t k = 0; k < n; ++k) {
      const double w = projections[k].row(2).dot(x->homogeneous());  // projective depth
      // A point at or behind a camera: reweighting is meaningless there; keep the estimate and
      // let the caller's cheirality check reject it.
      if (!(w > 1e-9)) return x;
      inv_w[k] = 1.0 / w;
    }
    const std::optional<Eigen::Vector3d> next = solve_weighted(projections, pixels, std::span<const double>(inv_w, n));
    if (!next) return x;
    if (iterations) *iterations = it + 1;
    const double step = (*next - *x).norm();
    x = next;
    if (step < convergence_m) break;
  }
  return x;
}

Triangulator::Triangulator(domain::CameraRig rig, TriangulationOptions options)
    : rig_(std::move(rig)), options_(options) {
  if (options_.min_cameras < 2) {
    throw std::invalid_argument("TriangulationOptions::min_cameras must be >= 2");
  }
  if (options_.max_iterations < 0) {
    throw std::invalid_argument("TriangulationOptions::max_iterations must be >= 0");
  }
  if (!(options_.pixel_noise_px > 0) || !std::isfinite(options_.pixel_noise_px)) {
    throw std::invalid_argument("TriangulationOptions::pixel_noise_px must be finite and > 0");
  }
  if (!(options_.gate_confidence > 0 && options_.gate_confidence < 1)) {
    throw std::invalid_argument("TriangulationOptions::gate_confidence must be in (0, 1)");
  }
  if (options_.refine_max_iterations < 0) {
    throw std::invalid_argument("TriangulationOptions::refine_max_iterations must be >= 0");
  }
  for (std::size_t i = 0; i < rig_.cameras.size(); ++i) {
    const std::string problem = rig_.cameras[i].validate();
    if (!problem.empty()) {
      throw std::invalid_argument("Triangulator: camera " + std::to_string(i) + " ('" +
                                  rig_.cameras[i].id + "'): " + problem);
    }
    projections_.push_back(rig_.cameras[i].projection_matrix());
    cam_from_table_.push_back(rig_.cameras[i].camera_from_table());
  }
  if (options_.gate == TriangulationGate::kChiSquare) {
    chi2_by_dof_.assign(2 * std::max<std::size_t>(rig_.cameras.size(), 2) + 1, 0.0);
    for (std::size_t d = 1; d < chi2_by_dof_.size(); ++d) {
      chi2_by_dof_[d] = chi_square_quantile(static_cast<int>(d), options_.gate_confidence);
    }
  }
}

double Triangulator::chi_square_threshold(int dof) const {
  if (dof < 1) return std::numeric_limits<double>::infinity();
  if (static_cast<std::size_t>(dof) < chi2_by_dof_.size()) return chi2_by_dof_[static_cast<std::size_t>(dof)];
  return chi_square_quantile(dof, options_.gate_confidence);
}

std::optional<std::size_t> Triangulator::camera_index(std::string_view id) const {
  for (std::size_t i = 0; i < rig_.cameras.size(); ++i) {
    if (rig_.cameras[i].id == id) return i;
  }
  return std::nullopt;
}

TriangulationResult Triangulator::triangulate(std::span<const PixelObservation> observations) const {
  return triangulate(observations, {});
}

TriangulationResult Triangulator::triangulate(std::span<const PixelObservation> observations,
                                              std::span<const double> sigma_px) const {
  TriangulationResult result;
  const std::size_t n_cams = rig_.cameras.size();
  if (!sigma_px.empty()) {
    if (sigma_px.size() != n_cams) {
      result.status = TriangulationStatus::kInvalidInput;
      result.message = std::to_string(sigma_px.size()) + " pixel noise values for a rig of " + std::to_string(n_cams) +
                       " cameras";
      return result;
    }
    for (std::size_t i = 0; i < n_cams; ++i) {
      if (!(sigma_px[i] > 0) || !std::isfinite(sigma_px[i])) {
        result.status = TriangulationStatus::kInvalidInput;
        result.message = "camera '" + rig_.cameras[i].id + "': pixel noise must be finite and > 0";
        return result;
      }
    }
  }
  auto sigma_of = [&](std::size_t cam) { return sigma_px.empty() ? options_.pixel_noise_px : sigma_px[cam]; };
  // Validate input.
  for (std::size_t k = 0; k < observations.size(); ++k) {
    const auto& o = observations[k];
    if (o.camera >= n_cams) {
      result.status = TriangulationStatus::kInvalidInput;
      result.message = "observation " + std::to_string(k) + ": camera index " + std::to_string(o.camera) +
                       " not in the rig (" + std::to_string(n_cams) + " cameras)";
      return result;
    }
    if (!o.pixel.allFinite()) {
      result.status = TriangulationStatus::kInvalidInput;
      result.message = "camera '" + rig_.cameras[o.camera].id + "': pixel is not finite";
      return result;
    }
    for (std::size_t m = 0; m < k; ++m) {
      if (observations[m].camera == o.camera) {
        result.status = TriangulationStatus::kInvalidInput;
        result.message = "camera '" + rig_.cameras[o.camera].id + "' observed twice";
        return result;
      }
    }
  }
  const std::size_t min_cams = static_cast<std::size_t>(options_.min_cameras);
  if (observations.size() < min_cams) {
    result.status = TriangulationStatus::kTooFewViews;
    result.message = std::to_string(observations.size()) + " view(s), need " + std::to_string(min_cams);
    return result;
  }

  // Undistort once.
  std::vector<Eigen::Vector2d> ideal(observations.size());
  for (std::size_t k = 0; k < observations.size(); ++k) {
    ideal[k] = rig_.cameras[observations[k].camera].undistort_pixel(observations[k].pixel);
  }
  std::vector<std::size_t> active(observations.size());  // positions in `observations`
  for (std::size_t k = 0; k < active.size(); ++k) active[k] = k;

  const bool chi2 = options_.gate == TriangulationGate::kChiSquare;
  const bool gate = chi2 || (options_.max_reprojection_error_px > 0 && std::isfinite(options_.max_reprojection_error_px));
  std::vector<Eigen::Matrix<double, 3, 4>> p_sel;
  std::vector<Eigen::Vector2d> px_sel, raw_sel;
  std::vector<const domain::CameraModel*> cam_sel;
  std::vector<Eigen::Isometry3d> cft_sel;
  std::vector<double> sigma_sel;
  std::vector<double> errors, normalized;
  std::vector<Eigen::Vector2d> diffs;
  while (true) {
    p_sel.clear();
    px_sel.clear();
    raw_sel.clear();
    cam_sel.clear();
    cft_sel.clear();
    sigma_sel.clear();
    for (std::size_t k : active) {
      const std::size_t c = observations[k].camera;
      p_sel.push_back(projections_[c]);
      px_sel.push_back(ideal[k]);
      raw_sel.push_back(observations[k].pixel);
      cam_sel.push_back(&rig_.cameras[c]);
      cft_sel.push_back(cam_from_table_[c]);
      sigma_sel.push_back(sigma_of(c));
    }
    int iterations = 0;
    std::optional<Eigen::Vector3d> x =
        options_.method == TriangulationMethod::kLinear
            ? triangulate_linear(p_sel, px_sel)
            : triangulate_iterative(p_sel, px_sel, options_.max_iterations, options_.convergence_m, &iterations);
    result.iterations = iterations;
    if (!x) {
      result.status = TriangulationStatus::kDegenerate;
      result.message = "rays of the " + std::to_string(active.size()) + " cameras do not intersect in a point";
      result.cameras_used.clear();
      for (std::size_t k : active) result.cameras_used.push_back(observations[k].camera);
      result.residuals.clear();
      return result;
    }
    result.refinement = RefinementOutcome::kOff;
    result.refine_iterations = 0;
    if (options_.refine) {
      result.refinement = refine_impl(cam_sel, cft_sel, raw_sel, sigma_sel, *x, options_.refine_max_iterations,
                                      options_.min_depth_m, &result.refine_iterations);
    }
    // Reprojection errors in distorted pixels; behind a camera counts as infinite.
    errors.assign(active.size(), 0.0);
    normalized.assign(active.size(), 0.0);
    diffs.assign(active.size(), Eigen::Vector2d::Zero());
    bool behind = false;
    double total = 0;
    for (std::size_t a = 0; a < active.size(); ++a) {
      const auto& obs = observations[active[a]];
      const auto& cam = rig_.cameras[obs.camera];
      const double depth = projections_[obs.camera].row(2).dot(x->homogeneous());
      const auto reproj = depth > options_.min_depth_m ? cam.project(*x) : std::nullopt;
      if (!reproj) {
        errors[a] = std::numeric_limits<double>::infinity();
        behind = true;
      } else {
        diffs[a] = obs.pixel - *reproj;
        errors[a] = diffs[a].norm();
      }
      normalized[a] = errors[a] * errors[a] / (sigma_sel[a] * sigma_sel[a]);
      total += normalized[a];
    }
    const std::vector<double>& ranking = chi2 ? normalized : errors;
    const std::size_t worst =
        static_cast<std::size_t>(std::max_element(ranking.begin(), ranking.end()) - ranking.begin());
    const double worst_err = errors[worst];
    bool within_gate = false;
    double per_camera_threshold = 0, total_threshold = 0;
    if (!gate) {
      within_gate = std::isfinite(worst_err);
    } else if (!chi2) {
      within_gate = worst_err <= options_.max_reprojection_error_px;
    } else {
      per_camera_threshold = chi_square_threshold(2);
      total_threshold = chi_square_threshold(2 * static_cast<int>(active.size()) - 3);
      const bool per_ok = normalized[worst] <= per_camera_threshold;
      const bool total_ok = total <= total_threshold;
      within_gate = std::isfinite(total) && (options_.chi_square_test == ChiSquareTest::kPerCamera ? per_ok
                                             : options_.chi_square_test == ChiSquareTest::kTotal   ? total_ok
                                                                                                    : per_ok && total_ok);
    }
    if (!within_gate && active.size() > min_cams) {
      result.cameras_rejected.push_back(observations[active[worst]].camera);
      active.erase(active.begin() + static_cast<std::ptrdiff_t>(worst));
      continue;
    }
    // Final attempt: fill the result.
    result.point = *x;
    result.cameras_used.clear();
    result.residuals.clear();
    double sum_sq = 0;
    // Leverage of each camera at the point (whitened Jacobians J_k / sigma_k, N = sum J^T J).
    std::vector<Eigen::Matrix<double, 2, 3>> jac(active.size());
    Eigen::Matrix3d normal = Eigen::Matrix3d::Zero();
    bool have_jac = !behind;
    for (std::size_t a = 0; a < active.size() && have_jac; ++a) {
      Eigen::Vector2d px;
      have_jac = project_with_jacobian(*cam_sel[a], cft_sel[a], *x, options_.min_depth_m, px, jac[a]);
      const Eigen::Matrix<double, 2, 3> w = jac[a] / sigma_sel[a];
      normal.noalias() += w.transpose() * w;
    }
    have_jac = have_jac && well_conditioned(normal);
    const Eigen::Matrix3d normal_inv = have_jac ? Eigen::Matrix3d(normal.inverse()) : Eigen::Matrix3d::Zero();
    for (std::size_t a = 0; a < active.size(); ++a) {
      const std::size_t cam = observations[active[a]].camera;
      result.cameras_used.push_back(cam);
      CameraResidual res;
      res.camera = cam;
      res.error_px = errors[a];
      res.sigma_px = sigma_sel[a];
      res.normalized = normalized[a];
      res.leverage = have_jac ? (jac[a] * normal_inv * jac[a].transpose()).trace() / (sigma_sel[a] * sigma_sel[a])
                              : std::numeric_limits<double>::quiet_NaN();
      if (have_jac) {
        res.residual_px = diffs[a];
        res.jacobian = jac[a];
      }
      result.residuals.push_back(res);
      sum_sq += errors[a] * errors[a];
    }
    result.rejected_residuals.clear();
    for (std::size_t cam : result.cameras_rejected) {
      std::size_t k = 0;
      while (observations[k].camera != cam) ++k;
      CameraResidual res;
      res.camera = cam;
      res.sigma_px = sigma_of(cam);
      Eigen::Vector2d px;
      if (project_with_jacobian(rig_.cameras[cam], cam_from_table_[cam], *x, options_.min_depth_m, px, res.jacobian)) {
        res.residual_px = observations[k].pixel - px;
        res.error_px = res.residual_px.norm();
      } else {
        res.jacobian.setZero();
        res.error_px = std::numeric_limits<double>::infinity();
      }
      res.normalized = res.error_px * res.error_px / (res.sigma_px * res.sigma_px);
      res.leverage = 0;
      result.rejected_residuals.push_back(res);
    }
    result.chi_square = total;
    result.rms_error_px = std::sqrt(sum_sq / static_cast<double>(active.size()));
    result.max_error_px = *std::max_element(errors.begin(), errors.end());
    if (within_gate) {
      result.status = TriangulationStatus::kOk;
      result.message.clear();
    } else if (behind) {
      result.status = TriangulationStatus::kBehindCamera;
      result.message = "solution lies behind camera '" + rig_.cameras[observations[active[worst]].camera].id + "'";
      result.rms_error_px = std::numeric_limits<double>::infinity();
    } else if (chi2) {
      result.status = TriangulationStatus::kReprojectionTooLarge;
      result.message = "chi-square gate at " + std::to_string(options_.gate_confidence) + ": camera '" +
                       rig_.cameras[observations[active[worst]].camera].id + "' normalised residual " +
                       std::to_string(normalized[worst]) + " (threshold " + std::to_string(per_camera_threshold) +
                       "), total " + std::to_string(total) + " (threshold " + std::to_string(total_threshold) +
                       ") with " + std::to_string(active.size()) + " cameras left";
    } else {
      result.status = TriangulationStatus::kReprojectionTooLarge;
      result.message = "reprojection error " + std::to_string(worst_err) + " px in camera '" +
                       rig_.cameras[observations[active[worst]].camera].id + "' exceeds the gate of " +
                       std::to_string(options_.max_reprojection_error_px) + " px with " +
                       std::to_string(active.size()) + " cameras left";
    }
    return result;
  }
}

PixelNoiseEstimator::PixelNoiseEstimator(std::size_t cameras, double prior_px, int window, int min_samples)
    : PixelNoiseEstimator(std::vector<double>(cameras, prior_px), window, min_samples) {
  if (!(prior_px > 0) || !std::isfinite(prior_px)) throw std::invalid_argument("PixelNoiseEstimator: prior must be finite and > 0");
}

PixelNoiseEstimator::PixelNoiseEstimator(std::vector<double> priors_px, int window, int min_samples)
    : prior_(std::move(priors_px)) {
  for (double p : prior_)
    if (!(p > 0) || !std::isfinite(p)) throw std::invalid_argument("PixelNoiseEstimator: prior must be finite and > 0");
  if (window < 1) throw std::invalid_argument("PixelNoiseEstimator: window must be >= 1");
  if (min_samples < 1) throw std::invalid_argument("PixelNoiseEstimator: min_samples must be >= 1");
  decay_ = 1.0 - 1.0 / static_cast<double>(window);
  min_samples_ = static_cast<std::size_t>(min_samples);
  const auto n = static_cast<Eigen::Index>(prior_.size());
  coef_ = Eigen::MatrixXd::Zero(n, n);
  err2_ = Eigen::VectorXd::Zero(n);
  count_.assign(prior_.size(), 0);
  sigma_ = prior_;
}

void PixelNoiseEstimator::add(const TriangulationResult& result) {
  if (!result.ok() || result.residuals.size() < 2) return;
  const auto n = static_cast<Eigen::Index>(result.residuals.size());
  Eigen::MatrixXd j(2 * n, 3);
  Eigen::VectorXd r(2 * n);
  for (Eigen::Index a = 0; a < n; ++a) {
    const auto& res = result.residuals[static_cast<std::size_t>(a)];
    if (res.camera >= count_.size() || !std::isfinite(res.error_px)) return;
    j.middleRows<2>(2 * a) = res.jacobian;
    r.segment<2>(2 * a) = res.residual_px;
  }
  if (!j.allFinite() || !r.allFinite()) return;
  const Eigen::Matrix3d normal = j.transpose() * j;
  if (!well_conditioned(normal)) return;
  const Eigen::Matrix3d normal_inv = normal.inverse();
  const Eigen::Vector3d step = normal_inv * (j.transpose() * r);  // to the unweighted point
  const Eigen::MatrixXd m = Eigen::MatrixXd::Identity(2 * n, 2 * n) - j * normal_inv * j.transpose();
  const Eigen::VectorXd ru = r - j * step;
  constexpr double kCapUsed = 9.0, kCapDropped = 4.0;
  auto sigma2 = [&](std::size_t cam) { return sigma_[cam] * sigma_[cam]; };
  // One equation: camera cj's squared residual and its coefficients over the used cameras.
  auto enter = [&](Eigen::Index cj, double err2, const Eigen::VectorXd& coef_used, double own, double cap) {
    double expected = own * sigma2(static_cast<std::size_t>(cj));
    for (Eigen::Index b = 0; b < n; ++b)
      expected += coef_used(b) * sigma2(result.residuals[static_cast<std::size_t>(b)].camera);
    coef_.row(cj) *= decay_;
    err2_(cj) = decay_ * err2_(cj) + std::min(err2, cap * expected);
    coef_(cj, cj) += own;
    for (Eigen::Index b = 0; b < n; ++b)
      coef_(cj, static_cast<Eigen::Index>(result.residuals[static_cast<std::size_t>(b)].camera)) += coef_used(b);
    ++count_[static_cast<std::size_t>(cj)];
  };
  Eigen::VectorXd coef_used(n);
  for (Eigen::Index a = 0; a < n; ++a) {
    for (Eigen::Index b = 0; b < n; ++b) coef_used(b) = m.block<2, 2>(2 * a, 2 * b).squaredNorm();
    enter(static_cast<Eigen::Index>(result.residuals[static_cast<std::size_t>(a)].camera), ru.segment<2>(2 * a).squaredNorm(),
          coef_used, 0.0, kCapUsed);
  }
  for (const auto& rej : result.rejected_residuals) {
    if (rej.camera >= count_.size() || !std::isfinite(rej.error_px) || !rej.jacobian.allFinite()) continue;
    const Eigen::Matrix<double, 2, 3> g = rej.jacobian * normal_inv;
    for (Eigen::Index b = 0; b < n; ++b) coef_used(b) = (g * j.middleRows<2>(2 * b).transpose()).squaredNorm();
    const Eigen::Vector2d rk = rej.residual_px - rej.jacobian * step;
    enter(static_cast<Eigen::Index>(rej.camera), rk.squaredNorm(), coef_used, 2.0, kCapDropped);
  }
  solve();
}

void PixelNoiseEstimator::solve() {
  // Cameras with enough samples are unknowns; the others enter at the prior.
  std::vector<Eigen::Index> unknown;
  for (std::size_t c = 0; c < count_.size(); ++c)
    if (count_[c] >= min_samples_) unknown.push_back(static_cast<Eigen::Index>(c));
  if (unknown.empty()) return;
  const auto k = static_cast<Eigen::Index>(unknown.size());
  Eigen::MatrixXd a(k, k);
  Eigen::VectorXd rhs(k);
  double prior_mean2 = 0;
  for (Eigen::Index p = 0; p < k; ++p) {
    const auto u = unknown[static_cast<std::size_t>(p)];
    rhs(p) = err2_(u);
    for (Eigen::Index q = 0; q < coef_.cols(); ++q) {
      const auto it = std::find(unknown.begin(), unknown.end(), q);
      if (it == unknown.end()) rhs(p) -= coef_(u, q) * prior_[static_cast<std::size_t>(q)] * prior_[static_cast<std::size_t>(q)];
    }
    for (Eigen::Index q = 0; q < k; ++q) a(p, q) = coef_(u, unknown[static_cast<std::size_t>(q)]);
    prior_mean2 += prior_[static_cast<std::size_t>(u)] * prior_[static_cast<std::size_t>(u)] / static_cast<double>(k);
  }
  // Two cameras alone (or any set seen only together in pairs, or from similar directions)
  // cannot tell their noises apart well: the equations then determine a combination and leave
  // the split noisy. A pull towards the pooled variance (all equations with one common sigma)
  // fixes the directions the data leave open; it weakens as samples accumulate (relative weight
  // 5 / samples of the least-observed camera, at least 1e-4), so unequal noises still come out.
  const double pooled = a.sum() > 0 ? std::max(rhs.sum() / a.sum(), 0.0) : prior_mean2;
  const Eigen::MatrixXd ata = a.transpose() * a;
  std::size_t fewest = std::numeric_limits<std::size_t>::max();
  for (const auto u : unknown) fewest = std::min(fewest, count_[static_cast<std::size_t>(u)]);
  const double n_eff = std::min(static_cast<double>(fewest), 1.0 / (1.0 - decay_));
  const double lambda = std::max(1e-4, 5.0 / std::max(n_eff, 1.0));
  const Eigen::VectorXd mu = lambda * ata.diagonal();  // each camera pulled relative to its own information
  const Eigen::MatrixXd lhs = ata + Eigen::MatrixXd(mu.asDiagonal());
  const Eigen::VectorXd b = a.transpose() * rhs + pooled * mu;
  const Eigen::VectorXd s2 = lhs.ldlt().solve(b);
  if (!s2.allFinite()) return;
  for (Eigen::Index p = 0; p < k; ++p) {
    const auto u = static_cast<std::size_t>(unknown[static_cast<std::size_t>(p)]);
    const double floor2 = 1e-6 * prior_[u] * prior_[u];  // exact detections would give 0: keep the gate usable
    // A non-positive solution is noise of a young estimate: keep the previous value.
    if (s2(p) > 0) sigma_[u] = std::sqrt(std::max(s2(p), floor2));
  }
}

void ResidualHistogram::add(double error_px) {
  if (std::isnan(error_px)) return;
  if (bins_.empty()) bins_.assign(kBins, 0);
  const double b = std::max(error_px, 0.0) / kBin;
  const std::size_t i = b >= static_cast<double>(kBins - 1) ? kBins - 1 : static_cast<std::size_t>(b);
  ++bins_[i];
  ++count_;
}

double ResidualHistogram::quantile(double q) const {
  if (count_ == 0) return 0;
  q = std::clamp(q, 0.0, 1.0);
  const double target = q * static_cast<double>(count_);
  double seen = 0;
  for (std::size_t i = 0; i < kBins; ++i) {
    const double c = static_cast<double>(bins_[i]);
    if (c > 0 && seen + c >= target) return (static_cast<double>(i) + (target - seen) / c) * kBin;
    seen += c;
  }
  return static_cast<double>(kBins) * kBin;
}

}  // namespace topspin::vision
