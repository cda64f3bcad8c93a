// Calibration boards: the spec parser (every field's error names the field), the geometry
// against OpenCV's own board, chessboard detection (unique labelling, blur rejection), and a
// two-camera ChArUco calibration on rendered views, some with the board partly hidden.
#include "topspin/vision/calibration_target.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <opencv2/aruco/charuco.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <cstdio>
#include <random>

#include "topspin/vision/calibration.h"

namespace topspin::vision {
namespace {

using ::testing::HasSubstr;

std::string spec_error(const std::string& text) {
  try {
    parse_board_spec(text);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(BoardSpec, ParsesTheThreeBoardsAndWritesThemBack) {
  const BoardSpec c = parse_board_spec("circles:4x11:0.06");
  EXPECT_EQ(c.type, BoardType::circles);
  EXPECT_EQ(c.circles.cols, 4);
  EXPECT_EQ(c.circles.rows, 11);
  EXPECT_DOUBLE_EQ(c.circles.spacing_m, 0.06);
  EXPECT_EQ(c.point_count(), 44);
  EXPECT_EQ(c.to_spec_string(), "circles:4x11:0.06");

  const BoardSpec k = parse_board_spec("chessboard:9x6:0.025");
  EXPECT_EQ(k.type, BoardType::chessboard);
  EXPECT_EQ(k.point_count(), 54);
  EXPECT_FALSE(k.partial_views());
  EXPECT_EQ(k.to_spec_string(), "chessboard:9x6:0.025");
  const auto kp = k.object_points();
  EXPECT_TRUE(kp[10].isApprox(Eigen::Vector3d(0.025, 0.025, 0)));  // row 1, column 1

  const BoardSpec a = parse_board_spec("charuco:8x6:0.04:0.03:DICT_4X4_50");
  EXPECT_EQ(a.type, BoardType::charuco);
  EXPECT_TRUE(a.partial_views());
  EXPECT_EQ(a.point_count(), 35);  // inner corners 7 x 5
  EXPECT_EQ(a.to_spec_string(), "charuco:8x6:0.04:0.03:DICT_4X4_50");
  EXPECT_EQ(parse_board_spec(a.to_spec_string()).to_spec_string(), a.to_spec_string());
}

TEST(BoardSpec, ErrorsNameTheBadField) {
  EXPECT_THAT(spec_error("checkers:9x6:0.025"), HasSubstr("field 1 (type)"));
  EXPECT_THAT(spec_error(""), HasSubstr("field 1 (type)"));
  EXPECT_THAT(spec_error("chessboard:9y6:0.025"), HasSubstr("field 2 (COLSxROWS)"));
  EXPECT_THAT(spec_error("chessboard:9x:0.025"), HasSubstr("field 2 (COLSxROWS)"));
  EXPECT_THAT(spec_error("chessboard:2x5:0.025"), HasSubstr("field 2 (COLSxROWS)"));
  EXPECT_THAT(spec_error("chessboard:8x6:0.025"), HasSubstr("half turn"));
  EXPECT_THAT(spec_error("chessboard:9x6:abc"), HasSubstr("field 3 (SQUARE_M)"));
  EXPECT_THAT(spec_error("chessboard:9x6:-0.02"), HasSubstr("field 3 (SQUARE_M)"));
  EXPECT_THAT(spec_error("chessboard:9x6:nan"), HasSubstr("field 3 (SQUARE_M)"));
  EXPECT_THAT(spec_error("chessboard:9x6"), HasSubstr("expected 3 fields chessboard:COLSxROWS:SQUARE_M, got 2"));
  EXPECT_THAT(spec_error("circles:4x11:0"), HasSubstr("field 3 (SPACING_M)"));
  EXPECT_THAT(spec_error("charuco:8x6:0.04:0.05:DICT_4X4_50"), HasSubstr("field 4 (MARKER_M)"));
  EXPECT_THAT(spec_error("charuco:8x6:0.04:0.03:DICT_9X9_50"), HasSubstr("field 5 (DICTIONARY)"));
  EXPECT_THAT(spec_error("charuco:12x12:0.04:0.03:DICT_4X4_50"), HasSubstr("needs 72 markers, DICT_4X4_50 has 50"));
  EXPECT_THAT(spec_error("charuco:8x6:0.04:0.03"), HasSubstr("expected 5 fields"));
}

TEST(BoardSpec, ChArUcoCornersMatchOpenCvsBoard) {
  const BoardSpec s = parse_board_spec("charuco:8x6:0.04:0.03:DICT_4X4_50");
  const auto board = cv::aruco::CharucoBoard::create(8, 6, 0.04f, 0.03f,
                                                     cv::aruco::getPredefinedDictionary(cv::aruco::DICT_4X4_50));
  const auto pts = s.object_points();
  ASSERT_EQ(pts.size(), board->chessboardCorners.size());
  for (std::size_t i = 0; i < pts.size(); ++i) {
    EXPECT_NEAR(pts[i].x(), board->chessboardCorners[i].x, 1e-6);
    EXPECT_NEAR(pts[i].y(), board->chessboardCorners[i].y, 1e-6);
  }
  // Neighbours: 7x5 corners: 6*5 + 7*4 along rows and columns, 2 * 6*4 diagonals.
  EXPECT_EQ(s.neighbours().size(), 30u + 28u + 48u);
}

// A 9x6 chessboard (10 x 7 squares) drawn flat, 40 px squares, white margin.
cv::Mat chessboard_image() {
  cv::Mat img(7 * 40 + 80, 10 * 40 + 80, CV_8U, cv::Scalar(255));
  for (int r = 0; r < 7; ++r) {
    for (int c = 0; c < 10; ++c) {
      if ((r + c) % 2 == 0) img(cv::Rect(40 + c * 40, 40 + r * 40, 40, 40)).setTo(0);
    }
  }
  cv::GaussianBlur(img, img, cv::Size(0, 0), 0.7);
  return img;
}

TEST(ChessboardDetection, LabelsTheBoardAlikeWhicheverWayItIsTurned) {
  const BoardSpec s = parse_board_spec("chessboard:9x6:0.025");
  const cv::Mat img = chessboard_image();
  const BoardDetection d = detect_board(img, s);
  ASSERT_TRUE(d.found) << d.reason;
  ASSERT_EQ(d.points.size(), 54u);
  // Corner 0 touches the dark outer square at the image's top left; x runs right.
  EXPECT_NEAR(d.points[0].x(), 79.5, 0.6);
  EXPECT_NEAR(d.points[0].y(), 79.5, 0.6);
  EXPECT_GT(d.points[1].x(), d.points[0].x() + 30);
  EXPECT_GT(d.edge_width_px, 0.0);
  for (const int code : {cv::ROTATE_180, cv::ROTATE_90_CLOCKWISE, cv::ROTATE_90_COUNTERCLOCKWISE}) {
    cv::Mat turned;
    cv::rotate(img, turned, code);
    const BoardDetection t = detect_board(turned, s);
    ASSERT_TRUE(t.found) << t.reason;
    // The same physical corner comes first: map it back into the upright image.
    const Eigen::Vector2d p = t.points[0];
    Eigen::Vector2d back;
    if (code == cv::ROTATE_180) back = {img.cols - 1 - p.x(), img.rows - 1 - p.y()};
    if (code == cv::ROTATE_90_CLOCKWISE) back = {p.y(), img.rows - 1 - p.x()};
    if (code == cv::ROTATE_90_COUNTERCLOCKWISE) back = {img.cols - 1 - p.y(), p.x()};
    EXPECT_NEAR((back - d.points[0]).norm(), 0.0, 0.6) << code;
  }
  // A mirror image is labelled right-handed again, from the dark corner.
  cv::Mat mirrored;
  cv::flip(img, mirrored, 1);
  const BoardDetection m = detect_board(mirrored, s);
  ASSERT_TRUE(m.found);
  const Eigen::Vector2d ex = m.points[8] - m.points[0], ey = m.points[45] - m.points[0];
  EXPECT_GT(ex.x() * ey.y() - ex.y() * ey.x(), 0.0);
}

TEST(ChessboardDetection, RejectsBlurAndReportsWhy) {
  const BoardSpec s = parse_board_spec("chessboard:9x6:0.025");
  cv::Mat blurred;
  cv::GaussianBlur(chessboard_image(), blurred, cv::Size(0, 0), 4.0);
  BoardDetectOptions strict;
  strict.max_edge_width_px = 3.0;
  const BoardDetection b = detect_board(blurred, s, strict);
  EXPECT_FALSE(b.found);
  EXPECT_THAT(b.reason, HasSubstr("blurred: chessboard edges"));
  EXPECT_GT(b.edge_width_px, 3.0);
  const BoardDetection sharp = detect_board(chessboard_image(), s, strict);
  EXPECT_TRUE(sharp.found) << sharp.reason;

  const cv::Mat blank(480, 640, CV_8U, cv::Scalar(128));
  EXPECT_THAT(detect_board(blank, s).reason, HasSubstr("chessboard not found"));
  EXPECT_THAT(detect_board(blank, parse_board_spec("charuco:8x6:0.04:0.03:DICT_4X4_50")).reason,
              HasSubstr("no DICT_4X4_50 marker found"));
  EXPECT_THAT(detect_board(cv::Mat(), s).reason, HasSubstr("empty"));
}

// Two rendered cameras looking at a ChArUco board: OpenCV draws the board, every view warps it
// through the known pose, pinhole and distortion (2x2 supersampled), with blur and noise; some
// views hide part of the board behind a grey occluder in one camera.
struct RenderedCamera {
  std::string id;
  cv::Mat k, d;                      // true intrinsics
  Eigen::Isometry3d cam_from_left;   // pose
  std::vector<cv::Point2f> normalised;  // undistorted normalised coordinates of the 2x grid
};

constexpr int kW = 960, kH = 720, kSuper = 2, kSquarePx = 120, kMarginPx = 60;

RenderedCamera make_camera(const std::string& id, double fx, double fy, double cx, double cy, double k1, double k2,
                           const Eigen::Isometry3d& cam_from_left) {
  RenderedCamera c;
  c.id = id;
  c.k = (cv::Mat_<double>(3, 3) << fx, 0, cx, 0, fy, cy, 0, 0, 1);
  c.d = (cv::Mat_<double>(1, 5) << k1, k2, 0, 0, 0);
  c.cam_from_left = cam_from_left;
  std::vector<cv::Point2f> px;
  px.reserve(kW * kH * kSuper * kSuper);
  for (int v = 0; v < kH * kSuper; ++v) {
    for (int u = 0; u < kW * kSuper; ++u) {
      px.emplace_back((u + 0.5f) / kSuper - 0.5f, (v + 0.5f) / kSuper - 0.5f);
    }
  }
  cv::undistortPoints(px, c.normalised, c.k, c.d, cv::noArray(), cv::noArray(),
                      cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 30, 1e-12));
  return c;
}

cv::Mat render(const RenderedCamera& cam, const cv::Mat& texture, const BoardSpec& spec,
               const Eigen::Isometry3d& cam_from_board, std::mt19937_64& rng) {
  Eigen::Matrix3d h;
  h.col(0) = cam_from_board.linear().col(0);
  h.col(1) = cam_from_board.linear().col(1);
  h.col(2) = cam_from_board.translation();
  const Eigen::Matrix3d hinv = h.inverse();
  const double texel_per_m = kSquarePx / spec.square_m;
  cv::Mat map_x(kH * kSuper, kW * kSuper, CV_32F), map_y(kH * kSuper, kW * kSuper, CV_32F);
  for (int v = 0; v < kH * kSuper; ++v) {
    for (int u = 0; u < kW * kSuper; ++u) {
      const cv::Point2f& n = cam.normalised[static_cast<std::size_t>(v) * kW * kSuper + u];
      const Eigen::Vector3d b = hinv * Eigen::Vector3d(n.x, n.y, 1.0);
      const bool ok = b.z() > 0;
      map_x.at<float>(v, u) = ok ? static_cast<float>(kMarginPx + b.x() / b.z() * texel_per_m - 0.5) : -100.f;
      map_y.at<float>(v, u) = ok ? static_cast<float>(kMarginPx + b.y() / b.z() * texel_per_m - 0.5) : -100.f;
    }
  }
  cv::Mat fine, img;
  cv::remap(texture, fine, map_x, map_y, cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar(90));
  cv::resize(fine, img, cv::Size(kW, kH), 0, 0, cv::INTER_AREA);
  cv::GaussianBlur(img, img, cv::Size(0, 0), 0.6);
  cv::Mat noise(img.size(), CV_16S);
  cv::RNG cv_rng(rng());
  cv_rng.fill(noise, cv::RNG::NORMAL, 0, 2.0);
  cv::Mat img16;
  img.convertTo(img16, CV_16S);
  img16 += noise;
  img16.convertTo(img, CV_8U);
  return img;
}

// Grey occluder over the board's right part (board x >= 45 % of its width), in the image.
void occlude(cv::Mat& img, const RenderedCamera& cam, const BoardSpec& spec, const Eigen::Isometry3d& cam_from_board) {
  const double w = spec.cols * spec.square_m, hgt = spec.rows * spec.square_m;
  std::vector<cv::Point3f> corners = {{static_cast<float>(0.45 * w), -0.02f, 0},
                                      {static_cast<float>(w + 0.02), -0.02f, 0},
                                      {static_cast<float>(w + 0.02), static_cast<float>(hgt + 0.02), 0},
                                      {static_cast<float>(0.45 * w), static_cast<float>(hgt + 0.02), 0}};
  cv::Mat r, rvec;
  Eigen::Matrix3d re = cam_from_board.linear();
  r = (cv::Mat_<double>(3, 3) << re(0, 0), re(0, 1), re(0, 2), re(1, 0), re(1, 1), re(1, 2), re(2, 0), re(2, 1), re(2, 2));
  cv::Rodrigues(r, rvec);
  const Eigen::Vector3d t = cam_from_board.translation();
  const cv::Mat tvec = (cv::Mat_<double>(3, 1) << t.x(), t.y(), t.z());
  std::vector<cv::Point2f> px;
  cv::projectPoints(corners, rvec, tvec, cam.k, cam.d, px);
  std::vector<cv::Point> poly;
  for (const auto& p : px) poly.emplace_back(static_cast<int>(std::lround(p.x)), static_cast<int>(std::lround(p.y)));
  cv::fillConvexPoly(img, poly, cv::Scalar(140), cv::LINE_AA);
}

TEST(ChArUcoCalibration, RecoversKnownIntrinsicsAndCountsPartlyHiddenViews) {
  const BoardSpec spec = parse_board_spec("charuco:8x6:0.04:0.03:DICT_4X4_50");
  cv::Mat texture = draw_charuco_board(spec, kSquarePx, kMarginPx);
  cv::GaussianBlur(texture, texture, cv::Size(0, 0), 0.8);
  // Right camera 0.2 m to the right of the left one, turned 8 deg towards it.
  Eigen::Isometry3d right_from_left = Eigen::Isometry3d::Identity();
  right_from_left.linear() = Eigen::AngleAxisd(8 * M_PI / 180, Eigen::Vector3d::UnitY()).toRotationMatrix();
  right_from_left.translation() = right_from_left.linear() * Eigen::Vector3d(-0.2, 0, 0);
  const std::vector<RenderedCamera> cams = {
      make_camera("left", 820, 818, 483.5, 356.0, -0.18, 0.09, Eigen::Isometry3d::Identity()),
      make_camera("right", 805, 806, 474.0, 366.5, -0.12, 0.05, right_from_left)};

  std::mt19937_64 rng(20261224);
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  const double bw = spec.cols * spec.square_m, bh = spec.rows * spec.square_m;
  constexpr int kViews = 14;
  std::vector<CameraDetections> det(2);
  std::vector<int> hidden(2, 0);
  double sum_e2 = 0;
  Eigen::Vector2d mean_e = Eigen::Vector2d::Zero();
  int n_e = 0;
  for (int c = 0; c < 2; ++c) {
    det[c].camera_id = cams[c].id;
    det[c].width = kW;
    det[c].height = kH;
  }
  for (int v = 0; v < kViews; ++v) {
    // Board centre 0.6-0.8 m in front of the pair's midpoint, tilted up to 30 deg.
    const Eigen::Vector3d centre(0.1 + 0.06 * uni(rng), 0.05 * uni(rng), 0.7 + 0.1 * uni(rng));
    const Eigen::Matrix3d tilt = (Eigen::AngleAxisd(0.5 * uni(rng), Eigen::Vector3d::UnitX()) *
                                  Eigen::AngleAxisd(0.5 * uni(rng), Eigen::Vector3d::UnitY()) *
                                  Eigen::AngleAxisd(0.3 * uni(rng), Eigen::Vector3d::UnitZ()))
                                     .toRotationMatrix();
    Eigen::Isometry3d left_from_board = Eigen::Isometry3d::Identity();
    left_from_board.linear() = tilt;
    left_from_board.translation() = centre - tilt * Eigen::Vector3d(bw / 2, bh / 2, 0);
    const std::string name = "view" + std::to_string(10 + v);
    for (int c = 0; c < 2; ++c) {
      const Eigen::Isometry3d cam_from_board = cams[c].cam_from_left * left_from_board;
      cv::Mat img = render(cams[c], texture, spec, cam_from_board, rng);
      // Every third view hides part of the board from one camera (alternating).
      const bool hide = v % 3 == 1 && (v / 3) % 2 == c;
      if (hide) occlude(img, cams[c], spec, cam_from_board);
      const BoardDetection d = detect_board(img, spec);
      ASSERT_TRUE(d.found) << cams[c].id << " " << name << ": " << d.reason;
      if (hide) {
        EXPECT_LT(d.points.size(), 30u) << name;
        EXPECT_GE(d.points.size(), 10u) << name;
        ++hidden[c];
      }
      // Detection accuracy against the true projections of the corners found.
      const auto obj = spec.object_points();
      for (std::size_t i = 0; i < d.ids.size(); ++i) {
        const Eigen::Vector3d p = cam_from_board * obj[static_cast<std::size_t>(d.ids[i])];
        std::vector<cv::Point3f> in = {cv::Point3f(static_cast<float>(p.x()), static_cast<float>(p.y()),
                                                   static_cast<float>(p.z()))};
        std::vector<cv::Point2f> out;
        cv::projectPoints(in, cv::Mat::zeros(3, 1, CV_64F), cv::Mat::zeros(3, 1, CV_64F), cams[c].k, cams[c].d, out);
        sum_e2 += (Eigen::Vector2d(out[0].x, out[0].y) - d.points[i]).squaredNorm();
        mean_e += d.points[i] - Eigen::Vector2d(out[0].x, out[0].y);
        ++n_e;
      }
      det[c].views.push_back({name, d.points, d.ids});
    }
  }
  const double detection_rms = std::sqrt(sum_e2 / n_e);
  // OpenCV 4.6 alone is 0.5 px off in x and y (see detect_board); the re-refined corners are not.
  EXPECT_LT(std::abs(mean_e.x() / n_e), 0.05);
  EXPECT_LT(std::abs(mean_e.y() / n_e), 0.05);
  EXPECT_LT(detection_rms, 0.15) << "mean " << (mean_e / n_e).transpose();

  CalibrationOptions opt;
  opt.board = spec;
  opt.master_camera = "left";
  const CalibrationResult r = calibrate_rig(det, opt);
  ASSERT_TRUE(r.ok) << r.message;
  EXPECT_EQ(r.adjustment_views, kViews);
  for (int c = 0; c < 2; ++c) {
    const auto& rep = r.cameras[static_cast<std::size_t>(c)];
    EXPECT_EQ(rep.views_detected, kViews);  // the partly hidden views count
    EXPECT_EQ(rep.views_partial, hidden[c]);
    EXPECT_GE(rep.views_partial, 2);
    const auto& k = r.rig.cameras[static_cast<std::size_t>(c)].intrinsics;
    const auto& t = cams[static_cast<std::size_t>(c)];
    EXPECT_NEAR(k.fx / t.k.at<double>(0, 0), 1.0, 0.002) << t.id;
    EXPECT_NEAR(k.fy / t.k.at<double>(1, 1), 1.0, 0.002) << t.id;
    EXPECT_NEAR(k.cx, t.k.at<double>(0, 2), 1.5) << t.id;
    EXPECT_NEAR(k.cy, t.k.at<double>(1, 2), 1.5) << t.id;
    EXPECT_NEAR(k.k1(), t.d.at<double>(0), 0.02) << t.id;
  }
  std::printf("charuco: detection RMS %.3f px (mean %.3f, %.3f); BA RMS %.3f px; epipolar %.3f px\n", detection_rms,
              mean_e.x() / n_e, mean_e.y() / n_e, r.final_rms_px, r.final_epipolar_px);
  for (int c = 0; c < 2; ++c) {
    const auto& k = r.rig.cameras[static_cast<std::size_t>(c)].intrinsics;
    std::printf("  %s: fx %.2f fy %.2f cx %.2f cy %.2f k1 %.4f k2 %.4f, %d views, %d partial\n", cams[c].id.c_str(), k.fx,
                k.fy, k.cx, k.cy, k.k1(), k.k2(), r.cameras[c].views_detected, r.cameras[c].views_partial);
  }
  EXPECT_LT(r.final_rms_px, 0.1);
  EXPECT_LT(r.final_epipolar_px, 0.2);
  // Baseline and relative rotation of the pair.
  const Eigen::Isometry3d right_from_left_est =
      r.rig.cameras[1].table_from_camera.inverse() * r.rig.cameras[0].table_from_camera;
  EXPECT_NEAR((right_from_left_est.translation() - right_from_left.translation()).norm(), 0.0, 0.002);
  const Eigen::AngleAxisd dr(right_from_left_est.linear() * right_from_left.linear().transpose());
  EXPECT_LT(dr.angle() * 180 / M_PI, 0.1);
}

}  // namespace
}  // namespace topspin::vision
