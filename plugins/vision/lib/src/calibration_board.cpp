// Asymmetric circle grid: geometry, detection and the planar renderer (calibration_board.h).
#include "topspin/vision/calibration_board.h"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

namespace topspin::vision {

void CircleGridSpec::validate() const {
  if (cols < 2 || rows < 2) throw std::invalid_argument("CircleGridSpec: cols and rows must be >= 2");
  if (!(spacing_m > 0) || !std::isfinite(spacing_m)) throw std::invalid_argument("CircleGridSpec: spacing_m must be > 0");
  if (!(circle_diameter_m > 0) || circle_diameter_m >= spacing_m * std::sqrt(2.0)) {
    throw std::invalid_argument("CircleGridSpec: circle_diameter_m must be in (0, spacing_m * sqrt 2)");
  }
  if (!(margin_m >= circle_diameter_m / 2) || !std::isfinite(margin_m)) {
    throw std::invalid_argument("CircleGridSpec: margin_m must be >= the circle radius");
  }
}

std::vector<Eigen::Vector3d> CircleGridSpec::object_points() const {
  std::vector<Eigen::Vector3d> pts;
  pts.reserve(static_cast<std::size_t>(count()));
  for (int i = 0; i < rows; ++i) {
    for (int j = 0; j < cols; ++j) {
      pts.emplace_back((2 * j + i % 2) * spacing_m, i * spacing_m, 0.0);
    }
  }
  return pts;
}

std::vector<CircleGridSpec::Neighbour> CircleGridSpec::neighbours() const {
  std::vector<Neighbour> out;
  const auto pts = object_points();
  const double diag = spacing_m * std::sqrt(2.0);
  const double row = 2 * spacing_m;
  for (int a = 0; a < count(); ++a) {
    for (int b = a + 1; b < count(); ++b) {
      const double d = (pts[static_cast<std::size_t>(a)] - pts[static_cast<std::size_t>(b)]).norm();
      const bool same_row = std::abs(pts[static_cast<std::size_t>(a)].y() - pts[static_cast<std::size_t>(b)].y()) < 1e-12;
      if (std::abs(d - diag) < 1e-9 || (same_row && std::abs(d - row) < 1e-9)) out.push_back({a, b, d});
    }
  }
  return out;
}

namespace {

// A feature detector that hands out keypoints found once, so the grid finder's several passes
// share one blob detection.
class CachedKeypoints : public cv::Feature2D {
 public:
  explicit CachedKeypoints(std::vector<cv::KeyPoint> keypoints) : keypoints_(std::move(keypoints)) {}
  void detect(cv::InputArray, std::vector<cv::KeyPoint>& keypoints, cv::InputArray) override { keypoints = keypoints_; }

 private:
  std::vector<cv::KeyPoint> keypoints_;
};

// The clustering finder may return an extrapolated position for a corner circle instead of the
// blob itself. Every centre is replaced by the nearest detected blob; false if a centre has no
// blob within 30 % of the distance to its nearest neighbouring centre, or two centres share one.
bool snap_to_blobs(std::vector<cv::Point2f>& centres, const std::vector<cv::KeyPoint>& blobs) {
  std::vector<int> used(blobs.size(), 0);
  for (std::size_t i = 0; i < centres.size(); ++i) {
    double nearest_centre = 1e18;
    for (std::size_t j = 0; j < centres.size(); ++j) {
      if (j != i) nearest_centre = std::min(nearest_centre, static_cast<double>(cv::norm(centres[j] - centres[i])));
    }
    double best = 1e18;
    std::size_t best_k = blobs.size();
    for (std::size_t k = 0; k < blobs.size(); ++k) {
      const double d = cv::norm(blobs[k].pt - centres[i]);
      if (d < best) {
        best = d;
        best_k = k;
      }
    }
    if (best_k == blobs.size() || best > 0.3 * nearest_centre || used[best_k]++) return false;
    centres[i] = blobs[best_k].pt;
  }
  return true;
}

// The asymmetric grid is symmetric under the mirror row i -> rows - 1 - i (for an odd number of
// rows), so the grid finder may label a board in either of two ways. Only one of them is
// consistent with seeing the printed side: board x (along a row) and board y (down the columns)
// must appear in the image with the camera's handedness (x right, y down, z away from the
// camera). The mirrored labelling is flipped back, so every camera labels a board alike.
void normalise_handedness(std::vector<Eigen::Vector2d>& c, const CircleGridSpec& spec) {
  if (spec.rows % 2 == 0) return;  // even row count: no mirror symmetry, labelling is unique
  const auto at = [&](int i, int j) { return c[static_cast<std::size_t>(i * spec.cols + j)]; };
  const Eigen::Vector2d ex = at(0, spec.cols - 1) - at(0, 0);
  const Eigen::Vector2d ey = at(spec.rows - 1, 0) - at(0, 0);
  if (ex.x() * ey.y() - ex.y() * ey.x() >= 0) return;
  std::vector<Eigen::Vector2d> flipped(c.size());
  for (int i = 0; i < spec.rows; ++i) {
    for (int j = 0; j < spec.cols; ++j) {
      flipped[static_cast<std::size_t>(i * spec.cols + j)] = at(spec.rows - 1 - i, j);
    }
  }
  c = std::move(flipped);
}

// Rejects a wrong assignment of blobs to grid positions: a plane-to-image homography fitted to
// all centres must reproduce each within 15 % of the smallest neighbour spacing in the image
// (lens distortion across one board stays far below that; a swapped or shifted circle does not).
bool consistent_with_board(const std::vector<Eigen::Vector2d>& centres, const CircleGridSpec& spec) {
  const auto obj = spec.object_points();
  std::vector<cv::Point2f> src, dst;
  for (std::size_t i = 0; i < obj.size(); ++i) {
    src.emplace_back(static_cast<float>(obj[i].x()), static_cast<float>(obj[i].y()));
    dst.emplace_back(static_cast<float>(centres[i].x()), static_cast<float>(centres[i].y()));
  }
  const cv::Mat h = cv::findHomography(src, dst, 0);
  if (h.empty()) return false;
  std::vector<cv::Point2f> mapped;
  cv::perspectiveTransform(src, mapped, h);
  double min_spacing = 1e18;
  for (const auto& nb : spec.neighbours()) {
    min_spacing = std::min(min_spacing, (centres[static_cast<std::size_t>(nb.a)] - centres[static_cast<std::size_t>(nb.b)]).norm());
  }
  for (std::size_t i = 0; i < mapped.size(); ++i) {
    if (cv::norm(mapped[i] - dst[i]) > 0.15 * min_spacing) return false;
  }
  return true;
}

}  // namespace

cv::Mat to_grey_8bit(const cv::Mat& image) {
  cv::Mat grey;
  if (image.channels() == 3) {
    cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
  } else if (image.channels() == 4) {
    cv::cvtColor(image, grey, cv::COLOR_BGRA2GRAY);
  } else if (image.channels() == 1) {
    grey = image;
  } else {
    return {};
  }
  if (grey.depth() != CV_8U) {
    double lo = 0, hi = 0;
    cv::minMaxLoc(grey, &lo, &hi);
    cv::Mat g8;
    grey.convertTo(g8, CV_8U, hi > lo ? 255.0 / (hi - lo) : 1.0, hi > lo ? -lo * 255.0 / (hi - lo) : 0.0);
    grey = g8;
  }
  return grey;
}

std::optional<std::vector<Eigen::Vector2d>> detect_circle_grid(const cv::Mat& image, const CircleGridSpec& spec) {
  if (image.empty()) return std::nullopt;
  const cv::Mat grey = to_grey_8bit(image);
  if (grey.empty()) return std::nullopt;
  cv::SimpleBlobDetector::Params params;
  params.minArea = 8;        // circles of ~3 px diameter far away
  params.maxArea = 200000;   // close-ups
  params.minDistBetweenBlobs = 2;
  params.filterByInertia = true;
  params.minInertiaRatio = 0.05;  // strongly foreshortened circles are flat ellipses
  params.filterByConvexity = true;
  params.minConvexity = 0.8;
  // Thresholds 40, 60, ..., 200: half the default set (50..220 in steps of 10), same accuracy
  // on printed boards, half the time.
  params.minThreshold = 40;
  params.maxThreshold = 201;
  params.thresholdStep = 20;
  const cv::Ptr<cv::FeatureDetector> blob_detector = cv::SimpleBlobDetector::create(params);
  const cv::Size pattern(spec.cols, spec.rows);
  std::vector<cv::Point2f> centres;
  try {
    std::vector<cv::KeyPoint> keypoints;
    blob_detector->detect(grey, keypoints);
    if (static_cast<int>(keypoints.size()) < spec.count()) return std::nullopt;
    const cv::Ptr<cv::FeatureDetector> cached = cv::makePtr<CachedKeypoints>(keypoints);
    // 1. OpenCV's default grid finder; 2. its clustering finder (copes with the strong
    // perspective of a board seen obliquely from a ceiling corner); 3. both on the image
    // upscaled 2x (small, flat boards far away).
    bool found = cv::findCirclesGrid(grey, pattern, centres, cv::CALIB_CB_ASYMMETRIC_GRID, cached);
    if (!found) found = cv::findCirclesGrid(grey, pattern, centres, cv::CALIB_CB_ASYMMETRIC_GRID | cv::CALIB_CB_CLUSTERING, cached);
    if (!found) {
      cv::Mat up;
      cv::resize(grey, up, cv::Size(), 2.0, 2.0, cv::INTER_CUBIC);
      found = cv::findCirclesGrid(up, pattern, centres, cv::CALIB_CB_ASYMMETRIC_GRID, blob_detector) ||
              cv::findCirclesGrid(up, pattern, centres, cv::CALIB_CB_ASYMMETRIC_GRID | cv::CALIB_CB_CLUSTERING, blob_detector);
      // cv::resize maps an upscaled pixel centre x to the source position x / 2 - 1/4.
      for (auto& c : centres) c = cv::Point2f(c.x * 0.5f - 0.25f, c.y * 0.5f - 0.25f);
    }
    if (!found || static_cast<int>(centres.size()) != spec.count()) return std::nullopt;
    if (!snap_to_blobs(centres, keypoints)) return std::nullopt;
  } catch (const cv::Exception&) {
    return std::nullopt;
  }
  std::vector<Eigen::Vector2d> out;
  out.reserve(centres.size());
  for (const auto& c : centres) out.emplace_back(c.x, c.y);
  normalise_handedness(out, spec);
  if (!consistent_with_board(out, spec)) return std::nullopt;
  return out;
}

namespace {

// Normalised coordinates of integer pixels: element (u, v) at data[(v - v0) * stride + u - u0].
struct GridView {
  const Eigen::Vector2f* data = nullptr;
  int u0 = 0, v0 = 0, stride = 0, rows = 0;
};

BoardView render_impl(const domain::CameraModel& camera, const Eigen::Isometry3d& table_from_board,
                      const CircleGridSpec& spec, const BoardRenderOptions& options, std::mt19937_64& rng,
                      const GridView& cached) {
  BoardView view;
  cv::Mat img(camera.height, camera.width, CV_32F, cv::Scalar(options.background));

  const Eigen::Isometry3d cam_from_board = camera.camera_from_table() * table_from_board;
  const Eigen::Matrix3d r = cam_from_board.linear();
  const Eigen::Vector3d t = cam_from_board.translation();
  // Homography from board plane (X, Y, 1) to normalised camera coordinates.
  Eigen::Matrix3d h;
  h.col(0) = r.col(0);
  h.col(1) = r.col(1);
  h.col(2) = t;
  const bool front = r.col(2).dot(t) > 0;  // viewing direction has a positive component along board z
  const double x0 = -spec.margin_m, y0 = -spec.margin_m;
  const double x1 = (2 * (spec.cols - 1) + 1) * spec.spacing_m + spec.margin_m;
  const double y1 = (spec.rows - 1) * spec.spacing_m + spec.margin_m;

  // True centres.
  const auto obj = spec.object_points();
  bool all_in = front;
  for (const auto& p : obj) {
    const auto px = camera.project(table_from_board * p);
    if (!px || !camera.in_image(*px, 1.0)) {
      all_in = false;
      view.true_centres.emplace_back(-1, -1);
    } else {
      view.true_centres.push_back(*px);
    }
  }
  view.front_visible = all_in;

  // Region of interest: the projected board outline, sampled along its edges.
  double umin = 1e18, vmin = 1e18, umax = -1e18, vmax = -1e18;
  bool outline_ok = true;
  constexpr int kEdgeSamples = 24;
  for (int e = 0; e < 4 && outline_ok; ++e) {
    for (int k = 0; k <= kEdgeSamples; ++k) {
      const double s = static_cast<double>(k) / kEdgeSamples;
      Eigen::Vector3d b;
      switch (e) {
        case 0: b = {x0 + s * (x1 - x0), y0, 0}; break;
        case 1: b = {x1, y0 + s * (y1 - y0), 0}; break;
        case 2: b = {x1 - s * (x1 - x0), y1, 0}; break;
        default: b = {x0, y1 - s * (y1 - y0), 0}; break;
      }
      const auto px = camera.project(table_from_board * b);
      if (!px) {
        outline_ok = false;  // part of the board behind the camera or beyond the lens model
        break;
      }
      umin = std::min(umin, px->x());
      umax = std::max(umax, px->x());
      vmin = std::min(vmin, px->y());
      vmax = std::max(vmax, px->y());
    }
  }
  int ru0 = 0, rv0 = 0, ru1 = camera.width, rv1 = camera.height;
  if (outline_ok) {
    ru0 = std::clamp(static_cast<int>(std::floor(umin)) - 3, 0, camera.width);
    rv0 = std::clamp(static_cast<int>(std::floor(vmin)) - 3, 0, camera.height);
    ru1 = std::clamp(static_cast<int>(std::ceil(umax)) + 4, 0, camera.width);
    rv1 = std::clamp(static_cast<int>(std::ceil(vmax)) + 4, 0, camera.height);
  }
  const Eigen::Vector3d centre_cam = cam_from_board * Eigen::Vector3d((x0 + x1) / 2, (y0 + y1) / 2, 0);
  if (ru1 > ru0 && rv1 > rv0 && centre_cam.z() > 0.05 && std::abs(h.determinant()) > 1e-12) {
    const Eigen::Matrix3d hinv = h.inverse();
    int ss = std::clamp(options.supersampling, 1, 8);
    // Board point (m) seen through normalised image coordinates n; nullopt if behind.
    const auto board_at = [&](const Eigen::Vector2d& n) -> std::optional<Eigen::Vector2d> {
      const Eigen::Vector3d b = hinv * Eigen::Vector3d(n.x(), n.y(), 1.0);
      // b.z() is 1 / depth: <= 0 means the plane is behind the camera along this ray.
      if (!(b.z() > 0)) return std::nullopt;
      const Eigen::Vector2d out(b.x() / b.z(), b.y() / b.z());
      if (!out.allFinite()) return std::nullopt;
      return out;
    };
    // Texel: the smallest footprint of a sub-sample on the board near its centre, so the
    // texture is never sampled more coarsely than the camera's sub-samples.
    double texel = 0.05;
    const auto centre_px = camera.project(table_from_board * Eigen::Vector3d((x0 + x1) / 2, (y0 + y1) / 2, 0));
    if (centre_px) {
      const auto b0 = board_at(camera.undistort_to_normalized(*centre_px));
      const auto bu = board_at(camera.undistort_to_normalized(*centre_px + Eigen::Vector2d(1, 0)));
      const auto bv = board_at(camera.undistort_to_normalized(*centre_px + Eigen::Vector2d(0, 1)));
      if (b0 && bu && bv) {
        const double fmin = std::min((*bu - *b0).norm(), (*bv - *b0).norm());
        const double fmax = std::max((*bu - *b0).norm(), (*bv - *b0).norm());
        // Adaptive: large circles (close boards) need fewer sub-samples; a circle should span
        // >= 40 sub-samples across its most compressed direction.
        const double circle_px = spec.circle_diameter_m / std::max(fmax, 1e-9);
        ss = std::clamp(static_cast<int>(std::ceil(40.0 / circle_px)), 1, ss);
        texel = fmin / ss;
      }
    }
    texel = std::clamp(texel, 1e-4, 0.05);
    const int tw = static_cast<int>(std::ceil((x1 - x0) / texel)) + 1;
    const int th = static_cast<int>(std::ceil((y1 - y0) / texel)) + 1;
    // Board intensities: paper, ink circles drawn anti-aliased at sub-texel positions.
    cv::Mat texture(th, tw, CV_32F, cv::Scalar(front ? options.paper : (options.paper + options.background) / 2));
    if (front) {
      constexpr int kShift = 8;
      const double scale = (1 << kShift) / texel;
      cv::Mat tex8(th, tw, CV_8U, cv::Scalar(255));
      for (const auto& p : obj) {
        const cv::Point c(static_cast<int>(std::lround((p.x() - x0) * scale)),
                          static_cast<int>(std::lround((p.y() - y0) * scale)));
        cv::circle(tex8, c, static_cast<int>(std::lround(spec.circle_diameter_m / 2 * scale)), cv::Scalar(0),
                   cv::FILLED, cv::LINE_AA, kShift);
      }
      tex8.convertTo(texture, CV_32F, (options.paper - options.ink) / 255.0, options.ink);
    }
    // Exact undistortion on the integer pixel grid (one pixel of border around the region),
    // then bilinear interpolation for the sub-samples: the undistortion is smooth, the
    // interpolation error is below 1e-4 px. The grid comes from the renderer's cache or is
    // computed here for the region only.
    std::vector<Eigen::Vector2f> local;
    GridView grid = cached;
    if (!grid.data) {
      const int gw = ru1 - ru0 + 2, gh = rv1 - rv0 + 2;
      local.resize(static_cast<std::size_t>(gw) * static_cast<std::size_t>(gh));
      for (int v = 0; v < gh; ++v) {
        for (int u = 0; u < gw; ++u) {
          local[static_cast<std::size_t>(v) * gw + u] =
              camera.undistort_to_normalized(Eigen::Vector2d(u + ru0 - 1, v + rv0 - 1)).cast<float>();
        }
      }
      grid = {local.data(), ru0 - 1, rv0 - 1, gw, gh};
    }
    const int gu0 = grid.u0, gv0 = grid.v0, gw = grid.stride, gh = grid.rows;
    const int w = ru1 - ru0, hgt = rv1 - rv0;
    cv::Mat map_x(hgt * ss, w * ss, CV_32F), map_y(hgt * ss, w * ss, CV_32F);
    for (int sv = 0; sv < hgt * ss; ++sv) {
      // Sub-sample centre in image pixels: pixel k covers [k - 0.5, k + 0.5].
      const double pv = rv0 + (sv + 0.5) / ss - 0.5;
      const double fv = pv - gv0;
      const int iv = std::clamp(static_cast<int>(std::floor(fv)), 0, gh - 2);
      const double av = fv - iv;
      float* mx = map_x.ptr<float>(sv);
      float* my = map_y.ptr<float>(sv);
      for (int su = 0; su < w * ss; ++su) {
        const double pu = ru0 + (su + 0.5) / ss - 0.5;
        const double fu = pu - gu0;
        const int iu = std::clamp(static_cast<int>(std::floor(fu)), 0, gw - 2);
        const double au = fu - iu;
        const Eigen::Vector2f* g = grid.data + static_cast<std::size_t>(iv) * gw + iu;
        const Eigen::Vector2d n = (1 - av) * ((1 - au) * g[0].cast<double>() + au * g[1].cast<double>()) +
                                  av * ((1 - au) * g[gw].cast<double>() + au * g[gw + 1].cast<double>());
        const auto b = board_at(n);
        if (!b) {
          mx[su] = -10;
          my[su] = -10;
          continue;
        }
        // Texel centres at integer texture coordinates.
        mx[su] = static_cast<float>((b->x() - x0) / texel);
        my[su] = static_cast<float>((b->y() - y0) / texel);
      }
    }
    cv::Mat fine, roi_img;
    cv::remap(texture, fine, map_x, map_y, cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar(options.background));
    if (ss > 1) {
      cv::resize(fine, roi_img, cv::Size(w, hgt), 0, 0, cv::INTER_AREA);  // area average of sub-samples
    } else {
      roi_img = fine;
    }
    roi_img.copyTo(img(cv::Rect(ru0, rv0, w, hgt)));
    // Blur: outside the board's region the image is constant, so only the region (plus the
    // kernel's reach) needs it.
    if (options.blur_sigma_px > 0) {
      const int reach = static_cast<int>(std::ceil(4 * options.blur_sigma_px)) + 1;
      const cv::Rect blur_roi = cv::Rect(ru0 - reach, rv0 - reach, w + 2 * reach, hgt + 2 * reach) &
                                cv::Rect(0, 0, camera.width, camera.height);
      cv::Mat region = img(blur_roi);
      cv::GaussianBlur(region, region, cv::Size(0, 0), options.blur_sigma_px, 0, cv::BORDER_REPLICATE);
    }
  }
  if (options.noise_sigma > 0) {
    cv::RNG cv_rng(rng());  // seeded from the caller's generator: deterministic
    cv::Mat noise(img.size(), CV_32F);
    cv_rng.fill(noise, cv::RNG::NORMAL, 0.0, options.noise_sigma);
    img += noise;
  }
  cv::Mat out8;
  img.convertTo(out8, CV_8U);  // saturating
  if (options.bgr) {
    cv::cvtColor(out8, view.image, cv::COLOR_GRAY2BGR);
  } else {
    view.image = out8;
  }
  return view;
}

}  // namespace

BoardView render_board_view(const domain::CameraModel& camera, const Eigen::Isometry3d& table_from_board,
                            const CircleGridSpec& spec, const BoardRenderOptions& options, std::mt19937_64& rng) {
  const std::string problem = camera.validate();
  if (!problem.empty()) throw std::invalid_argument("render_board_view: camera '" + camera.id + "': " + problem);
  spec.validate();
  return render_impl(camera, table_from_board, spec, options, rng, GridView{});
}

BoardRenderer::BoardRenderer(domain::CameraModel camera) : camera_(std::move(camera)) {
  const std::string problem = camera_.validate();
  if (!problem.empty()) throw std::invalid_argument("BoardRenderer: camera '" + camera_.id + "': " + problem);
  const int gw = camera_.width + 2, gh = camera_.height + 2;
  grid_.resize(static_cast<std::size_t>(gw) * static_cast<std::size_t>(gh));
  for (int v = 0; v < gh; ++v) {
    for (int u = 0; u < gw; ++u) {
      grid_[static_cast<std::size_t>(v) * gw + u] = camera_.undistort_to_normalized(Eigen::Vector2d(u - 1, v - 1)).cast<float>();
    }
  }
}

BoardView BoardRenderer::render(const Eigen::Isometry3d& table_from_board, const CircleGridSpec& spec,
                                const BoardRenderOptions& options, std::mt19937_64& rng) const {
  spec.validate();
  return render_impl(camera_, table_from_board, spec, options, rng,
                     GridView{grid_.data(), -1, -1, camera_.width + 2, camera_.height + 2});
}

}  // namespace topspin::vision
