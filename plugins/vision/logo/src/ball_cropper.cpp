#include "topspin/logo/ball_cropper.h"

#include <cmath>
#include <algorithm>
#include <numbers>
#include <optional>
#include <stdexcept>

#include <opencv2/imgproc.hpp>

#include "topspin/domain/ball_logo.h"

namespace topspin::logo {

std::string BallCropperOptions::validate() const {
  if (crop_size < 16 || crop_size > 1024) return "crop_size must be in 16..1024";
  if (!(std::isfinite(crop_scale) && crop_scale > 0.05 && crop_scale < 20)) return "crop_scale must be in (0.05, 20)";
  if (!(std::isfinite(difference_threshold) && difference_threshold > 0 && difference_threshold < 255))
    return "difference_threshold must be in (0, 255)";
  if (min_area < 1 || max_area < min_area) return "need 1 <= min_area <= max_area";
  if (!(std::isfinite(background_rate) && background_rate > 0 && background_rate <= 1))
    return "background_rate must be in (0, 1]";
  if (background_every < 1) return "background_every must be >= 1";
  if (search_step < 1 || search_step > 16) return "search_step must be in 1..16";
  return "";
}

const char* to_string(CropStatus s) {
  switch (s) {
    case CropStatus::kCropped: return "cropped";
    case CropStatus::kNoBall: return "no_ball";
    case CropStatus::kBadFrame: return "bad_frame";
  }
  return "unknown";
}

Eigen::Quaterniond view_frame_for_ray(const domain::CameraModel& camera, const Eigen::Vector3d& ray_table) {
  const Eigen::Vector3d c = camera.camera_center();
  return domain::table_from_view(c, camera.table_from_camera.linear().col(0), c + ray_table);
}

BallCropper::BallCropper(domain::CameraModel camera, BallCropperOptions options)
    : camera_(std::move(camera)), options_(options) {
  if (const std::string why = camera_.validate(); !why.empty())
    throw std::invalid_argument("BallCropper: camera " + camera_.id + ": " + why);
  if (const std::string why = options_.validate(); !why.empty()) throw std::invalid_argument("BallCropper: " + why);
}

namespace {

// Every step-th pixel of an image (nearest neighbour, starting at pixel 0).
cv::Mat subsample(const cv::Mat& image, int step) {
  if (step == 1) return image.clone();
  cv::Mat out((image.rows + step - 1) / step, (image.cols + step - 1) / step, image.type());
  for (int y = 0; y < out.rows; ++y) {
    const auto* src = image.ptr<cv::Vec3b>(y * step);
    auto* dst = out.ptr<cv::Vec3b>(y);
    for (int x = 0; x < out.cols; ++x) dst[x] = src[x * step];
  }
  return out;
}

// The largest channel of |a - b| above threshold, as a 0/255 mask.
cv::Mat difference_mask(const cv::Mat& a, const cv::Mat& b, double threshold) {
  cv::Mat mask(a.size(), CV_8U);
  const int thr = static_cast<int>(std::ceil(threshold));
  for (int y = 0; y < a.rows; ++y) {
    const auto* pa = a.ptr<cv::Vec3b>(y);
    const auto* pb = b.ptr<cv::Vec3b>(y);
    auto* m = mask.ptr<std::uint8_t>(y);
    for (int x = 0; x < a.cols; ++x) {
      const int d = std::max({std::abs(pa[x][0] - pb[x][0]), std::abs(pa[x][1] - pb[x][1]), std::abs(pa[x][2] - pb[x][2])});
      m[x] = d > thr ? 255 : 0;
    }
  }
  return mask;
}

struct Blob {
  int area = 0;
  cv::Rect box;
  Eigen::Vector2d centroid = Eigen::Vector2d::Zero();
};

// The largest connected blob of a mask with area in [min_area, max_area] (max_area < 0: any).
std::optional<Blob> largest_blob(const cv::Mat& mask, int min_area, int max_area) {
  cv::Mat labels, stats, centroids;
  const int n = cv::connectedComponentsWithStats(mask, labels, stats, centroids, 8, CV_32S);
  std::optional<Blob> best;
  for (int i = 1; i < n; ++i) {
    const int area = stats.at<int>(i, cv::CC_STAT_AREA);
    if (area < min_area || (max_area >= 0 && area > max_area) || (best && area <= best->area)) continue;
    Blob b;
    b.area = area;
    b.box = cv::Rect(stats.at<int>(i, cv::CC_STAT_LEFT), stats.at<int>(i, cv::CC_STAT_TOP),
                     stats.at<int>(i, cv::CC_STAT_WIDTH), stats.at<int>(i, cv::CC_STAT_HEIGHT));
    b.centroid = Eigen::Vector2d(centroids.at<double>(i, 0), centroids.at<double>(i, 1));
    best = b;
  }
  return best;
}

}  // namespace

cv::Mat BallCropper::moving(const cv::Mat& frame, const cv::Rect& window) const {
  return difference_mask(frame(window), background_(window), options_.difference_threshold);
}

CropResult BallCropper::process(const cv::Mat& frame, std::int64_t sequence) {
  CropResult r;
  auto bad = [&](const std::string& why) {
    r.status = CropStatus::kBadFrame;
    r.message = camera_.id + " frame " + std::to_string(sequence) + ": " + why;
    r.problem = why;
    return r;
  };
  if (frame.empty()) return bad("empty frame");
  if (frame.type() != CV_8UC3) return bad("not an 8-bit BGR image");
  if (frame.cols != camera_.width || frame.rows != camera_.height)
    return bad("size " + std::to_string(frame.cols) + "x" + std::to_string(frame.rows) + " is not the calibration's " +
               std::to_string(camera_.width) + "x" + std::to_string(camera_.height));
  const int step = options_.search_step;
  if (background_.empty()) {
    background_ = frame.clone();
    small_background_ = subsample(background_, step);
    r.message = "first frame: background started";
    return r;
  }
  ++frames_;
  // Coarse search over the whole frame, then the blob at full resolution around the candidate.
  const cv::Mat small = subsample(frame, step);
  const int min_small = std::max(1, options_.min_area / (step * step) / 2);
  const std::optional<Blob> coarse = largest_blob(difference_mask(small, small_background_, options_.difference_threshold),
                                                  min_small, -1);
  std::optional<Blob> ball;
  const cv::Rect full(0, 0, frame.cols, frame.rows);
  if (coarse) {
    const cv::Rect box(coarse->box.x * step, coarse->box.y * step, coarse->box.width * step, coarse->box.height * step);
    const int pad = 2 * step + 8;
    const cv::Rect window = cv::Rect(box.x - pad, box.y - pad, box.width + 2 * pad, box.height + 2 * pad) & full;
    if (auto b = largest_blob(moving(frame, window), options_.min_area, options_.max_area)) {
      b->box.x += window.x;
      b->box.y += window.y;
      b->centroid += Eigen::Vector2d(window.x, window.y);
      ball = b;
    }
  }
  // Background: blend the frame in every background_every frames, except around the ball.
  if (frames_ % options_.background_every == 0) {
    cv::Mat blended;
    cv::addWeighted(frame, options_.background_rate, background_, 1.0 - options_.background_rate, 0.0, blended);
    if (ball) {
      const int pad = std::max(ball->box.width, ball->box.height) / 2 + 4;
      const cv::Rect keep = cv::Rect(ball->box.x - pad, ball->box.y - pad, ball->box.width + 2 * pad,
                                     ball->box.height + 2 * pad) & full;
      background_(keep).copyTo(blended(keep));
    }
    background_ = blended;
    small_background_ = subsample(background_, step);
  }
  if (!ball) {
    r.message = coarse ? "no moving blob of the ball's size" : "nothing moved";
    return r;
  }
  if (ball->box.x <= 0 || ball->box.y <= 0 || ball->box.x + ball->box.width >= frame.cols ||
      ball->box.y + ball->box.height >= frame.rows) {
    r.message = "the ball touches the image border";
    return r;
  }
  return crop_at(frame, ball->centroid, std::sqrt(ball->area / std::numbers::pi));
}

CropResult BallCropper::crop_at(const cv::Mat& frame, const Eigen::Vector2d& ball_px, double blob_radius_px) const {
  CropResult r;
  r.ball_px = ball_px;
  r.blob_radius_px = blob_radius_px;
  const Eigen::Vector3d ray = camera_.ray_in_table(ball_px);
  if (!ray.allFinite()) {
    r.message = "no ray through the ball's pixel";
    return r;
  }
  r.table_from_view = view_frame_for_ray(camera_, ray);
  const int s = options_.crop_size;
  const double c = (s - 1) / 2.0, f = options_.crop_scale * camera_.intrinsics.fx;
  // camera_from_view = camera_from_table * table_from_view (rotations only).
  const Eigen::Matrix3d cam_from_view =
      camera_.table_from_camera.linear().transpose() * r.table_from_view.toRotationMatrix();
  cv::Mat map(s, s, CV_32FC2);
  for (int v = 0; v < s; ++v) {
    auto* row = map.ptr<cv::Vec2f>(v);
    for (int u = 0; u < s; ++u) {
      const Eigen::Vector3d d = cam_from_view * Eigen::Vector3d((u - c) / f, (v - c) / f, 1.0);
      if (!(d.z() > 1e-6)) {
        row[u] = cv::Vec2f(-1e4f, -1e4f);
        continue;
      }
      const Eigen::Vector2d p = camera_.distort_normalized(Eigen::Vector2d(d.x() / d.z(), d.y() / d.z()));
      row[u] = cv::Vec2f(static_cast<float>(p.x()), static_cast<float>(p.y()));
    }
  }
  cv::remap(frame, r.image, map, cv::noArray(), cv::INTER_LINEAR, cv::BORDER_REPLICATE);
  r.status = CropStatus::kCropped;
  r.crop_center_px = Eigen::Vector2d(c, c);
  // The blob's radius in the frame, at the virtual camera's scale (the stretch off the axis is
  // under the accuracy the logo methods need from it: they fit the circle themselves).
  r.crop_radius_px = blob_radius_px * options_.crop_scale;
  r.origin_px = ball_px - Eigen::Vector2d(c, c) / options_.crop_scale;
  return r;
}

}  // namespace topspin::logo
