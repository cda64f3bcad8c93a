// Ball detectors (updated pipeline of dissertation section 3.1 and the 2018 pipeline of Appendix
// A section 2.1) on synthetic frames: detection accuracy, warm-up, distractor rejection, ROI
// tracking and fall-back, bad input, thread independence, frame ownership.
#include <gtest/gtest.h>

#include <memory>
#include <thread>
#include <vector>

#include "synthetic_frames.h"
#include "topspin/vision/detector_2018.h"
#include "topspin/vision/detector_red_difference.h"

namespace topspin::vision {
namespace {

using testing::draw_box;
using testing::draw_disc;
using testing::kBallBgr;
using testing::noisy_background;

constexpr int kW = 640, kH = 480;
constexpr double kDt = 1.0 / 150;

// A ball flying right and down at (6, 3) px per frame from (100, 120), radius 6 px.
Eigen::Vector2d ball_at(int frame) { return {100.0 + 6.3 * frame, 120.0 + 3.1 * frame + 0.05 * frame * frame}; }

UpdatedDetectorOptions with_common(const DetectorCommonOptions& common) {
  UpdatedDetectorOptions o;
  o.common = common;
  return o;
}

cv::Mat frame_with_ball(int frame, std::uint64_t seed_base = 1) {
  cv::Mat img = noisy_background(kW, kH, seed_base * 1000 + frame);
  draw_disc(img, ball_at(frame), 6.0, kBallBgr);
  return img;
}

TEST(UpdatedDetector, WarmsUpThenFindsMovingBallWithSubPixelAccuracy) {
  RedDifferenceBallDetector det("cam0");
  double max_err = 0;
  for (int n = 0; n < 30; ++n) {
    const DetectionResult r = det.detect(frame_with_ball(n), n * kDt);
    EXPECT_EQ(r.frame_index, n);
    if (n < 7) {
      EXPECT_EQ(r.status, DetectionStatus::kWarmingUp) << n;
      continue;
    }
    ASSERT_EQ(r.status, DetectionStatus::kFound) << "frame " << n;
    ASSERT_TRUE(r.ball);
    max_err = std::max(max_err, (r.ball->pixel - ball_at(n)).norm());
    // cv::circle's anti-aliased edge reaches about 0.5-1 px beyond the nominal radius.
    EXPECT_NEAR(r.ball->radius_px, 6.5, 0.8);
    EXPECT_GT(r.ball->score, det.options().ranking.min_rank);
  }
  EXPECT_LT(max_err, 0.6);
}

TEST(UpdatedDetector, StaticBallGivesNoDetection) {
  RedDifferenceBallDetector det("cam0");
  for (int n = 0; n < 12; ++n) {
    cv::Mat img = noisy_background(kW, kH, 50 + n);
    draw_disc(img, {300.4, 200.7}, 6.0, kBallBgr);
    const auto r = det.detect(img, n * kDt);
    if (n >= 7) {
      EXPECT_EQ(r.status, DetectionStatus::kNotFound) << n;
    }
  }
}

TEST(UpdatedDetector, RejectsLargeRedRacketAndThinOrangeBarButKeepsBall) {
  RedDifferenceBallDetector det("cam0");
  for (int n = 0; n < 14; ++n) {
    cv::Mat img = noisy_background(kW, kH, 70 + n);
    // Moving red racket blade (60 x 55 px): too large.
    draw_box(img, cv::Rect(400 + 8 * n, 300, 60, 55), testing::kRacketRedBgr);
    // Moving thin orange bar (robot edge, 40 x 4 px): wrong aspect ratio.
    draw_box(img, cv::Rect(50 + 5 * n, 400, 40, 4), kBallBgr);
    if (n >= 10) draw_disc(img, {220.0 + 5 * n, 80.0}, 6.0, kBallBgr);
    const auto r = det.detect(img, n * kDt);
    if (n < 7) continue;
    if (n < 10) {
      EXPECT_EQ(r.status, DetectionStatus::kNotFound) << "distractors only, frame " << n;
      EXPECT_GE(r.candidates, 2);
    } else {
      ASSERT_EQ(r.status, DetectionStatus::kFound) << n;
      EXPECT_LT((r.ball->pixel - Eigen::Vector2d(220.0 + 5 * n, 80.0)).norm(), 0.7);
    }
  }
}

TEST(UpdatedDetector, PrefersOrangeBallOverPaleSkinBlobOfSameSize) {
  RedDifferenceBallDetector det("cam0");
  for (int n = 0; n < 10; ++n) {
    cv::Mat img = noisy_background(kW, kH, 90 + n);
    draw_disc(img, {150.0 + 6 * n, 300.0}, 6.5, testing::kSkinBgr);  // knuckle-sized skin blob
    draw_disc(img, {450.0 - 6 * n, 100.0}, 6.0, kBallBgr);
    const auto r = det.detect(img, n * kDt);
    if (n < 7) continue;
    ASSERT_EQ(r.status, DetectionStatus::kFound);
    EXPECT_LT((r.ball->pixel - Eigen::Vector2d(450.0 - 6 * n, 100.0)).norm(), 0.7);
    // The skin blob was examined and ranked lower (its colour is not saturated orange).
    const auto& sel = det.last_selection();
    ASSERT_GE(sel.candidates.size(), 1u);
  }
}

TEST(UpdatedDetector, TracksInRoiAndMatchesFullFrameSearch) {
  DetectorCommonOptions no_roi;
  no_roi.use_roi = false;
  RedDifferenceBallDetector with_roi("cam0");
  RedDifferenceBallDetector full("cam0", with_common(no_roi));
  int roi_frames = 0;
  for (int n = 0; n < 30; ++n) {
    const cv::Mat img = frame_with_ball(n, 3);
    const auto a = with_roi.detect(img, n * kDt);
    const auto b = full.detect(img, n * kDt);
    if (n < 7) continue;
    ASSERT_EQ(a.status, DetectionStatus::kFound);
    ASSERT_EQ(b.status, DetectionStatus::kFound);
    EXPECT_FALSE(b.used_roi);
    EXPECT_TRUE(b.searched_full_frame);
    if (a.used_roi) {
      ++roi_frames;
      EXPECT_EQ(a.search_region.size(), cv::Size(160, 160));
      EXPECT_FALSE(a.searched_full_frame);
      EXPECT_TRUE(a.search_region.contains(cv::Point(static_cast<int>(ball_at(n).x()),
                                                     static_cast<int>(ball_at(n).y()))));
    }
    // Same blob, same enclosing circle.
    EXPECT_NEAR((a.ball->pixel - b.ball->pixel).norm(), 0.0, 1e-9) << n;
  }
  // The first detection needs the whole image, the second has only one earlier point (constant
  // position prediction), from then on the ROI is used.
  EXPECT_GE(roi_frames, 21);
}

TEST(UpdatedDetector, FallsBackToWholeImageWhenBallLeavesRoi) {
  RedDifferenceBallDetector det("cam0");
  for (int n = 0; n < 12; ++n) det.detect(frame_with_ball(n, 4), n * kDt);
  // The ball reappears far away from the prediction.
  for (int n = 12; n < 20; ++n) {
    cv::Mat img = noisy_background(kW, kH, 4000 + n);
    draw_disc(img, {560.0, 420.0 - 4 * n}, 6.0, kBallBgr);
    const auto r = det.detect(img, n * kDt);
    if (n == 12) {
      EXPECT_TRUE(r.used_roi);
      EXPECT_TRUE(r.searched_full_frame);  // retry after the ROI miss
      ASSERT_EQ(r.status, DetectionStatus::kFound);
      EXPECT_LT((r.ball->pixel - Eigen::Vector2d(560.0, 420.0 - 4 * n)).norm(), 0.7);
    }
  }
}

TEST(UpdatedDetector, WithoutRetryDropsTrackAfterMaxMissedFrames) {
  DetectorCommonOptions common;
  common.retry_full_frame_on_roi_miss = false;
  common.roi.max_missed_frames = 2;
  RedDifferenceBallDetector det("cam0", with_common(common));
  for (int n = 0; n < 12; ++n) det.detect(frame_with_ball(n, 5), n * kDt);
  std::vector<DetectionResult> after;
  for (int n = 12; n < 18; ++n) {
    cv::Mat img = noisy_background(kW, kH, 5000 + n);
    draw_disc(img, {560.0, 420.0 - 4 * n}, 6.0, kBallBgr);
    after.push_back(det.detect(img, n * kDt));
  }
  // Frames 12..14: ROI only (miss, miss, miss -> track dropped after the third), then full image.
  EXPECT_EQ(after[0].status, DetectionStatus::kNotFound);
  EXPECT_TRUE(after[0].used_roi);
  EXPECT_FALSE(after[0].searched_full_frame);
  EXPECT_EQ(after[1].status, DetectionStatus::kNotFound);
  EXPECT_EQ(after[2].status, DetectionStatus::kNotFound);
  EXPECT_EQ(after[3].status, DetectionStatus::kFound);
  EXPECT_FALSE(after[3].used_roi);
  EXPECT_TRUE(after[3].searched_full_frame);
}

TEST(UpdatedDetector, BadFramesGiveStatusNamingCameraAndFrameAndAreSkipped) {
  DetectorCommonOptions common;
  common.expected_width = kW;
  common.expected_height = kH;
  RedDifferenceBallDetector det("cam7", with_common(common));
  int good = 0;
  auto feed_good = [&](double t) { return det.detect(frame_with_ball(good++, 6), t); };
  feed_good(0.0);
  // Empty frame.
  auto r = det.detect(cv::Mat(), 0.01);
  EXPECT_EQ(r.status, DetectionStatus::kBadFrame);
  EXPECT_NE(r.message.find("cam7 frame 1"), std::string::npos) << r.message;
  EXPECT_NE(r.message.find("empty"), std::string::npos);
  EXPECT_EQ(r.message, "cam7 frame 1: " + r.problem);  // the problem alone, for a node's own naming
  // Grey frame.
  r = det.detect(cv::Mat(kH, kW, CV_8UC1, cv::Scalar(0)), 0.02);
  EXPECT_EQ(r.status, DetectionStatus::kBadFrame);
  EXPECT_NE(r.message.find("CV_8UC1"), std::string::npos) << r.message;
  // 16-bit colour frame.
  r = det.detect(cv::Mat(kH, kW, CV_16UC3, cv::Scalar(0)), 0.02);
  EXPECT_EQ(r.status, DetectionStatus::kBadFrame);
  // Wrong size against the calibration.
  r = det.detect(cv::Mat(kH / 2, kW, CV_8UC3, cv::Scalar(0)), 0.03);
  EXPECT_EQ(r.status, DetectionStatus::kBadFrame);
  EXPECT_NE(r.message.find("calibration"), std::string::npos) << r.message;
  EXPECT_NE(r.message.find("cam7 frame 4"), std::string::npos) << r.message;
  // Non-finite and non-increasing time stamps.
  r = det.detect(frame_with_ball(1, 6), std::nan(""));
  EXPECT_EQ(r.status, DetectionStatus::kBadFrame);
  r = det.detect(frame_with_ball(1, 6), 0.0);
  EXPECT_EQ(r.status, DetectionStatus::kBadFrame);
  EXPECT_NE(r.message.find("does not increase"), std::string::npos) << r.message;
  // The bad frames were not added to the history: 7 more good frames complete the warm-up.
  for (int i = 1; i < 7; ++i) EXPECT_EQ(feed_good(i * kDt).status, DetectionStatus::kWarmingUp);
  EXPECT_EQ(feed_good(7 * kDt).status, DetectionStatus::kFound);
}

TEST(UpdatedDetector, SizeChangeWithoutCalibrationIsRejected) {
  RedDifferenceBallDetector det("cam1");
  det.detect(frame_with_ball(0), 0.0);
  const auto r = det.detect(noisy_background(320, 240, 1), kDt);
  EXPECT_EQ(r.status, DetectionStatus::kBadFrame);
  EXPECT_NE(r.message.find("differs from the previous"), std::string::npos) << r.message;
  // After reset() the new size is accepted.
  det.reset();
  EXPECT_EQ(det.detect(noisy_background(320, 240, 1), 2 * kDt).status, DetectionStatus::kWarmingUp);
}

TEST(UpdatedDetector, InvalidOptionsThrow) {
  UpdatedDetectorOptions o;
  o.ranking.area = RankRange{10, 5, 100, 200};
  EXPECT_THROW(RedDifferenceBallDetector("c", o), std::invalid_argument);
  UpdatedDetectorOptions g;
  g.common.frame_gap = 0;
  EXPECT_THROW(RedDifferenceBallDetector("c", g), std::invalid_argument);
  UpdatedDetectorOptions t;
  t.red_difference_threshold = 300;
  EXPECT_THROW(RedDifferenceBallDetector("c", t), std::invalid_argument);
}

TEST(UpdatedDetector, SharedBufferNeedsCopyFrames) {
  // A caller that renders every frame into the same buffer: without copy_frames the history
  // aliases that buffer, frame n-7 equals frame n and nothing moves.
  cv::Mat buffer(kH, kW, CV_8UC3);
  DetectorCommonOptions copy;
  copy.copy_frames = true;
  RedDifferenceBallDetector aliasing("cam0");
  RedDifferenceBallDetector copying("cam0", with_common(copy));
  for (int n = 0; n < 10; ++n) {
    frame_with_ball(n, 8).copyTo(buffer);
    const auto a = aliasing.detect(buffer, n * kDt);
    const auto b = copying.detect(buffer, n * kDt);
    if (n < 7) continue;
    EXPECT_EQ(a.status, DetectionStatus::kNotFound);
    EXPECT_EQ(b.status, DetectionStatus::kFound);
  }
}

TEST(Detectors, IndependentInstancesGiveIdenticalResultsOnParallelThreads) {
  std::vector<cv::Mat> frames;
  for (int n = 0; n < 25; ++n) frames.push_back(frame_with_ball(n, 9));
  auto run = [&](BallDetector& d, std::vector<DetectionResult>& out) {
    for (int n = 0; n < 25; ++n) out.push_back(d.detect(frames[n], n * kDt));
  };
  std::vector<std::unique_ptr<BallDetector>> seq, par;
  for (int i = 0; i < 4; ++i) {
    seq.push_back(std::make_unique<RedDifferenceBallDetector>("cam" + std::to_string(i)));
    par.push_back(std::make_unique<RedDifferenceBallDetector>("cam" + std::to_string(i)));
  }
  seq.push_back(std::make_unique<BallDetector2018>("cam4"));
  par.push_back(std::make_unique<BallDetector2018>("cam4"));
  std::vector<std::vector<DetectionResult>> rs(seq.size()), rp(par.size());
  for (std::size_t i = 0; i < seq.size(); ++i) run(*seq[i], rs[i]);
  std::vector<std::thread> threads;
  for (std::size_t i = 0; i < par.size(); ++i) threads.emplace_back([&, i] { run(*par[i], rp[i]); });
  for (auto& t : threads) t.join();
  for (std::size_t i = 0; i < seq.size(); ++i) {
    for (int n = 0; n < 25; ++n) {
      ASSERT_EQ(rs[i][n].status, rp[i][n].status);
      if (rs[i][n].ball) {
        EXPECT_EQ(rs[i][n].ball->pixel, rp[i][n].ball->pixel);
      }
    }
    EXPECT_EQ(rs[i].back().status, DetectionStatus::kFound);
  }
}

TEST(Detector2018, FindsMovingBallAtCentroid) {
  BallDetector2018 det("cam0");
  double max_err = 0;
  for (int n = 0; n < 30; ++n) {
    const auto r = det.detect(frame_with_ball(n, 10), n * kDt);
    if (n < 7) {
      EXPECT_EQ(r.status, DetectionStatus::kWarmingUp);
      continue;
    }
    ASSERT_EQ(r.status, DetectionStatus::kFound) << n;
    max_err = std::max(max_err, (r.ball->pixel - ball_at(n)).norm());
    EXPECT_NEAR(r.ball->area_px, M_PI * 36, 25);
  }
  EXPECT_LT(max_err, 0.6);
}

TEST(Detector2018, ShapeFilterOfEq2AndLargestArea) {
  Detector2018Options o;
  o.common.use_roi = false;  // every blob in view
  BallDetector2018 det("cam0", o);
  for (int n = 0; n < 10; ++n) {
    cv::Mat img = noisy_background(kW, kH, 110 + n);
    draw_disc(img, {100.0 + 5 * n, 100.0}, 18.0, kBallBgr);  // area 1018 px^2 > 800
    draw_box(img, cv::Rect(100 + 5 * n, 300, 24, 8), kBallBgr);  // aspect 1/3 < 1/1.4
    draw_disc(img, {400.0 + 5 * n, 200.0}, 5.0, kBallBgr);   // small ball
    draw_disc(img, {400.0 + 5 * n, 350.0}, 7.0, kBallBgr);   // larger ball: selected
    const auto r = det.detect(img, n * kDt);
    if (n < 7) continue;
    ASSERT_EQ(r.status, DetectionStatus::kFound);
    EXPECT_LT((r.ball->pixel - Eigen::Vector2d(400.0 + 5 * n, 350.0)).norm(), 0.6);
    EXPECT_EQ(r.candidates, 4);
  }
}

TEST(Detector2018, ColourThresholdRejectsMovingBlueBlob) {
  BallDetector2018 det("cam0");
  for (int n = 0; n < 10; ++n) {
    cv::Mat img = noisy_background(kW, kH, 130 + n, 2.0, cv::Scalar(20, 20, 20));
    draw_disc(img, {100.0 + 5 * n, 100.0}, 6.0, cv::Scalar(230, 200, 60));  // bright blue ball
    const auto r = det.detect(img, n * kDt);
    if (n >= 7) {
      EXPECT_EQ(r.status, DetectionStatus::kNotFound);
    }
  }
}

TEST(Detector2018, RoiAndFullFrameAgree) {
  DetectorCommonOptions no_roi;
  no_roi.use_roi = false;
  Detector2018Options o;
  o.common = no_roi;
  BallDetector2018 a("cam0"), b("cam0", o);
  int roi_used = 0;
  for (int n = 0; n < 25; ++n) {
    const cv::Mat img = frame_with_ball(n, 11);
    const auto ra = a.detect(img, n * kDt);
    const auto rb = b.detect(img, n * kDt);
    if (n < 7) continue;
    ASSERT_EQ(ra.status, DetectionStatus::kFound);
    ASSERT_EQ(rb.status, DetectionStatus::kFound);
    roi_used += ra.used_roi;
    EXPECT_NEAR((ra.ball->pixel - rb.ball->pixel).norm(), 0.0, 1e-9);
  }
  EXPECT_GE(roi_used, 16);
}

}  // namespace
}  // namespace topspin::vision
