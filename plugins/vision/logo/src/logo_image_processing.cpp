// The image processing logo method; the pipeline and our reading of the paper are in
// logo_image_processing.h.
#include "topspin/logo/logo_image_processing.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>

#include <Eigen/Dense>
#include <opencv2/imgproc.hpp>

namespace topspin::logo {

namespace {

constexpr double kPi = std::numbers::pi;

std::string fmt1(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.1f", v);
  return b;
}

float median_of(std::vector<float>& v) {
  if (v.empty()) return 0.f;
  auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

// Bilinear sample of a CV_32F image at (x, y), which must lie in [0, w-1] x [0, h-1].
float sample(const cv::Mat& f, double x, double y) {
  const int x0 = std::clamp(static_cast<int>(x), 0, f.cols - 2), y0 = std::clamp(static_cast<int>(y), 0, f.rows - 2);
  const float ax = static_cast<float>(x - x0), ay = static_cast<float>(y - y0);
  const float* r0 = f.ptr<float>(y0);
  const float* r1 = f.ptr<float>(y0 + 1);
  return (1 - ay) * ((1 - ax) * r0[x0] + ax * r0[x0 + 1]) + ay * ((1 - ax) * r1[x0] + ax * r1[x0 + 1]);
}

struct Circle {
  Eigen::Vector2d c = Eigen::Vector2d::Zero();
  double r = 0;
  bool ok = false;
};

// Algebraic (Kasa) fit, then a few Gauss-Newton steps on the geometric distances.
Circle fit_circle(const std::vector<Eigen::Vector2d>& p) {
  Circle out;
  if (p.size() < 3) return out;
  Eigen::Matrix3d ata = Eigen::Matrix3d::Zero();
  Eigen::Vector3d atb = Eigen::Vector3d::Zero();
  for (const auto& q : p) {
    const Eigen::Vector3d a(q.x(), q.y(), 1.0);
    ata += a * a.transpose();
    atb -= a * q.squaredNorm();
  }
  const Eigen::Vector3d s = ata.ldlt().solve(atb);
  if (!s.allFinite()) return out;
  out.c = Eigen::Vector2d(-s.x() / 2, -s.y() / 2);
  const double r2 = out.c.squaredNorm() - s.z();
  if (!(r2 > 0)) return out;
  out.r = std::sqrt(r2);
  for (int it = 0; it < 4; ++it) {
    Eigen::Matrix3d jtj = Eigen::Matrix3d::Zero();
    Eigen::Vector3d jte = Eigen::Vector3d::Zero();
    for (const auto& q : p) {
      const Eigen::Vector2d d = q - out.c;
      const double n = d.norm();
      if (!(n > 1e-9)) continue;
      const Eigen::Vector3d j(-d.x() / n, -d.y() / n, -1.0);
      jtj += j * j.transpose();
      jte += j * (n - out.r);
    }
    const Eigen::Vector3d step = jtj.ldlt().solve(-jte);
    if (!step.allFinite()) break;
    out.c += step.head<2>();
    out.r += step.z();
    if (step.norm() < 1e-4) break;
  }
  out.ok = out.c.allFinite() && std::isfinite(out.r) && out.r > 0;
  return out;
}

}  // namespace

std::string LogoImageProcessingOptions::validate() const {
  if (edge_rays < 8 || edge_rays > 1024) return "edge_rays must be in 8..1024";
  if (!(std::isfinite(edge_outlier_px) && edge_outlier_px > 0.05 && edge_outlier_px < 20))
    return "edge_outlier_px must be in (0.05, 20)";
  if (!(std::isfinite(min_ball_radius_px) && min_ball_radius_px >= 2)) return "min_ball_radius_px must be >= 2";
  if (!(std::isfinite(max_ball_radius_px) && (max_ball_radius_px == 0 || max_ball_radius_px > min_ball_radius_px)))
    return "max_ball_radius_px must be 0 (automatic) or above min_ball_radius_px";
  if (!(std::isfinite(min_ball_contrast) && min_ball_contrast > 0 && min_ball_contrast < 255))
    return "min_ball_contrast must be in (0, 255)";
  if (!(std::isfinite(min_edge_fraction) && min_edge_fraction > 0 && min_edge_fraction <= 1))
    return "min_edge_fraction must be in (0, 1]";
  if (min_crop_px < 8 || max_crop_px < min_crop_px || max_crop_px > 4096)
    return "need 8 <= min_crop_px <= max_crop_px <= 4096";
  if (!(std::isfinite(reference_radius_px) && reference_radius_px >= 8 && reference_radius_px <= 128))
    return "reference_radius_px must be in [8, 128]";
  if (reference_crops < 3 || reference_crops > 255) return "reference_crops must be in 3..255";
  if (min_reference_crops < 1 || min_reference_crops > reference_crops)
    return "min_reference_crops must be in 1..reference_crops";
  if (!(std::isfinite(dark_fraction) && dark_fraction > 0 && dark_fraction < 1)) return "dark_fraction must be in (0, 1)";
  if (!(std::isfinite(difference_fraction) && difference_fraction > 0 && difference_fraction < 1))
    return "difference_fraction must be in (0, 1)";
  if (!(std::isfinite(rim_band_px) && rim_band_px >= 0 && rim_band_px < 10)) return "rim_band_px must be in [0, 10)";
  if (closing_px < 0 || closing_px > 15) return "closing_px must be in 0..15";
  if (min_logo_pixels < 1 || min_logo_pixels > 100000) return "min_logo_pixels must be in 1..100000";
  if (!(std::isfinite(max_centre_beyond_limb) && max_centre_beyond_limb >= 0 && max_centre_beyond_limb <= 1.6))
    return "max_centre_beyond_limb must be in [0, 1.6] rad";
  return "";
}

const char* to_string(LogoStatus s) {
  switch (s) {
    case LogoStatus::kVisible: return "visible";
    case LogoStatus::kNotVisible: return "not_visible";
    case LogoStatus::kNoBall: return "no_ball";
    case LogoStatus::kBadCrop: return "bad_crop";
  }
  return "unknown";
}

double segment_half_angle(double fraction) {
  if (!(fraction > 0)) return 0;
  if (fraction >= 1) return kPi;
  // (2 a - sin 2a) / (2 pi) rises monotonically from 0 to 1 on [0, pi]: bisection.
  const double target = 2 * kPi * fraction;
  double lo = 0, hi = kPi;
  for (int i = 0; i < 60; ++i) {
    const double mid = 0.5 * (lo + hi);
    (2 * mid - std::sin(2 * mid) < target ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

double segment_centroid_distance(double a) {
  if (!(a > 1e-4)) return 1.0;  // a sliver: its centroid lies on the arc
  if (a >= kPi) return 0.0;
  const double s = std::sin(a);
  return 4 * s * s * s / (3 * (2 * a - std::sin(2 * a)));
}

BallCircle fit_ball_circle(const cv::Mat& crop, const BallSeed& seed, const LogoImageProcessingOptions& o) {
  BallCircle out;
  const int w = crop.cols, h = crop.rows;
  if (crop.empty() || (crop.type() != CV_8UC3 && crop.type() != CV_8UC1) || w < 8 || h < 8) {
    out.why_not = "not an 8-bit BGR or grey image of at least 8x8 pixels";
    return out;
  }
  // Feature: red minus blue (BGR), the grey level (mono).
  cv::Mat f(h, w, CV_32F);
  const bool bgr = crop.channels() == 3;
  for (int y = 0; y < h; ++y) {
    const std::uint8_t* p = crop.ptr<std::uint8_t>(y);
    float* q = f.ptr<float>(y);
    for (int x = 0; x < w; ++x) q[x] = bgr ? static_cast<float>(p[3 * x + 2]) - static_cast<float>(p[3 * x]) : p[x];
  }
  std::vector<float> vals;
  vals.reserve(static_cast<std::size_t>(2 * (w + h) * 2));
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      if (std::min({x, y, w - 1 - x, h - 1 - y}) < 2) vals.push_back(f.at<float>(y, x));
  out.border_level = median_of(vals);

  const double r_max = o.max_ball_radius_px > 0 ? o.max_ball_radius_px : 0.75 * std::min(w, h);
  Eigen::Vector2d c((w - 1) / 2.0, (h - 1) / 2.0);
  if (seed.center_px && seed.center_px->allFinite() && seed.center_px->x() >= 0 && seed.center_px->y() >= 0 &&
      seed.center_px->x() <= w - 1 && seed.center_px->y() <= h - 1)
    c = *seed.center_px;
  double r = (std::isfinite(seed.radius_px) && seed.radius_px >= o.min_ball_radius_px && seed.radius_px <= r_max)
                 ? seed.radius_px
                 : 0.0;
  // The ball's level: the median around the centre (the logo covers less than half of it).
  {
    const double q = r > 0 ? 0.5 * r : 0.2 * std::min(w, h);
    vals.clear();
    for (int y = std::max(0, static_cast<int>(c.y() - q)); y <= std::min(h - 1, static_cast<int>(c.y() + q)); ++y)
      for (int x = std::max(0, static_cast<int>(c.x() - q)); x <= std::min(w - 1, static_cast<int>(c.x() + q)); ++x)
        if ((x - c.x()) * (x - c.x()) + (y - c.y()) * (y - c.y()) <= q * q) vals.push_back(f.at<float>(y, x));
    out.ball_level = median_of(vals);
  }
  const double contrast = out.ball_level - out.border_level;
  if (!(contrast >= o.min_ball_contrast)) {
    out.why_not = "no ball-coloured disc (contrast " + fmt1(contrast) + " DN between the centre and the border, " +
                  "needs " + fmt1(o.min_ball_contrast) + ")";
    return out;
  }
  const double t_global = 0.5 * (out.ball_level + out.border_level);
  if (r == 0) {
    // Unknown radius: the area and centroid of the ball-coloured pixels seed the rays.
    double n = 0, sx = 0, sy = 0;
    for (int y = 0; y < h; ++y) {
      const float* q = f.ptr<float>(y);
      for (int x = 0; x < w; ++x)
        if (q[x] > t_global) {
          n += 1;
          sx += x;
          sy += y;
        }
    }
    if (n < 1) {
      out.why_not = "no ball-coloured pixels";
      return out;
    }
    c = Eigen::Vector2d(sx / n, sy / n);
    r = std::clamp(std::sqrt(n / kPi), o.min_ball_radius_px, r_max);
  }

  std::vector<Eigen::Vector2d> pts, dirs(static_cast<std::size_t>(o.edge_rays));
  pts.reserve(dirs.size());
  for (std::size_t k = 0; k < dirs.size(); ++k) {
    const double a = 2 * kPi * static_cast<double>(k) / o.edge_rays;
    dirs[k] = Eigen::Vector2d(std::cos(a), std::sin(a));
  }
  Circle fit;
  for (int round = 0; round < 2; ++round) {
    pts.clear();
    const double rho_out0 = round == 0 ? 1.5 * r : r + 3.0, rho_in = round == 0 ? 0.5 * r : r - 3.0;
    for (const Eigen::Vector2d& dir : dirs) {
      const double dx = dir.x(), dy = dir.y();
      // Stay inside the crop.
      double lim = std::numeric_limits<double>::infinity();
      if (dx > 1e-9) lim = std::min(lim, (w - 1 - c.x()) / dx);
      if (dx < -1e-9) lim = std::min(lim, -c.x() / dx);
      if (dy > 1e-9) lim = std::min(lim, (h - 1 - c.y()) / dy);
      if (dy < -1e-9) lim = std::min(lim, -c.y() / dy);
      if (!(lim > rho_in + 1)) continue;
      const double rho_out = std::min(rho_out0, lim);
      double t = t_global;
      if (round == 1) {
        // Per ray: half-way between the ball just inside the rim and the background just
        // outside it (the shading and the background differ around the ball).
        const double in_level = 0.5 * (sample(f, c.x() + dx * (r - 2.0), c.y() + dy * (r - 2.0)) +
                                       sample(f, c.x() + dx * (r - 2.5), c.y() + dy * (r - 2.5)));
        const double out_rho = std::min(r + 2.5, lim);
        const double out_level = out_rho > r + 1.5 ? sample(f, c.x() + dx * out_rho, c.y() + dy * out_rho)
                                                   : out.border_level;
        if (!(in_level - out_level >= o.min_ball_contrast)) continue;
        t = 0.5 * (in_level + out_level);
      }
      // Coarse steps in the first round (it only seeds the second), fine in the second.
      const double kStep = round == 0 ? 0.5 : 0.25;
      double prev_rho = rho_out;
      float prev = sample(f, c.x() + dx * rho_out, c.y() + dy * rho_out);
      if (prev >= t) continue;  // starts inside the ball: the crop cuts it here
      for (double rho = rho_out - kStep; rho >= rho_in; rho -= kStep) {
        const float v = sample(f, c.x() + dx * rho, c.y() + dy * rho);
        if (v >= t) {
          const double e = prev_rho + (t - prev) / (v - prev) * (rho - prev_rho);
          pts.emplace_back(c.x() + dx * e, c.y() + dy * e);
          break;
        }
        prev = v;
        prev_rho = rho;
      }
    }
    // Fit, drop the points off the circle, refit.
    fit = fit_circle(pts);
    for (int it = 0; it < 3 && fit.ok; ++it) {
      std::vector<Eigen::Vector2d> keep;
      keep.reserve(pts.size());
      for (const auto& q : pts)
        if (std::abs((q - fit.c).norm() - fit.r) <= o.edge_outlier_px) keep.push_back(q);
      if (keep.size() == pts.size()) break;
      pts.swap(keep);
      fit = fit_circle(pts);
    }
    if (!fit.ok || !(fit.r >= o.min_ball_radius_px && fit.r <= r_max)) break;
    c = fit.c;
    r = fit.r;
  }
  const int need = static_cast<int>(std::ceil(o.min_edge_fraction * o.edge_rays));
  if (!fit.ok || static_cast<int>(pts.size()) < std::max(need, 6)) {
    out.why_not = "the ball's edge was found on " + std::to_string(pts.size()) + " of " + std::to_string(o.edge_rays) +
                  " rays (needs " + std::to_string(std::max(need, 6)) + ")";
    return out;
  }
  if (!(fit.r >= o.min_ball_radius_px && fit.r <= r_max)) {
    out.why_not = "fitted radius " + fmt1(fit.r) + " px is outside " + fmt1(o.min_ball_radius_px) + ".." + fmt1(r_max);
    return out;
  }
  if (fit.c.x() < 0 || fit.c.y() < 0 || fit.c.x() > w - 1 || fit.c.y() > h - 1) {
    out.why_not = "fitted centre (" + fmt1(fit.c.x()) + ", " + fmt1(fit.c.y()) + ") lies outside the crop";
    return out;
  }
  out.found = true;
  out.center_px = fit.c;
  out.radius_px = fit.r;
  out.edge_points = static_cast<int>(pts.size());
  return out;
}

LogoImageProcessing::LogoImageProcessing(domain::BallLogo logo, LogoImageProcessingOptions options)
    : logo_(logo), options_(options) {
  if (const std::string why = logo_.validate(); !why.empty())
    throw std::invalid_argument(std::string("LogoImageProcessing: ") + why);
  if (const std::string why = options_.validate(); !why.empty())
    throw std::invalid_argument("LogoImageProcessing: " + why);
  const double r0 = options_.reference_radius_px;
  side_ = 2 * static_cast<int>(std::ceil(r0)) + 3;
  c0_ = (side_ - 1) / 2.0;
  s2_.assign(static_cast<std::size_t>(side_) * side_, 2.f);
  for (int v = 0; v < side_; ++v)
    for (int u = 0; u < side_; ++u) {
      const double x = (u - c0_) / r0, y = (v - c0_) / r0;
      const double s2 = x * x + y * y;
      const int i = v * side_ + u;
      if (s2 <= 1.0) {
        s2_[static_cast<std::size_t>(i)] = static_cast<float>(s2);
        disc_.push_back(i);
      }
    }
}

void LogoImageProcessing::reset_reference() {
  sorted_.clear();
  ring_.clear();
  reference_count_ = 0;
  ring_next_ = 0;
  reference_.release();
}

void LogoImageProcessing::add_to_reference() {
  const std::size_t n = static_cast<std::size_t>(options_.reference_crops), p = disc_.size();
  if (sorted_.empty()) {
    sorted_.assign(p * n, 0);
    ring_.assign(p * n, 0);
  }
  const std::uint8_t* img = normalised_.ptr<std::uint8_t>();
  const std::size_t slot = static_cast<std::size_t>(ring_next_);
  const bool full = reference_count_ >= options_.reference_crops;
  for (std::size_t j = 0; j < p; ++j) {
    const std::uint8_t v = img[disc_[j]];
    std::uint8_t* a = &sorted_[j * n];
    std::uint8_t& in_ring = ring_[slot * p + j];
    if (!full) {
      // Insertion into the sorted window.
      std::size_t k = static_cast<std::size_t>(reference_count_);
      while (k > 0 && a[k - 1] > v) {
        a[k] = a[k - 1];
        --k;
      }
      a[k] = v;
    } else {
      // Replace the oldest value by the new one, keeping the window sorted.
      const std::uint8_t old = in_ring;
      std::size_t k = static_cast<std::size_t>(std::lower_bound(a, a + n, old) - a);
      if (v > old) {
        while (k + 1 < n && a[k + 1] < v) {
          a[k] = a[k + 1];
          ++k;
        }
      } else {
        while (k > 0 && a[k - 1] > v) {
          a[k] = a[k - 1];
          --k;
        }
      }
      a[k] = v;
    }
    in_ring = v;
  }
  ring_next_ = (ring_next_ + 1) % options_.reference_crops;
  reference_count_ = std::min(reference_count_ + 1, options_.reference_crops);
  if (reference_count_ >= options_.min_reference_crops) {
    if (reference_.empty()) reference_ = cv::Mat::zeros(side_, side_, CV_8U);
    std::uint8_t* ref = reference_.ptr<std::uint8_t>();
    const std::size_t mid = static_cast<std::size_t>(reference_count_ / 2);
    for (std::size_t j = 0; j < p; ++j) ref[disc_[j]] = sorted_[j * n + mid];
  }
}

LogoResult LogoImageProcessing::process(const cv::Mat& crop, const BallSeed& seed, std::string_view name) {
  LogoResult res;
  const std::string who(name);
  auto fail = [&](LogoStatus s, CropProblem problem, const std::string& why) {
    res.status = s;
    res.crop_problem = problem;
    res.message = who + ": " + why;
    res.visibility = -1;
    return res;
  };
  if (crop.empty()) return fail(LogoStatus::kBadCrop, CropProblem::kNoPixels, "empty crop (no pixels)");
  if (crop.type() != CV_8UC3 && crop.type() != CV_8UC1)
    return fail(LogoStatus::kBadCrop, CropProblem::kPixelType,
                "crop of OpenCV type " + std::to_string(crop.type()) + " (expected 8-bit BGR or 8-bit grey)");
  if (crop.cols < options_.min_crop_px || crop.rows < options_.min_crop_px || crop.cols > options_.max_crop_px ||
      crop.rows > options_.max_crop_px)
    return fail(LogoStatus::kBadCrop, CropProblem::kWrongSize,
                "crop size " + std::to_string(crop.cols) + "x" + std::to_string(crop.rows) + " is outside " +
                    std::to_string(options_.min_crop_px) + ".." + std::to_string(options_.max_crop_px) + " px");
  const BallCircle circle = fit_ball_circle(crop, seed, options_);
  if (!circle.found) return fail(LogoStatus::kNoBall, CropProblem::kNone, "no ball: " + circle.why_not);
  res.ball_center_px = circle.center_px;
  res.ball_radius_px = circle.radius_px;

  // 2. Normalised image: the ball at the centre with radius reference_radius_px.
  const double r0 = options_.reference_radius_px, k = circle.radius_px / r0;
  if (crop.channels() == 3) {
    cv::extractChannel(crop, feature_, 2);
  } else {
    feature_ = crop;
  }
  const cv::Matx23d m(k, 0, circle.center_px.x() - c0_ * k, 0, k, circle.center_px.y() - c0_ * k);
  cv::warpAffine(feature_, normalised_, m, cv::Size(side_, side_), cv::INTER_LINEAR | cv::WARP_INVERSE_MAP,
                 cv::BORDER_REPLICATE);

  // 4. Logo pixels inside the usable disc.
  const double s_max = std::max(0.0, 1.0 - options_.rim_band_px / circle.radius_px);
  const float s2_max = static_cast<float>(s_max * s_max);
  const std::uint8_t* img = normalised_.ptr<std::uint8_t>();
  std::array<int, 256> hist{};
  int usable = 0;
  for (const int i : disc_)
    if (s2_[static_cast<std::size_t>(i)] <= s2_max) {
      ++hist[img[i]];
      ++usable;
    }
  int level = 0;
  for (int acc = 0; level < 255; ++level) {
    acc += hist[static_cast<std::size_t>(level)];
    if (2 * acc > usable) break;
  }
  const bool use_reference = reference_count_ >= options_.min_reference_crops && !reference_.empty();
  res.used_reference = use_reference;
  const float dark = static_cast<float>(options_.dark_fraction * level);
  const float keep = static_cast<float>(1.0 - options_.difference_fraction);
  marks_.create(side_, side_, CV_8U);
  marks_.setTo(0);
  std::uint8_t* mk = marks_.ptr<std::uint8_t>();
  const std::uint8_t* ref = use_reference ? reference_.ptr<std::uint8_t>() : nullptr;
  for (const int i : disc_) {
    if (s2_[static_cast<std::size_t>(i)] > s2_max) continue;
    const float v = img[i];
    bool ink = v < dark;
    if (ref && !ink) ink = v < keep * static_cast<float>(ref[i]);
    if (ink) mk[i] = 255;
  }
  if (options_.closing_px > 1) {
    const cv::Mat kernel =
        cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(options_.closing_px, options_.closing_px));
    cv::morphologyEx(marks_, marks_, cv::MORPH_CLOSE, kernel);
    for (int i = 0; i < side_ * side_; ++i)
      if (s2_[static_cast<std::size_t>(i)] > s2_max) mk[i] = 0;
  }
  const int labels = cv::connectedComponentsWithStats(marks_, labels_, stats_, centroids_, 8, CV_32S);
  int best = 0, best_area = 0;
  for (int l = 1; l < labels; ++l) {
    const int a = stats_.at<int>(l, cv::CC_STAT_AREA);
    if (a > best_area) {
      best_area = a;
      best = l;
    }
  }
  region_.create(side_, side_, CV_8U);
  region_.setTo(0);
  res.logo_pixels = best_area;
  std::string note = use_reference ? "" : "reference not ready (" + std::to_string(reference_count_) + " of " +
                                              std::to_string(options_.min_reference_crops) +
                                              " crops): colour threshold only";
  const double min_px = options_.min_logo_pixels;
  res.visibility = std::clamp((best_area - min_px) / min_px, -1.0, 1.0);
  auto not_visible = [&](const std::string& why) {
    res.status = LogoStatus::kNotVisible;
    res.message = who + ": " + why + (note.empty() ? "" : "; " + note);
    res.logo_view = Eigen::Vector3d::Zero();
    add_to_reference();
    return res;
  };
  if (best == 0) return not_visible("no logo pixels");

  // 5, 6. The region's pixels on the unit sphere.
  const int* lab = labels_.ptr<int>();
  std::uint8_t* rg = region_.ptr<std::uint8_t>();
  for (int i = 0; i < side_ * side_; ++i)
    if (lab[i] == best) rg[i] = 255;
  const double cut_s = s_max - 1.5 / r0;  // a region pixel beyond this touches the cut
  Eigen::Vector3d contour_sum = Eigen::Vector3d::Zero(), area_sum = Eigen::Vector3d::Zero();
  double area = 0;
  bool touches_cut = false;
  for (int v = 0; v < side_; ++v)
    for (int u = 0; u < side_; ++u) {
      const int i = v * side_ + u;
      if (!rg[i]) continue;
      const double s2 = s2_[static_cast<std::size_t>(i)];
      const double z = -std::sqrt(std::max(1e-6, 1.0 - s2));
      const Eigen::Vector3d p((u - c0_) / r0, (v - c0_) / r0, z);
      const double wa = 1.0 / -z;  // solid angle per normalised pixel area
      area_sum += wa * p;
      area += wa;
      if (s2 > cut_s * cut_s) touches_cut = true;
      const bool edge = u == 0 || v == 0 || u == side_ - 1 || v == side_ - 1 || !rg[i - 1] || !rg[i + 1] ||
                        !rg[i - side_] || !rg[i + side_];
      if (edge) contour_sum += p;
    }
  area /= r0 * r0;
  const double rho = logo_.angular_radius;
  const double full_area = 2 * kPi * (1 - std::cos(rho));
  res.visible_fraction = std::min(1.0, area / full_area);

  Eigen::Vector3d centre;
  if (!options_.segment_fit || !touches_cut) {
    centre = contour_sum;
  } else {
    centre = area_sum;
    if (res.visible_fraction < 1.0 && centre.norm() > 1e-12) {
      const Eigen::Vector3d c = centre.normalized();
      const double beta = rho * segment_centroid_distance(segment_half_angle(res.visible_fraction));
      const Eigen::Vector3d axis = Eigen::Vector3d(0, 0, -1).cross(c);
      if (axis.norm() > 1e-9) {
        const Eigen::Vector3d kk = axis.normalized();
        centre = std::cos(beta) * c + std::sin(beta) * kk.cross(c);
        res.segment_corrected = true;
      }
    }
  }
  if (!(centre.allFinite() && centre.norm() > 1e-12)) return not_visible("degenerate logo region");
  centre.normalize();
  if (best_area < options_.min_logo_pixels)
    return not_visible(std::to_string(best_area) + " logo pixels (needs " + std::to_string(options_.min_logo_pixels) +
                       ")");
  if (options_.segment_fit) {
    res.visibility = std::min(res.visibility, std::clamp(-centre.z() / std::sin(rho), -1.0, 1.0));
    if (!(centre.z() < std::sin(options_.max_centre_beyond_limb)))
      return not_visible("the logo's centre lies beyond the limb (segment fit)");
  }
  res.status = LogoStatus::kVisible;
  res.logo_view = centre;
  res.message = note.empty() ? "" : who + ": " + note;
  add_to_reference();
  return res;
}

}  // namespace topspin::logo
