// Per-camera renderer: cached background, masked re-rendering of moving objects, analytic
// motion blur of the ball, sensor noise (see camera_renderer.h).
#include "topspin/vision/render/camera_renderer.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <numbers>
#include <cmath>
#include <functional>
#include <limits>
#include <stdexcept>
#include <thread>

namespace topspin::vision::render {
namespace {

using Eigen::Vector2d;
using Eigen::Vector3d;
using Eigen::Vector3f;

constexpr int kToneLutSize = 4096;

void parallel_rows(int rows, int threads, const std::function<void(int, int)>& fn) {
  threads = std::clamp(threads, 1, 64);
  if (threads == 1 || rows < 2 * threads) {
    fn(0, rows);
    return;
  }
  std::vector<std::thread> pool;
  const int chunk = (rows + threads - 1) / threads;
  for (int t = 0; t < threads; ++t) {
    const int r0 = t * chunk, r1 = std::min(rows, r0 + chunk);
    if (r0 < r1) pool.emplace_back(fn, r0, r1);
  }
  for (auto& th : pool) th.join();
}

std::uint64_t hash_string(const std::string& s) {
  std::uint64_t h = 1469598103934665603ull;  // FNV-1a
  for (unsigned char c : s) {
    h ^= c;
    h *= 1099511628211ull;
  }
  return h;
}

}  // namespace

std::string RenderOptions::validate() const {
  if (background_samples_per_axis < 1 || background_samples_per_axis > 8) {
    return "background_samples_per_axis must be in 1..8";
  }
  if (ball_samples_per_axis < 1 || ball_samples_per_axis > 16) return "ball_samples_per_axis must be in 1..16";
  if (!std::isfinite(mask_margin_px) || mask_margin_px < 0 || mask_margin_px > 50) {
    return "mask_margin_px must be in [0, 50]";
  }
  if (threads < 1 || threads > 64) return "threads must be in 1..64";
  return {};
}

CameraRenderer::CameraRenderer(const LabScene& lab, domain::CameraModel camera, RenderOptions options)
    : lab_(lab), camera_(std::move(camera)), options_(options) {
  if (std::string problem = camera_.validate(); !problem.empty()) {
    throw std::invalid_argument("CameraRenderer(" + camera_.id + "): " + problem);
  }
  if (std::string problem = options_.validate(); !problem.empty()) {
    throw std::invalid_argument("CameraRenderer(" + camera_.id + "): " + problem);
  }
  const int w = camera_.width, h = camera_.height;
  origin_ = camera_.camera_center().cast<float>();
  dirs_.resize(static_cast<std::size_t>(w) * h);
  parallel_rows(h, options_.threads, [&](int r0, int r1) {
    for (int y = r0; y < r1; ++y) {
      for (int x = 0; x < w; ++x) {
        dirs_[static_cast<std::size_t>(y) * w + x] = camera_.ray_in_table(Vector2d(x, y)).cast<float>();
      }
    }
  });
  const double g = lab_.options().gain, gamma = lab_.options().gamma;
  tone_lut_.resize(kToneLutSize + 1);
  for (int i = 0; i <= kToneLutSize; ++i) {
    const double s = static_cast<double>(i) / kToneLutSize;  // sqrt of the normalised value
    tone_lut_[i] = static_cast<std::uint8_t>(std::lround(255.0 * std::pow(s * s, 1.0 / gamma)));
  }
  linear_lut_.resize(256);
  for (int v = 0; v < 256; ++v) linear_lut_[v] = static_cast<float>(std::pow(v / 255.0, gamma) / g);
  background_.create(h, w, CV_8UC3);
  depth_.create(h, w, CV_32F);
  mask_ = cv::Mat::zeros(h, w, CV_8U);
  composite_group_ = cv::Mat::zeros(h, w, CV_8U);
  render_background();
  cv::erode(depth_, depth_min3_, cv::Mat::ones(3, 3, CV_8U));  // 3x3 minimum (infinity-safe)
  noise_ = std::make_unique<SensorNoise>(options_.noise, w * (options_.bayer_rggb ? 1 : 3));
  camera_seed_ = mix_seed(options_.noise.seed, hash_string(camera_.id));
}

CameraRenderer::~CameraRenderer() = default;

std::uint8_t CameraRenderer::tone(float linear) const {
  float x = static_cast<float>(lab_.options().gain) * linear;
  if (!(x > 0)) return 0;
  if (x >= 1) return 255;
  return tone_lut_[static_cast<int>(std::sqrt(x) * kToneLutSize + 0.5f)];
}

Vector3f CameraRenderer::ray_dir(double u, double v) const {
  const int w = camera_.width, h = camera_.height;
  if (u < -0.5 || v < -0.5 || u > w - 0.5 || v > h - 0.5 || w < 2 || h < 2) {
    return camera_.ray_in_table(Vector2d(u, v)).cast<float>();
  }
  const int x0 = std::clamp(static_cast<int>(std::floor(u)), 0, w - 2);
  const int y0 = std::clamp(static_cast<int>(std::floor(v)), 0, h - 2);
  const float fx = static_cast<float>(u - x0), fy = static_cast<float>(v - y0);
  const Vector3f* row0 = &dirs_[static_cast<std::size_t>(y0) * w + x0];
  const Vector3f* row1 = row0 + w;
  const Vector3f d = (1 - fy) * ((1 - fx) * row0[0] + fx * row0[1]) + fy * ((1 - fx) * row1[0] + fx * row1[1]);
  return d.normalized();
}

void CameraRenderer::render_background() {
  const int w = camera_.width, h = camera_.height;
  const int n = options_.background_samples_per_axis;
  const float inf = std::numeric_limits<float>::infinity();
  parallel_rows(h, options_.threads, [&](int r0, int r1) {
    for (int y = r0; y < r1; ++y) {
      cv::Vec3b* out = background_.ptr<cv::Vec3b>(y);
      float* depth = depth_.ptr<float>(y);
      for (int x = 0; x < w; ++x) {
        // The centre ray gives the depth and the shadow test (one shadow ray per light); samples
        // that hit the same surface near it reuse that light visibility.
        const Vector3f& dc = dirs_[static_cast<std::size_t>(y) * w + x];
        const SurfaceHit centre = lab_.intersect(origin_, dc, 0.0f, inf);
        depth[x] = centre.hit ? centre.t : inf;
        std::uint32_t centre_vis = 0;
        if (centre.hit) {
          centre_vis = options_.shadows ? lab_.light_visibility(origin_ + centre.t * dc, centre.normal) : ~0u;
        }
        Vector3f sum = Vector3f::Zero();
        for (int i = 0; i < n; ++i) {
          for (int j = 0; j < n; ++j) {
            const double du = (j + 0.5) / n - 0.5, dv = (i + 0.5) / n - 0.5;
            const Vector3f d = (n == 1) ? dc : ray_dir(x + du, y + dv);
            const SurfaceHit hit = (n == 1) ? centre : lab_.intersect(origin_, d, 0.0f, inf);
            if (!hit.hit) continue;
            const Vector3f p = origin_ + hit.t * d;
            std::uint32_t vis;
            if (!options_.shadows) {
              vis = ~0u;
            } else if (centre.hit && std::abs(hit.t - centre.t) < 0.01f * centre.t &&
                       hit.normal.dot(centre.normal) > 0.999f) {
              vis = centre_vis;
            } else {
              vis = lab_.light_visibility(p, hit.normal);
            }
            sum += lab_.shade_visible(p, hit.normal, hit.albedo, vis);
          }
        }
        sum /= static_cast<float>(n * n);
        out[x] = cv::Vec3b(tone(sum.z()), tone(sum.y()), tone(sum.x()));
      }
    }
  });
}

void CameraRenderer::dynamic_pass(const DynamicScene& dynamic, const cv::Rect& rect, bool use_mask,
                                  cv::Mat& image, cv::Mat& groups, int& traced) {
  const int w = camera_.width;
  Vector3f dirs[16];
  float tfar[16];
  int valid[16];
  int px[16], py[16];
  SurfaceHit hits[16];
  for (int ty = rect.y; ty < rect.y + rect.height; ty += 4) {
    for (int tx = rect.x; tx < rect.x + rect.width; tx += 4) {
      int count = 0;
      for (int k = 0; k < 16; ++k) {
        const int x = tx + (k & 3), y = ty + (k >> 2);
        valid[k] = 0;
        if (x >= rect.x + rect.width || y >= rect.y + rect.height) continue;
        if (use_mask && !mask_.at<std::uint8_t>(y, x)) continue;
        valid[k] = 1;
        px[k] = x;
        py[k] = y;
        dirs[k] = dirs_[static_cast<std::size_t>(y) * w + x];
        tfar[k] = depth_.at<float>(y, x);
        image.at<cv::Vec3b>(y, x) = background_.at<cv::Vec3b>(y, x);
        groups.at<std::uint8_t>(y, x) = 0;
        ++count;
      }
      if (count == 0) continue;
      traced += count;
      dynamic.intersect16(origin_, dirs, tfar, valid, hits);
      for (int k = 0; k < 16; ++k) {
        if (!valid[k] || !hits[k].hit) continue;
        const SurfaceHit& hit = hits[k];
        const Vector3f c = lab_.shade(origin_ + hit.t * dirs[k], hit.normal, hit.albedo, false);
        image.at<cv::Vec3b>(py[k], px[k]) = cv::Vec3b(tone(c.z()), tone(c.y()), tone(c.x()));
        groups.at<std::uint8_t>(py[k], px[k]) = static_cast<std::uint8_t>(hit.group);
      }
    }
  }
}

namespace {

// The ball's turning over one exposure for the logo: ball_from_table at kSubTimes instants spread
// evenly over it (computed once per frame).
struct LogoTurn {
  static constexpr int kSubTimes = 8;
  Eigen::Matrix3d ball_from_table[kSubTimes];
  // Logo axis at mid-exposure (table frame) and the cosine of the largest angle from it at which
  // a point may still be inked at some instant: the logo's radius, plus how far the ball turns and
  // how far the seen point slides over its surface during the exposure.
  Vector3d mid_axis;
  double reach_cos = -1;
  LogoTurn(const BallObject& ball, double t0, double exposure, const Vector3d& displacement) {
    for (int k = 0; k < kSubTimes; ++k) {
      const double t = t0 + exposure * (k + 0.5) / kSubTimes;
      ball_from_table[k] = ball.orientation_at(t).conjugate().toRotationMatrix();
    }
    mid_axis = ball.orientation_at(t0 + exposure / 2) * Vector3d::UnitZ();
    const double reach = ball.logo->angular_radius + ball.angular_velocity.norm() * exposure +
                         displacement.norm() / ball.radius + 0.05;
    reach_cos = reach < std::numbers::pi ? std::cos(reach) : -1.0;
  }
};

// The ball's albedo seen along ray o + s d while it covers the ray over [lo, hi] of the exposure
// (fractions): the mean over the sub-instants inside [lo, hi] (the nearest one if none) of ink or
// ball colour at the point the ray meets, in the ball frame of that instant: the logo blurs with
// the ball's motion and its turning.
Vector3f logo_albedo(const BallObject& ball, const LogoTurn& turn, const Vector3d& o, const Vector3d& d,
                     const Vector3d& p0, const Vector3d& wv, double lo, double hi, const Vector3d& mid_normal) {
  if (mid_normal.dot(turn.mid_axis) < turn.reach_cos) return ball.albedo;  // far from the logo
  constexpr int n = LogoTurn::kSubTimes;
  int k0 = static_cast<int>(std::ceil(lo * n - 0.5)), k1 = static_cast<int>(std::floor(hi * n - 0.5));
  k0 = std::clamp(k0, 0, n - 1);
  k1 = std::clamp(k1, 0, n - 1);
  if (k1 < k0) k0 = k1 = std::clamp(static_cast<int>((lo + hi) / 2 * n), 0, n - 1);
  const double r2 = ball.radius * ball.radius;
  int inked = 0, seen = 0;
  for (int k = k0; k <= k1; ++k) {
    const double tau = (k + 0.5) / n;
    const Vector3d qc = p0 + wv * tau - o;
    const double along = qc.dot(d);
    const double perp2 = qc.squaredNorm() - along * along;
    if (!(perp2 < r2)) continue;
    const Vector3d normal = (d * (along - std::sqrt(r2 - perp2)) - qc) / ball.radius;
    ++seen;
    if (ball.logo->inked(turn.ball_from_table[k] * normal)) ++inked;
  }
  if (seen == 0) return ball.albedo;
  const float f = static_cast<float>(inked) / static_cast<float>(seen);
  return ball.albedo * (1 - f) + ball.logo_albedo * f;
}

}  // namespace

void CameraRenderer::ball_pass(const DynamicScene& dynamic, const BallObject& ball, double t0, double exposure,
                               const cv::Rect& rect, const cv::Mat& under_image,
                               const std::vector<cv::Rect>& occluders, BallTruth& truth,
                               std::vector<BallPixel>& pixels) {
  pixels.clear();
  const auto& tg = lab_.options().table;
  const double net_half = tg.half_width() + tg.net_overhang;
  const int w = camera_.width, h = camera_.height;
  const int m = options_.ball_samples_per_axis;
  const float inv_samples = 1.0f / static_cast<float>(m * m);
  const Vector3d p0 = ball.position_at(t0);
  const Vector3d wv = ball.position_at(t0 + exposure) - p0;  // displacement over the exposure
  const double r = ball.radius, r2 = r * r;
  const Vector3d o = origin_.cast<double>();
  std::optional<LogoTurn> turn;
  if (ball.logo) turn.emplace(ball, t0, exposure, wv);
  double total_cov = 0, visible_cov = 0, bg_red_sum = 0, bright_cov = 0;
  for (int y = rect.y; y < rect.y + rect.height; ++y) {
    const bool row_in = y >= 0 && y < h;
    for (int x = rect.x; x < rect.x + rect.width; ++x) {
      const bool in_image = row_in && x >= 0 && x < w;
      const float static_near = in_image ? depth_min3_.at<float>(y, x) : 0.0f;
      bool moving_near = false;
      for (const cv::Rect& r : occluders) moving_near |= r.contains(cv::Point(x, y));
      float pixel_cov = 0;
      Vector3f pixel_col = Vector3f::Zero();
      for (int i = 0; i < m; ++i) {
        for (int j = 0; j < m; ++j) {
          const double du = (j + 0.5) / m - 0.5, dv = (i + 0.5) / m - 0.5;
          const Vector3d d = ray_dir(x + du, y + dv).cast<double>();
          // Perpendicular distance^2 of the centre p0 + wv tau from the ray, tau in [0, 1]:
          // A tau^2 + B tau + C' with C' = C - r^2 <= 0 where the ray hits the ball.
          const Vector3d q0 = p0 - o;
          const double qd = q0.dot(d), wd = wv.dot(d);
          const double a = wv.squaredNorm() - wd * wd;
          const double b = 2 * (q0.dot(wv) - qd * wd);
          const double c = q0.squaredNorm() - qd * qd - r2;
          double lo = 0, hi = 1;
          if (a < 1e-14) {
            if (std::abs(b) < 1e-14) {
              if (c > 0) continue;
            } else {
              const double root = -c / b;
              if (b > 0) {
                hi = std::min(hi, root);
              } else {
                lo = std::max(lo, root);
              }
            }
          } else {
            const double disc = b * b - 4 * a * c;
            if (disc <= 0) continue;
            const double sq = std::sqrt(disc);
            lo = std::max(lo, (-b - sq) / (2 * a));
            hi = std::min(hi, (-b + sq) / (2 * a));
          }
          if (!(hi > lo)) continue;
          const double tau = (lo + hi) / 2;
          const Vector3d cm = p0 + wv * tau;
          const Vector3d qc = cm - o;
          const double along = qc.dot(d);
          const double perp2 = std::max(0.0, qc.squaredNorm() - along * along);
          const double s_hit = along - std::sqrt(std::max(0.0, r2 - perp2));
          if (!(s_hit > 0)) continue;
          const double cov = hi - lo;
          total_cov += cov;
          if (!in_image) continue;
          const Vector3f df = d.cast<float>();
          const float tf = static_cast<float>(s_hit) - 1e-4f;
          // Static occluders: only possible where a static surface nearer than the ball lies in
          // the pixel's neighbourhood or the ray passes through the net (threads thinner than a
          // pixel); moving ones only inside their footprints.
          bool check_static = static_near < tf;
          if (!check_static && std::abs(d.x()) > 1e-9) {
            const double s_net = (tg.net_x - o.x()) / d.x();
            if (s_net > 0 && s_net < s_hit) {
              const Vector3d pn = o + s_net * d;
              check_static = std::abs(pn.y()) <= net_half && pn.z() >= -0.05 && pn.z() <= tg.net_height + 0.01;
            }
          }
          if (check_static && lab_.occluded(origin_, df, 0.0f, tf)) continue;
          if (moving_near && dynamic.occluded(origin_, df, 0.0f, tf)) continue;
          const Vector3d hp = o + s_hit * d;
          const Vector3f normal = ((hp - cm) / r).cast<float>();
          const Vector3f albedo =
              turn ? logo_albedo(ball, *turn, o, d, p0, wv, lo, hi, (hp - cm) / r) : ball.albedo;
          const Vector3f col = lab_.shade(hp.cast<float>(), normal, albedo, false);
          pixel_cov += static_cast<float>(cov);
          pixel_col += static_cast<float>(cov) * col;
        }
      }
      if (!in_image || pixel_cov <= 0) continue;
      const cv::Vec3b& px = under_image.at<cv::Vec3b>(y, x);
      const float f = pixel_cov * inv_samples;
      const Vector3f under(linear_lut_[px[2]], linear_lut_[px[1]], linear_lut_[px[0]]);
      const Vector3f blended = under * (1 - f) + pixel_col * inv_samples;
      pixels.push_back({x, y, cv::Vec3b(tone(blended.z()), tone(blended.y()), tone(blended.x()))});
      visible_cov += pixel_cov;
      const int bg_red = background_.at<cv::Vec3b>(y, x)[2];
      bg_red_sum += pixel_cov * bg_red;
      if (bg_red > 150) bright_cov += pixel_cov;
    }
  }
  truth.visible_fraction = total_cov > 0 ? std::min(1.0, visible_cov / total_cov) : 0.0;
  truth.background_red = visible_cov > 0 ? bg_red_sum / visible_cov : 0.0;
  truth.bright_background_fraction = visible_cov > 0 ? bright_cov / visible_cov : 0.0;
}

cv::Mat CameraRenderer::acquire_buffer(int type) {
  constexpr std::size_t kPoolSize = 16;
  for (cv::Mat& m : pool_) {
    if (m.u && m.u->refcount == 1 && m.type() == type) return m;
  }
  cv::Mat fresh(camera_.height, camera_.width, type);
  if (pool_.size() < kPoolSize) pool_.push_back(fresh);
  return fresh;
}

RenderedFrame CameraRenderer::render(const DynamicScene& dynamic, std::int64_t frame_index,
                                     double exposure_start_s) {
  return render_impl(dynamic, frame_index, exposure_start_s, false);
}

RenderedFrame CameraRenderer::render_uncached(const DynamicScene& dynamic, std::int64_t frame_index,
                                              double exposure_start_s) {
  return render_impl(dynamic, frame_index, exposure_start_s, true);
}

namespace {

// Projects bounding points; returns false if the hull cannot be bounded (a point at or behind
// the camera plane), in which case the caller covers the whole image.
bool project_hull(const domain::CameraModel& cam, const std::vector<Vector3d>& pts,
                  std::vector<cv::Point>& hull) {
  const Eigen::Isometry3d cam_from_table = cam.camera_from_table();
  std::vector<cv::Point2f> px;
  px.reserve(pts.size());
  constexpr double kFar = 2e4;  // px; OpenCV drawing shifts coordinates by 16 bits
  const double cx = cam.intrinsics.cx, cy = cam.intrinsics.cy;
  for (const Vector3d& p : pts) {
    const Vector3d pc = cam_from_table * p;
    if (!(pc.z() > 1e-3)) return false;
    if (auto uv = cam.project(p)) {
      px.emplace_back(static_cast<float>(std::clamp(uv->x(), -kFar, kFar)),
                      static_cast<float>(std::clamp(uv->y(), -kFar, kFar)));
    } else {
      // Beyond the calibrated field of view: far out along the undistorted direction.
      Vector2d dir(pc.x() / pc.z(), pc.y() / pc.z());
      const double n = dir.norm();
      dir = n > 1e-12 ? Vector2d(dir / n) : Vector2d(1, 0);
      px.emplace_back(static_cast<float>(cx + kFar * dir.x()), static_cast<float>(cy + kFar * dir.y()));
    }
  }
  std::vector<cv::Point2f> h2;
  cv::convexHull(px, h2);
  hull.clear();
  for (const auto& p : h2) hull.emplace_back(static_cast<int>(std::lround(p.x)), static_cast<int>(std::lround(p.y)));
  return true;
}

}  // namespace

CameraRenderer::Footprint CameraRenderer::footprint(const std::vector<Vector3d>& points,
                                                    const std::vector<double>& key) const {
  Footprint f;
  f.key = key;
  f.whole_image = !project_hull(camera_, points, f.hull);
  return f;
}

cv::Rect CameraRenderer::draw_footprint(const Footprint& f) {
  const cv::Rect full(0, 0, camera_.width, camera_.height);
  if (f.whole_image || f.hull.empty()) {
    mask_.setTo(cv::Scalar(255));
    return full;
  }
  const int margin = static_cast<int>(std::ceil(options_.mask_margin_px));
  cv::fillConvexPoly(mask_, f.hull, cv::Scalar(255));
  if (margin > 0) {
    cv::polylines(mask_, std::vector<std::vector<cv::Point>>{f.hull}, true, cv::Scalar(255), 2 * margin + 1);
  }
  cv::Rect r = cv::boundingRect(f.hull);
  r.x -= margin + 1;
  r.y -= margin + 1;
  r.width += 2 * margin + 3;
  r.height += 2 * margin + 3;
  return r & full;
}

RenderedFrame CameraRenderer::render_impl(const DynamicScene& dynamic, std::int64_t frame_index,
                                          double exposure_start_s, bool uncached) {
  if (!std::isfinite(exposure_start_s)) {
    throw std::invalid_argument("CameraRenderer(" + camera_.id + ")::render: exposure start must be finite");
  }
  const int w = camera_.width, h = camera_.height;
  const cv::Rect full(0, 0, w, h);
  RenderedFrame frame;
  frame.camera_id = camera_.id;
  frame.frame_index = frame_index;
  frame.exposure_start_s = exposure_start_s;
  frame.exposure_s = camera_.exposure_s;
  frame.bayer_rggb = options_.bayer_rggb;

  // 2. Moving primitives.
  cv::Mat out;  // noise-free background + primitives (composite_ itself on the cached path)
  cv::Mat uncached_groups;
  const cv::Mat* groups = &composite_group_;
  if (uncached) {
    out = background_.clone();
    uncached_groups = cv::Mat::zeros(h, w, CV_8U);
    groups = &uncached_groups;
    if (dynamic.has_primitives()) dynamic_pass(dynamic, full, false, out, uncached_groups, frame.dynamic_pixels);
  } else {
    if (!has_composite_) {
      background_.copyTo(composite_);
      composite_group_.setTo(cv::Scalar(0));
      previous_.clear();
      has_composite_ = true;
    }
    const auto& keys = dynamic.keys();
    const auto& points = dynamic.bounding_points();
    std::vector<Footprint> current;
    current.reserve(keys.size());
    cv::Rect touched;
    auto add = [&](const cv::Rect& r) { touched = touched.area() > 0 ? (touched | r) : r; };
    for (std::size_t i = 0; i < keys.size(); ++i) {
      const bool same = options_.reuse_unchanged_objects && i < previous_.size() && previous_[i].key == keys[i];
      if (same) {
        current.push_back(std::move(previous_[i]));
        continue;
      }
      current.push_back(footprint(points[i], keys[i]));
      add(draw_footprint(current.back()));
      if (i < previous_.size()) add(draw_footprint(previous_[i]));
    }
    for (std::size_t i = keys.size(); i < previous_.size(); ++i) add(draw_footprint(previous_[i]));
    previous_ = std::move(current);
    if (touched.area() > 0) {
      dynamic_pass(dynamic, touched, true, composite_, composite_group_, frame.dynamic_pixels);
      mask_(touched).setTo(cv::Scalar(0));
    }
    out = composite_;  // shared header: not modified below
  }
  std::vector<BallPixel> ball_pixels;
  // Rectangles around the footprints of this frame's primitives (for the ball's occlusion test).
  std::vector<cv::Rect> occluders;
  if (dynamic.has_primitives()) {
    const int margin = static_cast<int>(std::ceil(options_.mask_margin_px)) + 1;
    auto rect_of = [&](const Footprint& f) {
      if (f.whole_image || f.hull.empty()) return full;
      cv::Rect r = cv::boundingRect(f.hull);
      return cv::Rect(r.x - margin, r.y - margin, r.width + 2 * margin, r.height + 2 * margin);
    };
    if (uncached) {
      for (std::size_t i = 0; i < dynamic.keys().size(); ++i) {
        occluders.push_back(rect_of(footprint(dynamic.bounding_points()[i], dynamic.keys()[i])));
      }
    } else {
      for (const Footprint& f : previous_) occluders.push_back(rect_of(f));
    }
  }

  // 3. The ball.
  const double t0 = exposure_start_s, exposure = camera_.exposure_s;
  if (const auto& ball = dynamic.objects().ball) {
    BallTruth truth;
    truth.position_mid = ball->position_at(t0 + exposure / 2);
    const Vector3d pc = camera_.camera_from_table() * truth.position_mid;
    truth.in_front = pc.z() > ball->radius;
    if (auto uv = camera_.project(truth.position_mid); uv && truth.in_front) {
      truth.pixel = *uv;
      truth.radius_px = camera_.intrinsics.fx * ball->radius / pc.z();
      const double dt = 5e-4;
      const auto a = camera_.project(ball->position_at(t0 + exposure / 2 - dt));
      const auto b = camera_.project(ball->position_at(t0 + exposure / 2 + dt));
      if (a && b) truth.image_velocity_px_s = (*b - *a) / (2 * dt);
    }
    if (truth.in_front) {
      cv::Rect rect;
      if (uncached) {
        rect = full;
      } else {
        // Box around the sphere swept over the exposure, in camera axes, projected.
        const Vector3d p0 = ball->position_at(t0), p1 = ball->position_at(t0 + exposure);
        const Vector3d c = (p0 + p1) / 2;
        const double rad = ball->radius + (p1 - p0).norm() / 2;
        std::vector<Vector3d> pts;
        const Eigen::Matrix3d axes = camera_.table_from_camera.linear();
        for (int i = -1; i <= 1; ++i) {
          for (int j = -1; j <= 1; ++j) {
            for (int k = -1; k <= 1; ++k) {
              if ((i == 0) + (j == 0) + (k == 0) <= 1) pts.push_back(c + rad * (axes * Vector3d(i, j, k)));
            }
          }
        }
        std::vector<cv::Point> hull;
        if (project_hull(camera_, pts, hull)) {
          rect = cv::boundingRect(hull);
          rect.x -= 2;
          rect.y -= 2;
          rect.width += 4;
          rect.height += 4;
          // Limit the out-of-image part (used only for the visible fraction).
          rect &= cv::Rect(-400, -400, w + 800, h + 800);
        }
      }
      if ((rect & full).area() > 0) {
        ball_pass(dynamic, *ball, t0, exposure, rect, out, occluders, truth, ball_pixels);
        frame.ball_pixels = rect.area();
      }
      // Nearest moving-object pixel to the ball centre.
      if (dynamic.has_primitives() && truth.visible_fraction > 0) {
        const int reach = static_cast<int>(std::ceil(truth.radius_px)) + 60;
        const cv::Rect win = cv::Rect(static_cast<int>(truth.pixel.x()) - reach, static_cast<int>(truth.pixel.y()) - reach,
                                      2 * reach + 1, 2 * reach + 1) & full;
        double best2 = std::numeric_limits<double>::infinity();
        for (int y = win.y; y < win.y + win.height; ++y) {
          const std::uint8_t* g = groups->ptr<std::uint8_t>(y);
          for (int x = win.x; x < win.x + win.width; ++x) {
            if (!g[x]) continue;
            const double d2 = (Vector2d(x, y) - truth.pixel).squaredNorm();
            if (d2 < best2) {
              best2 = d2;
              truth.nearest_group = static_cast<ObjectGroup>(g[x]);
            }
          }
        }
        if (std::isfinite(best2)) truth.nearest_object_px = std::sqrt(best2);
      }
    }
    frame.ball = truth;
  }

  // 4. Sensor: noise on the whole image in one pass from the noise-free image, the ball's pixels
  // with the same per-pixel noise (identical to adding the noise after the ball).
  const std::uint64_t frame_seed = mix_seed(camera_seed_, static_cast<std::uint64_t>(frame_index));
  if (!options_.bayer_rggb) {
    frame.image = acquire_buffer(CV_8UC3);
    noise_->apply(out, frame.image, frame_seed);
    for (const BallPixel& bp : ball_pixels) {
      cv::Vec3b& o = frame.image.at<cv::Vec3b>(bp.y, bp.x);
      for (int c = 0; c < 3; ++c) o[c] = noise_->noisy(bp.bgr[c], frame_seed, bp.y, 3 * bp.x + c);
    }
  } else {
    cv::Mat bgr = out.clone();
    for (const BallPixel& bp : ball_pixels) bgr.at<cv::Vec3b>(bp.y, bp.x) = bp.bgr;
    frame.image = to_bayer_rggb(bgr);
    noise_->apply(frame.image, frame.image, frame_seed);
  }
  return frame;
}

}  // namespace topspin::vision::render
