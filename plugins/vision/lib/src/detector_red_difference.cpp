// Updated ball detector (dissertation section 3.1), see detector_red_difference.h.
#include "topspin/vision/detector_red_difference.h"

#include <opencv2/core/hal/intrin.hpp>

#if defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>
#endif

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace topspin::vision {

namespace {

// One row: out[x] = 255 if R_a - R_b > thr else 0 (BGR rows); returns true if any pixel is set.
bool red_row_portable(const std::uint8_t* a, const std::uint8_t* b, std::uint8_t* out, int w, std::uint8_t thr) {
  int x = 0;
  std::uint8_t active = 0;
#if CV_SIMD128
  const cv::v_uint8x16 vthr = cv::v_setall_u8(thr);
  cv::v_uint8x16 any = cv::v_setzero_u8();
  for (; x + 16 <= w; x += 16) {
    cv::v_uint8x16 b0, g0, r0, b1, g1, r1;
    cv::v_load_deinterleave(a + 3 * x, b0, g0, r0);
    cv::v_load_deinterleave(b + 3 * x, b1, g1, r1);
    const cv::v_uint8x16 m = (r0 - r1) > vthr;  // saturating subtraction
    cv::v_store(out + x, m);
    any = any | m;
  }
  active = cv::v_check_any(any) ? 1 : 0;
#endif
  for (; x < w; ++x) {
    const int d = int(a[3 * x + 2]) - int(b[3 * x + 2]);
    const std::uint8_t m = d > thr ? 255 : 0;
    out[x] = m;
    active |= m;
  }
  return active != 0;
}

#if defined(__x86_64__) && defined(__GNUC__)
// The red bytes of 16 BGR pixels with three byte shuffles (SSSE3) instead of a full
// three-channel deinterleave.
__attribute__((target("ssse3"))) inline __m128i red16(const std::uint8_t* p) {
  const __m128i v0 = _mm_loadu_si128(reinterpret_cast<const __m128i*>(p));
  const __m128i v1 = _mm_loadu_si128(reinterpret_cast<const __m128i*>(p + 16));
  const __m128i v2 = _mm_loadu_si128(reinterpret_cast<const __m128i*>(p + 32));
  const __m128i s0 = _mm_shuffle_epi8(v0, _mm_setr_epi8(2, 5, 8, 11, 14, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1));
  const __m128i s1 = _mm_shuffle_epi8(v1, _mm_setr_epi8(-1, -1, -1, -1, -1, 1, 4, 7, 10, 13, -1, -1, -1, -1, -1, -1));
  const __m128i s2 = _mm_shuffle_epi8(v2, _mm_setr_epi8(-1, -1, -1, -1, -1, -1, -1, -1, -1, -1, 0, 3, 6, 9, 12, 15));
  return _mm_or_si128(_mm_or_si128(s0, s1), s2);
}

__attribute__((target("ssse3"))) bool red_row_ssse3(const std::uint8_t* a, const std::uint8_t* b, std::uint8_t* out,
                                                    int w, std::uint8_t thr) {
  const __m128i bias = _mm_set1_epi8(static_cast<char>(0x80));
  const __m128i vthr = _mm_set1_epi8(static_cast<char>(thr ^ 0x80));  // unsigned compare via bias
  __m128i any = _mm_setzero_si128();
  int x = 0;
  for (; x + 16 <= w; x += 16) {
    const __m128i d = _mm_subs_epu8(red16(a + 3 * x), red16(b + 3 * x));
    const __m128i m = _mm_cmpgt_epi8(_mm_xor_si128(d, bias), vthr);
    _mm_storeu_si128(reinterpret_cast<__m128i*>(out + x), m);
    any = _mm_or_si128(any, m);
  }
  bool active = _mm_movemask_epi8(any) != 0;
  for (; x < w; ++x) {
    const int d = int(a[3 * x + 2]) - int(b[3 * x + 2]);
    const std::uint8_t m = d > thr ? 255 : 0;
    out[x] = m;
    active |= m != 0;
  }
  return active;
}

bool have_ssse3() {
  static const bool yes = __builtin_cpu_supports("ssse3");
  return yes;
}
#endif

using RowFn = bool (*)(const std::uint8_t*, const std::uint8_t*, std::uint8_t*, int, std::uint8_t);

RowFn row_function(bool portable) {
#if defined(__x86_64__) && defined(__GNUC__)
  if (!portable && have_ssse3()) return red_row_ssse3;
#endif
  (void)portable;
  return red_row_portable;
}

}  // namespace

void red_difference_mask(const cv::Mat& current, const cv::Mat& previous, const cv::Rect& region,
                         int threshold, cv::Mat& binary, std::vector<std::uint8_t>& row_active,
                         int row_stride, bool portable) {
  if (row_stride < 1) throw std::logic_error("red_difference_mask: row_stride must be >= 1");
  binary.create(region.height, region.width, CV_8UC1);
  row_active.assign(region.height, 0);
  const std::uint8_t thr = static_cast<std::uint8_t>(std::clamp(threshold, 0, 255));
  const int w = region.width, h = region.height;
  const RowFn row = row_function(portable);
  auto run = [&](int y) {
    const std::uint8_t* a = current.ptr<std::uint8_t>(region.y + y) + 3 * region.x;
    const std::uint8_t* b = previous.ptr<std::uint8_t>(region.y + y) + 3 * region.x;
    row_active[y] = row(a, b, binary.ptr<std::uint8_t>(y), w, thr) ? 1 : 0;
  };
  // Pass 1: every row_stride-th row. Pass 2: the rows within row_stride - 1 of an active one.
  // A blob row_stride or more rows tall always crosses a pass-1 row, and then every one of its
  // rows is computed; shorter blobs between two black pass-1 rows are skipped.
  for (int y = 0; y < h; y += row_stride) run(y);
  if (row_stride == 1) return;
  int done_to = -1;  // rows up to here are computed
  for (int c = 0; c < h; c += row_stride) {
    if (!row_active[c]) continue;
    for (int y = std::max(c - row_stride + 1, done_to + 1); y <= std::min(h - 1, c + row_stride - 1); ++y) {
      if (y % row_stride != 0) run(y);
    }
    done_to = std::max(done_to, std::min(h - 1, c + row_stride - 1));
  }
}

int safe_row_stride(const BlobRankingOptions& r, const MergedBlobSplit& split) {
  // Largest stride s <= 4 such that no blob shorter than s rows can be a candidate: a blob h rows
  // tall with aspect >= min_aspect is at most h / min_aspect wide, and its contour polygon
  // (through the boundary pixel centres) has an area of at most (h - 1)(width - 1).
  (void)split;
  int stride = 1;
  for (int s = 2; s <= 4; ++s) {
    bool safe = r.min_aspect > 0;
    for (int h = 1; h < s && safe; ++h) {
      const double max_width = h / r.min_aspect;
      if ((h - 1) * std::max(0.0, max_width - 1) >= r.min_area_px) safe = false;
    }
    if (!safe) break;
    stride = s;
  }
  return stride;
}

RedDifferenceBallDetector::RedDifferenceBallDetector(std::string camera_id, UpdatedDetectorOptions options)
    : BallDetector(std::move(camera_id), options.common), options_(options) {
  if (std::string problem = validate(options_.ranking); !problem.empty()) {
    throw std::invalid_argument("RedDifferenceBallDetector(" + camera_id_ + "): " + problem);
  }
  if (options_.red_difference_threshold < 0 || options_.red_difference_threshold > 254) {
    throw std::invalid_argument("RedDifferenceBallDetector(" + camera_id_ +
                                "): red_difference_threshold must be in 0..254");
  }
  row_stride_ = safe_row_stride(options_.ranking, options_.split);
}

void RedDifferenceBallDetector::split_merged_blobs(const cv::Mat& current, const cv::Mat& previous,
                                             const cv::Rect& region,
                                             const std::optional<Eigen::Vector2d>& reference) {
  const MergedBlobSplit& o = options_.split;
  const double hue0 = options_.ranking.ball_hue;
  // Blobs that failed Algorithm 1 and are large enough to hide a ball, largest first.
  std::vector<int> order;
  for (std::size_t i = 0; i < selection_.candidates.size(); ++i) {
    if (selection_.candidates[i].shape.area >= o.min_blob_area_px) order.push_back(static_cast<int>(i));
  }
  std::sort(order.begin(), order.end(), [&](int a, int b) {
    return selection_.candidates[a].shape.area > selection_.candidates[b].shape.area;
  });
  if (static_cast<int>(order.size()) > o.max_blobs) order.resize(o.max_blobs);
  pieces_.clear();
  gate_.create(region.size(), CV_8UC1);
  gate_.setTo(cv::Scalar(0));
  for (int i : order) {
    const cv::Rect rect = selection_.candidates[i].shape.bounding_rect & region;
    // Keep the blob's foreground pixels whose colour in frame n is ball-like.
    for (int y = rect.y; y < rect.y + rect.height; ++y) {
      const cv::Vec3b* cur = current.ptr<cv::Vec3b>(y);
      const std::uint8_t* bin = binary_.ptr<std::uint8_t>(y - region.y);
      std::uint8_t* g = gate_.ptr<std::uint8_t>(y - region.y);
      for (int x = rect.x; x < rect.x + rect.width; ++x) {
        if (!bin[x - region.x]) continue;
        const Eigen::Vector3d hsv = bgr_to_hsv(cur[x]);
        double dh = std::abs(hsv[0] - hue0);
        dh = std::min(dh, 180 - dh);
        g[x - region.x] = (dh <= o.hue_tolerance && hsv[1] >= o.min_saturation && hsv[2] >= o.min_value) ? 255 : 0;
      }
    }
    const cv::Rect local(rect.x - region.x, rect.y - region.y, rect.width, rect.height);
    find_blob_contours(gate_(local), {}, rect.tl(), 64, split_contours_);
    for (auto& c : split_contours_.contours) pieces_.push_back(std::move(c));
  }
  if (pieces_.empty()) return;
  rank_blobs(pieces_, current, previous, gate_, region, reference, options_.ranking, split_selection_);
}

BallDetector::RegionResult RedDifferenceBallDetector::find_in_region(
    const cv::Mat& current, const cv::Mat& previous, const cv::Rect& region,
    const std::optional<Eigen::Vector2d>& reference) {
  RegionResult result;
  red_difference_mask(current, previous, region, options_.red_difference_threshold, binary_,
                      row_active_, row_stride_);
  // A few hundred blobs mean a global change (light switched, camera moved): rank the first ones.
  constexpr int kMaxContours = 512;
  find_blob_contours(binary_, row_active_, region.tl(), kMaxContours, contours_);
  rank_blobs(contours_.contours, current, previous, binary_, region, reference, options_.ranking,
             selection_);
  result.candidates = static_cast<int>(contours_.contours.size());
  split_selection_.candidates.clear();
  split_selection_.best = -1;
  split_selection_.found = false;
  const BlobSelection* chosen = selection_.found ? &selection_ : nullptr;
  if (!chosen && options_.split.enabled) {
    split_merged_blobs(current, previous, region, reference);
    if (split_selection_.found) chosen = &split_selection_;
  }
  if (chosen) {
    const BlobCandidate& c = chosen->candidates[chosen->best];
    BallDetection d;
    d.pixel = c.center;
    d.radius_px = c.radius;
    d.area_px = c.shape.area;
    d.score = c.rank;
    result.ball = d;
  }
  return result;
}

}  // namespace topspin::vision
