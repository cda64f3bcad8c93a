// Tests of the outlier filter (Appendix B IV-B start-up check, plus the forward check).
#include <algorithm>
#include <cmath>

#include <gtest/gtest.h>

#include "test_support.h"
#include "topspin/estimation/outlier_filter.h"

namespace topspin::ball_test {
namespace {

using estimation::OutlierFilter;
using estimation::OutlierFilterOptions;

std::vector<Observation> flight_with_bounce(std::uint64_t seed, double noise = 0.002) {
  const domain::BallFlightModel m;
  const TruthFlight truth = simulate_truth(m, launch({-5.0, 0.2, 2.0}, {0, 0, 0}), 0.7);
  return observe(truth, noise, seed);
}

bool same_times(const std::vector<Observation>& a, const std::vector<Observation>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i)
    if (a[i].t != b[i].t) return false;
  return true;
}

TEST(OutlierFilter, CleanFlightThroughTheBounceLosesNothing) {
  int rejected = 0, total = 0;
  for (int s = 0; s < 20; ++s) {
    const auto obs = flight_with_bounce(40 + static_cast<std::uint64_t>(s), 0.003);
    OutlierFilter f;
    const auto out = released_by(f, obs);
    rejected += f.rejected_count();
    total += static_cast<int>(obs.size());
    EXPECT_EQ(out.size() + static_cast<std::size_t>(f.rejected_count()), obs.size());
    EXPECT_TRUE(std::is_sorted(out.begin(), out.end(),
                               [](const Observation& a, const Observation& b) { return a.t < b.t; }));
  }
  EXPECT_LT(rejected, total / 200) << rejected << " of " << total;  // < 0.5 % at 3 mm noise
}

TEST(OutlierFilter, RemovesTheHandAtTheStart) {
  const auto clean = flight_with_bounce(3);
  auto obs = clean;
  // The first three detections are the player's hand: 6-12 cm off the ball.
  obs[0].position += Eigen::Vector3d(0.0, 0.08, -0.06);
  obs[1].position += Eigen::Vector3d(0.05, 0.1, -0.03);
  obs[2].position += Eigen::Vector3d(0.0, 0.12, 0.0);
  OutlierFilter f;
  std::vector<Observation> out;
  for (int i = 0; i < 19; ++i) {
    EXPECT_TRUE(f.add(obs[static_cast<std::size_t>(i)]).empty()) << i;  // buffered
  }
  EXPECT_TRUE(f.in_startup());
  const auto released = f.add(obs[19]);
  EXPECT_EQ(released.size(), 17u);
  EXPECT_EQ(released.front().t, obs[3].t);
  EXPECT_EQ(f.rejected_count(), 3);
  ASSERT_EQ(f.rejected().size(), 3u);
  EXPECT_EQ(f.rejected()[0].t, obs[0].t);
  for (std::size_t i = 20; i < obs.size(); ++i) {
    const auto r = f.add(obs[i]);
    out.insert(out.end(), r.begin(), r.end());
  }
  EXPECT_EQ(f.rejected_count(), 3);
  EXPECT_EQ(out.size(), obs.size() - 20);
}

TEST(OutlierFilter, RemovesAMidFlightOutlier) {
  auto obs = flight_with_bounce(4);
  const std::size_t k = 30;
  obs[k].position.y() += 0.15;
  OutlierFilter f;
  const auto out = released_by(f, obs);
  EXPECT_EQ(f.rejected_count(), 1);
  ASSERT_EQ(f.rejected().size(), 1u);
  EXPECT_EQ(f.rejected()[0].t, obs[k].t);
  EXPECT_EQ(out.size(), obs.size() - 1);
}

// A racket hit reverses the ball: the forward check rejects the first points of the new
// direction, then confirms them as a new piece and releases them all.
TEST(OutlierFilter, ConfirmsANewTrajectoryPieceAfterAReversal) {
  const domain::BallFlightModel m;
  const TruthFlight in = simulate_truth(m, launch({-5.0, 0.0, 1.0}, {0, 0, 0}, {2.9, 0, 0.4}), 0.25);
  auto obs = observe(in, 0.002, 9);
  BallState hit = in.samples.back().state;
  hit.velocity = Eigen::Vector3d(6.0, 0.3, 1.5);
  hit.t += 1.0 / 150;
  const TruthFlight out_flight = simulate_truth(m, hit, 0.2);
  const auto back = observe(out_flight, 0.002, 10);
  obs.insert(obs.end(), back.begin(), back.end());
  OutlierFilter f;
  const auto out = released_by(f, obs);
  EXPECT_EQ(f.rejected_count(), 0);
  EXPECT_TRUE(same_times(out, obs));
}

TEST(OutlierFilter, GapStartsANewFlight) {
  auto a = flight_with_bounce(5);
  a.resize(25);
  auto b = flight_with_bounce(6);
  for (auto& o : b) o.t += 2.0;
  b.resize(12);
  OutlierFilter f;
  std::vector<Observation> out;
  for (const auto& o : a) {
    const auto r = f.add(o);
    out.insert(out.end(), r.begin(), r.end());
  }
  EXPECT_EQ(out.size(), 25u);
  EXPECT_FALSE(f.in_startup());
  for (const auto& o : b) {
    const auto r = f.add(o);
    out.insert(out.end(), r.begin(), r.end());
  }
  EXPECT_TRUE(f.in_startup());  // second flight still buffering (12 < 20)
  EXPECT_EQ(out.size(), 25u);
  const auto r = f.flush();  // end of stream releases the short flight after its check
  EXPECT_EQ(r.size(), 12u);
}

TEST(OutlierFilter, InvalidInputIsRejectedNotReleased) {
  OutlierFilter f;
  EXPECT_TRUE(f.add({0.0, Eigen::Vector3d(NAN, 0, 0)}).empty());
  EXPECT_EQ(f.rejected_count(), 1);
  f.add({0.1, Eigen::Vector3d(1, 0, 0.3)});
  EXPECT_TRUE(f.add({0.1, Eigen::Vector3d(1, 0, 0.3)}).empty());  // repeated time
  EXPECT_TRUE(f.add({0.05, Eigen::Vector3d(1, 0, 0.3)}).empty());  // backwards
  EXPECT_EQ(f.rejected_count(), 3);
  const auto r = f.flush();
  ASSERT_EQ(r.size(), 1u);
  EXPECT_EQ(r[0].t, 0.1);
  EXPECT_THROW(OutlierFilter(OutlierFilterOptions{.startup_count = 3}), std::invalid_argument);
  EXPECT_THROW(OutlierFilter(OutlierFilterOptions{.threshold = 0}), std::invalid_argument);
}

}  // namespace
}  // namespace topspin::ball_test
