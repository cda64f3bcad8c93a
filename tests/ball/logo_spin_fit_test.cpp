// Spin from a sequence of logo positions (Appendix B II-E): the fit recovers the spin of a ball
// seen from above at 380 fps, through the frames where the logo is hidden; it gives no estimate
// (zero confidence, a reason) for a logo never seen or one seen in every second frame only; a
// logo that turns about itself leaves the axis uncertain.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include <Eigen/Geometry>

#include "topspin/estimation/logo_spin_fit.h"

namespace topspin::estimation {
namespace {

constexpr double kFps = 380.0;

Eigen::Quaterniond turned(const Eigen::Quaterniond& q0, const Eigen::Vector3d& w, double t) {
  const double a = w.norm() * t;
  if (a < 1e-15) return q0;
  return Eigen::Quaterniond(Eigen::AngleAxisd(a, w.normalized())) * q0;
}

// The logo (ball frame +z) of a ball turning at w, seen from straight above (visible where it
// faces up), with Gaussian direction noise of `noise` rad.
std::vector<LogoPoint> pass(const Eigen::Vector3d& w, const Eigen::Quaterniond& q0, int frames, double noise,
                            unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0.0, noise);
  std::vector<LogoPoint> out;
  for (int k = 0; k < frames; ++k) {
    LogoPoint p;
    p.t = 1.0 + k / kFps;
    const Eigen::Vector3d d = turned(q0, w, p.t - 1.0) * Eigen::Vector3d::UnitZ();
    p.visible = d.z() > 0;
    if (p.visible) p.direction = (d + Eigen::Vector3d(n(rng), n(rng), n(rng))).normalized();
    out.push_back(p);
  }
  return out;
}

TEST(LogoSpinFit, RecoversTopBackAndSideSpinThroughHiddenFrames) {
  std::mt19937 rng(5);
  std::normal_distribution<double> n;
  const std::vector<Eigen::Vector3d> spins = {{0, -150, 0}, {10, 120, -20}, {5, -40, -190}, {0, -180, -40}};
  int fits = 0;
  double worst = 0;
  for (const auto& w : spins) {
    for (int trial = 0; trial < 10; ++trial) {
      const Eigen::Quaterniond q0 = Eigen::Quaterniond(n(rng), n(rng), n(rng), n(rng)).normalized();
      const auto pts = pass(w, q0, 25, 0.03, 100 + trial);
      const LogoSpinEstimate e = fit_logo_spin(pts);
      if (!e.has_estimate()) continue;
      ++fits;
      // An estimate that says it is sure must be right; a loose one may be off by its spread.
      const double sd = std::sqrt(e.covariance.trace());
      const double err = (e.spin - w).norm();
      EXPECT_LT(err, 8.0 + 3.0 * sd) << "w " << w.transpose() << " got " << e.spin.transpose() << " sd " << sd;
      if (sd < 10) worst = std::max(worst, err);
      EXPECT_GT(e.confidence, 0.0);
      EXPECT_LE(e.confidence, 1.0);
    }
  }
  EXPECT_GE(fits, 30) << "most passes show the logo often enough";
  EXPECT_LT(worst, 20.0);
}

TEST(LogoSpinFit, HiddenStretchesAreUnwrappedTheLongWayRound) {
  // 150 rad/s at 380 fps: 0.39 rad per frame; the logo is hidden for about 8 frames per turn.
  const Eigen::Vector3d w(0, -150, 0);
  const Eigen::Quaterniond q0(Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitY()));
  const auto pts = pass(w, q0, 40, 0.0, 1);
  int hidden = 0;
  for (const auto& p : pts) hidden += !p.visible;
  ASSERT_GT(hidden, 10) << "the pass must contain a hidden stretch for this test";
  const LogoSpinEstimate e = fit_logo_spin(pts);
  ASSERT_TRUE(e.has_estimate()) << e.reason;
  EXPECT_LT((e.spin - w).norm(), 1.0) << e.spin.transpose();
  EXPECT_GT(e.confidence, 0.5);
}

TEST(LogoSpinFit, NoEstimateWithoutALogoOrAboveTheNyquistLimit) {
  // Never visible: the logo on the bottom turning about the vertical.
  const Eigen::Quaterniond down(Eigen::AngleAxisd(std::numbers::pi, Eigen::Vector3d::UnitX()));
  const LogoSpinEstimate none = fit_logo_spin(pass(Eigen::Vector3d(0, 0, 100), down, 25, 0.0, 2));
  EXPECT_EQ(none.status, LogoSpinStatus::kTooFewVisible);
  EXPECT_EQ(none.confidence, 0.0);
  EXPECT_EQ(none.spin, Eigen::Vector3d::Zero());
  EXPECT_FALSE(none.reason.empty());
  // Half a turn per frame (190 rev/s at 380 fps): visible in every second frame only.
  const Eigen::Quaterniond side(Eigen::AngleAxisd(std::numbers::pi / 2, Eigen::Vector3d::UnitX()));
  const double nyquist = std::numbers::pi * kFps;
  const LogoSpinEstimate aliased = fit_logo_spin(pass(Eigen::Vector3d(0, 0.98 * nyquist, 0), side, 30, 0.0, 3));
  EXPECT_EQ(aliased.status, LogoSpinStatus::kAliased) << aliased.reason << " rate " << aliased.rate;
  EXPECT_EQ(aliased.confidence, 0.0);
  EXPECT_EQ(aliased.spin, Eigen::Vector3d::Zero());
}

TEST(LogoSpinFit, ALogoTurningAboutItselfLeavesTheAxisUncertain) {
  // Sidespin seen from above with the logo near the top: it barely moves.
  const Eigen::Vector3d w(0, 0, -190);
  const Eigen::Quaterniond near_top(Eigen::AngleAxisd(0.05, Eigen::Vector3d::UnitX()));
  const LogoSpinEstimate e = fit_logo_spin(pass(w, near_top, 25, 0.03, 4));
  // With the logo far from the axis the same spin is sure.
  const Eigen::Quaterniond far(Eigen::AngleAxisd(1.2, Eigen::Vector3d::UnitX()));
  const LogoSpinEstimate f = fit_logo_spin(pass(w, far, 25, 0.03, 4));
  ASSERT_TRUE(f.has_estimate()) << f.reason;
  EXPECT_LT((f.spin - w).norm(), 15.0);
  if (e.has_estimate()) {
    EXPECT_GT(std::sqrt(e.covariance.trace()), 5 * std::sqrt(f.covariance.trace()));
    EXPECT_LT(e.confidence, f.confidence);
  }
}

TEST(LogoSpinFit, AGrossOutlierIsLeftOut) {
  const Eigen::Vector3d w(0, 110, -30);
  const Eigen::Quaterniond q0(Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitX()));
  auto pts = pass(w, q0, 28, 0.02, 9);
  const LogoSpinEstimate clean = fit_logo_spin(pts);
  ASSERT_TRUE(clean.has_estimate()) << clean.reason;
  // The last visible crop over the net's white tape: the method found "a logo" far away.
  for (auto it = pts.rbegin(); it != pts.rend(); ++it)
    if (it->visible) {
      it->direction = Eigen::Vector3d(0.9, -0.1, 0.3).normalized();
      break;
    }
  const LogoSpinEstimate e = fit_logo_spin(pts);
  ASSERT_TRUE(e.has_estimate()) << e.reason;
  EXPECT_GE(e.outliers, 1);
  EXPECT_LT((e.spin - w).norm(), 8.0) << e.spin.transpose();
  EXPECT_LT((e.spin - clean.spin).norm(), 5.0);
}

TEST(LogoSpinFit, RefusesBadInput) {
  std::vector<LogoPoint> pts = pass(Eigen::Vector3d(0, -150, 0), Eigen::Quaterniond::Identity(), 20, 0.0, 6);
  pts[5].t = pts[4].t;
  EXPECT_EQ(fit_logo_spin(pts).status, LogoSpinStatus::kBadInput);
  pts = pass(Eigen::Vector3d(0, -150, 0), Eigen::Quaterniond::Identity(), 20, 0.0, 6);
  for (auto& p : pts)
    if (p.visible) {
      p.direction = Eigen::Vector3d(NAN, 0, 0);
      break;
    }
  const LogoSpinEstimate e = fit_logo_spin(pts);
  EXPECT_EQ(e.status, LogoSpinStatus::kBadInput);
  EXPECT_TRUE(e.spin.allFinite());
}

TEST(LogoPassTracker, AGapOrASplitStartsANewPass) {
  LogoPassTracker tracker({}, 0.03);
  const auto a = pass(Eigen::Vector3d(0, -150, 0), Eigen::Quaterniond::Identity(), 20, 0.0, 7);
  for (const auto& p : a) tracker.add(p);
  EXPECT_EQ(tracker.passes(), 1);
  ASSERT_TRUE(tracker.current().has_estimate());
  auto b = pass(Eigen::Vector3d(0, 120, 0), Eigen::Quaterniond::Identity(), 20, 0.0, 8);
  for (auto& p : b) p.t += 0.5;  // a later ball
  for (const auto& p : b) tracker.add(p);
  EXPECT_EQ(tracker.passes(), 2);
  ASSERT_TRUE(tracker.current().has_estimate());
  EXPECT_NEAR(tracker.current().spin.y(), 120.0, 2.0);
  tracker.split();
  LogoPoint late = b.back();
  late.t += 1.0 / kFps;
  tracker.add(late);
  EXPECT_EQ(tracker.passes(), 3);
  EXPECT_FALSE(tracker.current().has_estimate());
  EXPECT_EQ(tracker.add(late).status, LogoSpinStatus::kBadInput);  // not later than the previous
}

}  // namespace
}  // namespace topspin::estimation
