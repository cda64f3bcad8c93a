// The updated ball detector of the dissertation (section 3.1, Fig. 3.1 right, Algorithm 1;
// section 4.1, Table 4.1 "red diff + filtering"): red-channel difference to frame n-7,
// threshold, blob ranking over seven properties, centre of the minimal enclosing circle.
//
// Pipeline for the searched region (ROI or whole image, see detector.h):
//   1. D = max(0, R_n - R_{n-7}) on the red channel only (the balls are orange; negative
//      differences, where the ball was in frame n-7, are capped to zero);
//   2. binary = D > red_difference_threshold (one fused pass over both frames, no HSV; rows
//      skipped where no ball-sized blob can be, see red_difference_mask);
//   3. outer contours of the white blobs (blob_extraction.h);
//   4. Algorithm 1 (blob_ranking.h): hard shape limits, then the rank sum of aspect ratio, area,
//      extent, circularity, median colour in frame n, median red difference and distance to the
//      predicted ball; the best blob above min_rank is the ball, its position the centre of its
//      minimal enclosing circle.
//   5. (Our extension, MergedBlobSplit, on by default; off reproduces the dissertation's
//      pipeline.) If no blob qualifies, blobs that failed are re-segmented by colour: only their
//      pixels whose colour in frame n is ball-like (hue near ranking.ball_hue, saturated) are
//      kept, and the pieces are ranked by Algorithm 1 again. This recovers the ball in front of
//      or beside the moving red racket, skin or a differently coloured robot (dissertation
//      Fig. 4.1, first two rows), where the red difference merges ball and object into one
//      blob that is no longer round.
// Parameters that matter: red_difference_threshold (DN), ranking.min_rank, the area range (ball
// size in pixels for the rig), ranking.ball_hue (ball colour).
// Speed targets (benchmarks/vision_render): <= 0.15 ms per 160x160 ROI, <= 0.9 ms per 1280x1024
// frame, >= 2x faster than BallDetector2018 on the same frames.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "topspin/vision/blob_extraction.h"
#include "topspin/vision/blob_ranking.h"
#include "topspin/vision/detector.h"

namespace topspin::vision {

// Colour re-segmentation of merged blobs (step 5 above).
struct MergedBlobSplit {
  bool enabled = true;
  // A pixel is ball-coloured if its hue is within hue_tolerance of ranking.ball_hue (OpenCV
  // units, 0..180) and its saturation and value are at least min_saturation / min_value (0..255).
  double hue_tolerance = 2.0;
  double min_saturation = 130;
  double min_value = 60;
  // Only blobs at least this large (px^2) are split (smaller ones are already ball-sized).
  double min_blob_area_px = 60;
  // At most this many blobs are split per searched region (largest first).
  int max_blobs = 8;
};

struct UpdatedDetectorOptions {
  DetectorCommonOptions common;
  // A pixel is foreground if its red value rose by more than this between frame n-7 and n
  // (8-bit digital numbers). Default 25: about 5 sigma of the difference of two noisy frames in
  // the brightest regions (sigma about 3.5 DN per frame there), far below the rise of an orange
  // ball over the dark table, floor or walls (100-200 DN).
  int red_difference_threshold = 25;
  BlobRankingOptions ranking;
  MergedBlobSplit split;
};

class RedDifferenceBallDetector final : public BallDetector {
 public:
  // Throws std::invalid_argument on invalid options.
  explicit RedDifferenceBallDetector(std::string camera_id, UpdatedDetectorOptions options = {});
  const char* name() const override { return "updated"; }
  const UpdatedDetectorOptions& options() const { return options_; }
  // The blobs examined in the last searched region (for figures and diagnostics), and the
  // colour-split pieces if step 5 ran (empty otherwise).
  const BlobSelection& last_selection() const { return selection_; }
  const BlobSelection& last_split_selection() const { return split_selection_; }
  // The binary image of the last searched region (rows with last_row_active()[y] == 0 are
  // unspecified, see red_difference_mask).
  const cv::Mat& last_binary() const { return binary_; }
  const std::vector<std::uint8_t>& last_row_active() const { return row_active_; }

 protected:
  RegionResult find_in_region(const cv::Mat& current, const cv::Mat& previous,
                              const cv::Rect& region,
                              const std::optional<Eigen::Vector2d>& reference) override;

 private:
  void split_merged_blobs(const cv::Mat& current, const cv::Mat& previous, const cv::Rect& region,
                          const std::optional<Eigen::Vector2d>& reference);
  UpdatedDetectorOptions options_;
  int row_stride_ = 1;
  cv::Mat binary_;
  std::vector<std::uint8_t> row_active_;
  BlobContours contours_;
  BlobSelection selection_;
  BlobSelection split_selection_;
  cv::Mat gate_;
  BlobContours split_contours_;
  std::vector<std::vector<cv::Point>> pieces_;
};

// Steps 1-2 for one region: binary(y, x) = 255 if R_current - R_previous > threshold else 0,
// for the pixels of `region` (binary is resized to region.size()); row_active[y] = 1 if row y
// holds a white pixel. For speed (the frames are read from memory once per frame, and most rows
// of a difference image are black) only every row_stride-th row is always computed, the rows
// within row_stride - 1 of an active one afterwards. Rows with row_active[y] == 0 are black as
// far as blobs go: computed and black, or skipped, which can only hide blobs shorter than
// row_stride rows. Their binary content is unspecified. Both frames CV_8UC3 of the same size
// containing region. portable = true forces the portable SIMD path (OpenCV universal
// intrinsics) instead of the SSSE3 one picked at run time on x86.
void red_difference_mask(const cv::Mat& current, const cv::Mat& previous, const cv::Rect& region,
                         int threshold, cv::Mat& binary, std::vector<std::uint8_t>& row_active,
                         int row_stride = 1, bool portable = false);

// The largest row stride (1..4) for which every blob that can pass the ranking's hard limits
// (min_area_px, min_aspect) is at least that many rows tall: 3 with the defaults.
int safe_row_stride(const BlobRankingOptions& ranking, const MergedBlobSplit& split);

}  // namespace topspin::vision
