// Blob building blocks: the fused red-difference threshold, band-restricted contour search,
// shape features, rank functions and the colour conversion of Algorithm 1.
#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <random>

#include "synthetic_frames.h"
#include "topspin/vision/blob_extraction.h"
#include "topspin/vision/blob_ranking.h"
#include "topspin/vision/blob_shape.h"
#include "topspin/vision/detector_red_difference.h"

namespace topspin::vision {
namespace {

cv::Mat random_image(int w, int h, std::uint64_t seed) {
  cv::Mat img(h, w, CV_8UC3);
  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<int> u(0, 255);
  for (int y = 0; y < h; ++y) {
    auto* p = img.ptr<std::uint8_t>(y);
    for (int x = 0; x < 3 * w; ++x) p[x] = static_cast<std::uint8_t>(u(rng));
  }
  return img;
}

// Sparse motion: a few moving blobs on otherwise equal frames (what the row skipping is for).
void add_blobs(cv::Mat& img, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<int> ux(0, img.cols - 1), uy(0, img.rows - 1), ur(0, 6);
  for (int i = 0; i < 6; ++i) cv::circle(img, {ux(rng), uy(rng)}, ur(rng), cv::Scalar(0, 0, 255), cv::FILLED);
  img.at<cv::Vec3b>(uy(rng), ux(rng)) = cv::Vec3b(0, 0, 255);  // single-pixel speck
}

TEST(RedDifferenceMask, MatchesScalarDefinitionForOddRegionsOnBothPaths) {
  for (int variant = 0; variant < 2; ++variant) {
    cv::Mat a, b;
    if (variant == 0) {  // dense: random frames
      a = random_image(203, 97, 1);
      b = random_image(203, 97, 2);
    } else {  // sparse
      b = random_image(203, 97, 3);
      cv::Mat dark = b.clone();
      for (int y = 0; y < dark.rows; ++y) {
        for (int x = 0; x < dark.cols; ++x) dark.at<cv::Vec3b>(y, x)[2] /= 4;
      }
      b = dark;
      a = dark.clone();
      add_blobs(a, 9);
    }
    for (const cv::Rect region : {cv::Rect(0, 0, 203, 97), cv::Rect(3, 5, 77, 41), cv::Rect(150, 90, 53, 7),
                                  cv::Rect(1, 1, 15, 3)}) {
      for (int thr : {0, 30, 128, 254}) {
        for (const auto& [stride, portable] : {std::pair{1, false}, std::pair{2, true}, std::pair{3, false}, std::pair{3, true}}) {
          cv::Mat bin;
          std::vector<std::uint8_t> rows;
          red_difference_mask(a, b, region, thr, bin, rows, stride, portable);
          ASSERT_EQ(bin.size(), region.size());
          ASSERT_EQ(rows.size(), static_cast<std::size_t>(region.height));
          for (int y = 0; y < region.height; ++y) {
            bool any = false;
            std::vector<std::uint8_t> expected(region.width);
            for (int x = 0; x < region.width; ++x) {
              const int d = a.at<cv::Vec3b>(region.y + y, region.x + x)[2] - b.at<cv::Vec3b>(region.y + y, region.x + x)[2];
              expected[x] = d > thr ? 255 : 0;
              any |= expected[x] != 0;
            }
            const bool always = y % stride == 0;
            bool near_active = false;
            for (int c = (y / stride) * stride - stride; c <= y + stride; c += stride) {
              if (c >= 0 && c < region.height && std::abs(c - y) < stride && rows[c]) near_active = true;
            }
            if (always || near_active) {
              // Computed rows: exact, and flagged iff they hold a white pixel.
              EXPECT_EQ(rows[y] != 0, any) << region << " row " << y;
              if (rows[y]) {
                for (int x = 0; x < region.width; ++x) {
                  ASSERT_EQ(bin.at<std::uint8_t>(y, x), expected[x]) << region << " thr " << thr << " at " << x << "," << y;
                }
              }
            } else {
              // Skipped row between two black pass-1 rows: whatever is white there belongs to a
              // blob shorter than the stride.
              EXPECT_EQ(rows[y], 0);
            }
          }
        }
      }
    }
  }
}

std::vector<std::vector<cv::Point>> sorted(std::vector<std::vector<cv::Point>> c) {
  auto key = [](const std::vector<cv::Point>& v) { return std::make_tuple(v.size(), v[0].y, v[0].x); };
  std::sort(c.begin(), c.end(), [&](const auto& p, const auto& q) { return key(p) < key(q); });
  return c;
}

TEST(RedDifferenceMask, SafeRowStrideFollowsTheHardLimits) {
  BlobRankingOptions r;
  MergedBlobSplit split;
  EXPECT_EQ(safe_row_stride(r, split), 3);  // defaults: min_area 10, min_aspect 0.35
  r.min_area_px = 2;
  EXPECT_EQ(safe_row_stride(r, split), 2);
  r.min_area_px = 100;
  EXPECT_EQ(safe_row_stride(r, split), 4);
  r.min_aspect = 0;  // unbounded width: every row needed
  EXPECT_EQ(safe_row_stride(r, split), 1);
}

TEST(BlobContours, BandSearchEqualsWholeImageFindContours) {
  std::mt19937_64 rng(7);
  std::uniform_int_distribution<int> ux(0, 600), uy(0, 450), ur(1, 25);
  for (int trial = 0; trial < 20; ++trial) {
    cv::Mat bin(480, 640, CV_8UC1, cv::Scalar(0));
    const int blobs = 1 + trial % 9;
    for (int i = 0; i < blobs; ++i) cv::circle(bin, {ux(rng), uy(rng)}, ur(rng), cv::Scalar(255), cv::FILLED);
    if (trial % 3 == 0) cv::rectangle(bin, cv::Rect(0, 0, 640, 2), cv::Scalar(255), cv::FILLED);  // touches border
    std::vector<std::vector<cv::Point>> ref;
    cv::findContours(bin, ref, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_NONE, cv::Point(11, 13));
    BlobContours out;
    find_blob_contours(bin, {}, cv::Point(11, 13), 1000, out);
    EXPECT_FALSE(out.truncated);
    EXPECT_EQ(sorted(out.contours), sorted(ref)) << "trial " << trial;
  }
}

TEST(BlobContours, TruncatesAtMaxContours) {
  cv::Mat bin(100, 100, CV_8UC1, cv::Scalar(0));
  for (int i = 0; i < 10; ++i) bin.at<std::uint8_t>(5 + 9 * i, 50) = 255;
  BlobContours out;
  find_blob_contours(bin, {}, {}, 4, out);
  EXPECT_EQ(out.contours.size(), 4u);
  EXPECT_TRUE(out.truncated);
  // Rows flagged inactive are skipped even if they hold white pixels.
  std::vector<std::uint8_t> rows(100, 0);
  rows[5] = 1;
  find_blob_contours(bin, rows, {}, 100, out);
  EXPECT_EQ(out.contours.size(), 1u);
}

TEST(BlobShape, DiscAndBarFeatures) {
  cv::Mat bin(200, 200, CV_8UC1, cv::Scalar(0));
  cv::circle(bin, {60, 60}, 20, cv::Scalar(255), cv::FILLED);
  cv::rectangle(bin, cv::Rect(120, 150, 60, 6), cv::Scalar(255), cv::FILLED);
  std::vector<std::vector<cv::Point>> c;
  cv::findContours(bin, c, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_NONE);
  ASSERT_EQ(c.size(), 2u);
  const BlobShape s0 = measure_blob_shape(c[0]), s1 = measure_blob_shape(c[1]);
  const BlobShape& disc = s0.bounding_rect.width == 41 ? s0 : s1;
  const BlobShape& bar = s0.bounding_rect.width == 41 ? s1 : s0;
  EXPECT_EQ(disc.bounding_rect, cv::Rect(40, 40, 41, 41));
  EXPECT_NEAR(disc.aspect, 1.0, 1e-12);
  EXPECT_NEAR(disc.area, M_PI * 20 * 20, 60);  // polygon through boundary pixel centres
  EXPECT_NEAR(disc.extent, M_PI * 19.5 * 19.5 / (41.0 * 41.0), 0.02);  // polygon area / pixel box
  EXPECT_GT(disc.circularity, 0.85);
  EXPECT_NEAR(bar.aspect, 6.0 / 60.0, 1e-12);
  EXPECT_LT(bar.circularity, 0.4);
  EXPECT_NEAR(bar.extent, (59.0 * 5.0) / (60.0 * 6.0), 1e-9);
  ShapeFilter2018Options f;
  EXPECT_FALSE(passes_shape_filter_2018(disc, f));  // area 1250 > 800
  EXPECT_FALSE(passes_shape_filter_2018(bar, f));   // aspect 0.1
  f.max_area_px = 2000;
  EXPECT_TRUE(passes_shape_filter_2018(disc, f));
  EXPECT_EQ(measure_blob_shape({}).area, 0.0);
}

TEST(RankRange, TrapezoidValues) {
  const RankRange r{10, 20, 30, 50};
  EXPECT_EQ(r.rank(5), 0.0);
  EXPECT_EQ(r.rank(10), 0.0);
  EXPECT_DOUBLE_EQ(r.rank(15), 0.5);
  EXPECT_EQ(r.rank(20), 1.0);
  EXPECT_EQ(r.rank(25), 1.0);
  EXPECT_DOUBLE_EQ(r.rank(45), 0.25);
  EXPECT_EQ(r.rank(50), 0.0);
  EXPECT_EQ(r.rank(std::nan("")), 0.0);
  EXPECT_TRUE(r.valid());
  EXPECT_FALSE((RankRange{10, 5, 30, 50}.valid()));
  BlobRankingOptions o;
  EXPECT_EQ(validate(o), "");
  o.min_rank = 8;
  EXPECT_NE(validate(o), "");
}

TEST(BgrToHsv, MatchesOpenCv) {
  std::mt19937_64 rng(3);
  std::uniform_int_distribution<int> u(0, 255);
  for (int i = 0; i < 2000; ++i) {
    const cv::Vec3b bgr(u(rng), u(rng), u(rng));
    cv::Mat px(1, 1, CV_8UC3, cv::Scalar(bgr[0], bgr[1], bgr[2])), hsv;
    cv::cvtColor(px, hsv, cv::COLOR_BGR2HSV);
    const cv::Vec3b ref = hsv.at<cv::Vec3b>(0, 0);
    const Eigen::Vector3d ours = bgr_to_hsv(bgr);
    double dh = std::abs(ours[0] - ref[0]);
    dh = std::min(dh, 180 - dh);
    EXPECT_LE(dh, 1.0) << bgr;
    EXPECT_LE(std::abs(ours[1] - ref[1]), 1.0) << bgr;
    EXPECT_LE(std::abs(ours[2] - ref[2]), 0.0) << bgr;
  }
}

TEST(RankBlobs, RanksBallFirstAndReportsAllSevenProperties) {
  using testing::draw_disc;
  cv::Mat prev = testing::noisy_background(200, 200, 1, 0.0);
  cv::Mat cur = prev.clone();
  draw_disc(cur, {50.2, 60.7}, 6.0, testing::kBallBgr);
  draw_disc(cur, {150.0, 150.0}, 6.0, cv::Scalar(60, 60, 90));  // dull, weak difference
  cv::Mat bin;
  std::vector<std::uint8_t> rows;
  const cv::Rect region(0, 0, 200, 200);
  red_difference_mask(cur, prev, region, 30, bin, rows);
  BlobContours c;
  find_blob_contours(bin, rows, {}, 100, c);
  ASSERT_EQ(c.contours.size(), 2u);
  BlobSelection sel;
  BlobRankingOptions o;
  rank_blobs(c.contours, cur, prev, bin, region, Eigen::Vector2d(52.0, 60.0), o, sel);
  ASSERT_TRUE(sel.found);
  const BlobCandidate& best = sel.candidates[sel.best];
  EXPECT_LT((best.center - Eigen::Vector2d(50.2, 60.7)).norm(), 0.5);
  EXPECT_NEAR(best.distance, (best.center - Eigen::Vector2d(52.0, 60.0)).norm(), 1e-12);
  EXPECT_GT(best.median_difference, 200);
  EXPECT_NEAR(best.median_hue, bgr_to_hsv(cv::Vec3b(25, 125, 245))[0], 1.0);
  for (double r : best.ranks) EXPECT_GT(r, 0.9);
  // The dull blob: red rose by 75 only at its centre, colour far from orange.
  const BlobCandidate& other = sel.candidates[1 - sel.best];
  EXPECT_LT(other.rank, o.min_rank);
  // Raising the minimal rank above the best rank gives "not found" (line 23).
  o.min_rank = best.rank + 1e-9;
  rank_blobs(c.contours, cur, prev, bin, region, Eigen::Vector2d(52.0, 60.0), o, sel);
  EXPECT_FALSE(sel.found);
}

}  // namespace
}  // namespace topspin::vision
