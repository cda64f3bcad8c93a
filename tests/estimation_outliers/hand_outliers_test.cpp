// The OutlierFilter in a rally: the robot's return flies toward the player (+x), the player hits
// it back, and for the first 0.08 s of the new flight the detector sees the player's hand or
// racket instead of the ball with probability 0.3 per frame, 0.05-0.25 m from the ball on the
// +x side (the observation model of sim/ObservationModel). There is no time gap at the
// stroke, so the filter meets it in its forward phase. Before the fix, a hand detection one or
// two frames after the stroke often lay within the threshold of the *old* trajectory's
// extrapolation (the old ball flew on toward +x, where the hand is) and was released as an
// inlier, while the new ball's first detections were thrown away; the estimator then started
// the new flight from the hand. These tests replay 150 seeded strokes and count what leaks,
// what is lost and how many frames after the stroke the first observation of the new flight
// is released.
#include <algorithm>
#include <cmath>
#include <map>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "test_support.h"
#include "topspin/estimation/outlier_filter.h"

namespace topspin::ball_test {
namespace {

using estimation::OutlierFilter;

constexpr double kRate = 150.0;

struct Frame {
  Observation obs;
  bool hand = false;      // a false detection on the player's hand/racket
  bool outgoing = false;  // after the player's stroke
  int index = 0;          // frame index after the stroke (outgoing only)
};

// One rally stroke, seeded: the robot's return (0.3 m -> the player's end), the player's stroke
// at x 2.6-3.1 m, the new flight back toward the robot for 0.3 s.
std::vector<Frame> rally_stroke(std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  std::normal_distribution<double> n01(0.0, 1.0);
  auto uni = [&](double a, double b) { return a + (b - a) * u01(rng); };
  const domain::BallFlightModel model;

  BallState out0;
  out0.t = 0.0;
  out0.position = Eigen::Vector3d(0.3, uni(-0.3, 0.3), 0.35);
  out0.velocity = Eigen::Vector3d(uni(3.5, 5.0), uni(-0.3, 0.3), uni(1.0, 2.0));
  out0.spin = Eigen::Vector3d(0, uni(-100, 100), 0);
  const TruthFlight incoming = simulate_truth(model, out0, 1.2, kRate);
  const double hit_x = uni(2.6, 3.1);

  std::vector<Frame> frames;
  const double noise = 0.0025;
  BallState last;
  for (const auto& s : incoming.samples) {
    if (s.state.position.x() >= hit_x || s.state.position.z() < 0) break;
    last = s.state;
    Frame f;
    f.obs = {s.state.t, s.state.position + noise * Eigen::Vector3d(n01(rng), n01(rng), n01(rng))};
    frames.push_back(f);
  }
  // The stroke between two frames; the new flight's frames stay on the camera's 150 Hz grid.
  BallState hit = model.step_rk4(last, uni(0.0005, 0.006));
  hit.velocity = Eigen::Vector3d(-uni(4.5, 7.0), uni(-0.4, 0.4), uni(0.5, 2.0));
  hit.spin = Eigen::Vector3d(0, (u01(rng) < 0.5 ? -1 : 1) * uni(50, 150), 0);
  BallState first = model.step_rk4(hit, last.t + 1.0 / kRate - hit.t);
  const TruthFlight back = simulate_truth(model, first, 0.3, kRate);
  int k = 0;
  for (const auto& s : back.samples) {
    Frame f;
    f.outgoing = true;
    f.index = k++;
    const Eigen::Vector3d e(n01(rng), n01(rng), n01(rng));
    const bool hand = s.state.t - hit.t <= 0.08 && u01(rng) < 0.3;
    const double distance = uni(0.05, 0.25);
    const Eigen::Vector3d dir = Eigen::Vector3d(1.0, 0.7 * n01(rng), 0.7 * n01(rng)).normalized();
    const bool dropped = u01(rng) < 0.02;
    if (dropped) continue;
    f.hand = hand;
    f.obs = {s.state.t, hand ? Eigen::Vector3d(s.state.position + distance * dir)
                             : Eigen::Vector3d(s.state.position + noise * e)};
    frames.push_back(f);
  }
  return frames;
}

struct StrokeResult {
  int leaked = 0;             // hand detections released
  int lost_early = 0;         // ball detections of the first 15 frames after the stroke not released
  int early_ball = 0;         // ball detections of the first 15 frames after the stroke
  int lost_incoming = 0;      // ball detections before the stroke not released
  bool first_is_hand = false; // the first released observation of the new flight is the hand
  int first_release = -1;     // frames after the stroke when the new flight's first observation came out
};

StrokeResult replay(const std::vector<Frame>& frames) {
  OutlierFilter filter;
  std::map<double, const Frame*> by_time;
  for (const auto& f : frames) by_time[f.obs.t] = &f;
  std::map<double, bool> released;
  StrokeResult r;
  auto take = [&](const std::vector<Observation>& out, int frame_index) {
    for (const auto& o : out) {
      const Frame* f = by_time.at(o.t);
      if (f->outgoing && r.first_release < 0) {
        r.first_release = frame_index;
        r.first_is_hand = f->hand;
      }
      released[o.t] = true;
    }
  };
  for (const auto& f : frames) take(filter.add(f.obs), f.outgoing ? f.index : -1);
  take(filter.flush(), 1000);
  for (const auto& f : frames) {
    const bool rel = released.count(f.obs.t) > 0;
    if (f.hand && rel) ++r.leaked;
    if (!f.hand && f.outgoing && f.index < 15) {
      ++r.early_ball;
      if (!rel) ++r.lost_early;
    }
    if (!f.outgoing && !rel) ++r.lost_incoming;
  }
  return r;
}

TEST(OutlierFilterHandOutliers, TheGeneratorMakesTheFailureCase) {
  // The scenario is what the observation model produces: hand detections only in the first
  // 0.08 s (12 frames) after the stroke, about 0.3 of them, and no time gap at the stroke.
  int hands = 0, early_frames = 0;
  for (std::uint64_t s = 1; s <= 150; ++s) {
    const auto frames = rally_stroke(s);
    for (std::size_t i = 1; i < frames.size(); ++i) {
      ASSERT_LT(frames[i].obs.t - frames[i - 1].obs.t, 0.05);
      ASSERT_GT(frames[i].obs.t, frames[i - 1].obs.t);
    }
    for (const auto& f : frames) {
      if (f.hand) {
        ++hands;
        EXPECT_LE(f.index, 12);
      }
      if (f.outgoing && f.index < 12) ++early_frames;
    }
  }
  EXPECT_GT(hands, early_frames / 5);
  EXPECT_LT(hands, early_frames * 2 / 5);
}

TEST(OutlierFilterHandOutliers, HandDetectionsAfterTheStrokeAreRejectedAndTheBallKept) {
  int leaked = 0, lost_early = 0, early_ball = 0, lost_incoming = 0, first_hand = 0, never = 0, hands = 0;
  std::vector<int> first_release;
  for (std::uint64_t s = 1; s <= 150; ++s) {
    const auto frames = rally_stroke(s);
    for (const auto& f : frames) hands += f.hand ? 1 : 0;
    const StrokeResult r = replay(frames);
    leaked += r.leaked;
    lost_early += r.lost_early;
    early_ball += r.early_ball;
    lost_incoming += r.lost_incoming;
    first_hand += r.first_is_hand ? 1 : 0;
    if (r.first_release < 0) ++never;
    else first_release.push_back(r.first_release);
  }
  std::sort(first_release.begin(), first_release.end());
  ASSERT_FALSE(first_release.empty());
  const int median = first_release[first_release.size() / 2];
  const int p95 = first_release[first_release.size() * 95 / 100];
  std::printf("hand detections %d, leaked %d, new flight started by the hand %d, early ball detections lost %d of %d, "
              "incoming lost %d, first release after the stroke: median %d frames, p95 %d, never %d\n",
              hands, leaked, first_hand, lost_early, early_ball, lost_incoming, median, p95, never);
  // Without the held-back confirmation (old_confirm_count 1) about a fifth of the hand
  // detections leak and strokes start at the hand: docs/estimation.md.
  EXPECT_EQ(never, 0);
  EXPECT_LE(leaked, hands / 50);              // < 2 % of the hand detections get through
  // A hand detection in the very first frame after the stroke that lies where the old ball
  // would have been is indistinguishable from the old flight going on (nothing has been missed
  // yet); it is released at once unless every release waited a frame. That case remains.
  EXPECT_LE(first_hand, 6);                   // <= 4 % of the strokes
  EXPECT_LE(lost_early, early_ball / 50);     // < 2 % of the new ball's first detections lost
  EXPECT_LE(lost_incoming, 2);
  EXPECT_LE(median, 4);                       // latency: 3 ball frames confirm the new piece
  EXPECT_LE(p95, 7);
}

// The mechanism, deterministic: one frame after the stroke the ball is detected (it misses the
// old trajectory), the next frame is a hand detection 1 cm from where the old ball would have
// been. It must not be released as the old flight going on, and the ball frames must be.
TEST(OutlierFilterHandOutliers, AHandWhereTheOldBallWouldBeIsNotTakenForTheOldFlight) {
  const domain::BallFlightModel m;
  BallState s0;
  s0.position = Eigen::Vector3d(0.3, 0.0, 0.35);
  s0.velocity = Eigen::Vector3d(4.5, 0.0, 1.5);
  const TruthFlight old_flight = simulate_truth(m, s0, 0.8);
  std::vector<Observation> obs;
  std::size_t cut = 0;
  while (old_flight.samples[cut].state.position.x() < 2.8) ++cut;
  TruthFlight incoming;
  incoming.samples.assign(old_flight.samples.begin(), old_flight.samples.begin() + static_cast<std::ptrdiff_t>(cut));
  obs = observe(incoming, 0.0025, 21);
  BallState hit = incoming.samples.back().state;
  hit.velocity = Eigen::Vector3d(-6.0, 0.2, 1.2);
  hit = m.step_rk4(hit, 1.0 / 150);
  const TruthFlight back = simulate_truth(m, hit, 0.2);
  auto out_obs = observe(back, 0.0025, 22);
  // Frame 1 after the stroke: the hand, next to the old ball's extrapolated position.
  out_obs[1].position = old_flight.samples[cut + 1].state.position + Eigen::Vector3d(0.01, 0.0, 0.0);
  const double hand_t = out_obs[1].t;
  ASSERT_NEAR(old_flight.samples[cut + 1].state.t, hand_t, 1e-9);
  ASSERT_GT((out_obs[1].position - back.samples[1].state.position).norm(), 0.05);  // far from the ball
  obs.insert(obs.end(), out_obs.begin(), out_obs.end());
  OutlierFilter f;
  const std::vector<Observation> released = released_by(f, obs);
  EXPECT_EQ(f.rejected_count(), 1);
  ASSERT_EQ(f.rejected().size(), 1u);
  EXPECT_EQ(f.rejected()[0].t, hand_t);
  EXPECT_EQ(released.size(), obs.size() - 1);
  EXPECT_TRUE(std::none_of(released.begin(), released.end(), [&](const Observation& o) { return o.t == hand_t; }));
}

// A serve: the ball bounces on the server's half within the 20 start-up frames and the hand is
// detected in three of the frames before that bounce. The start-up walk meets the bounce; the
// frames before it are decided by the consensus search, not by a queue restarted from one point
// (which kept every earlier frame unchecked, the hand included).
TEST(OutlierFilterHandOutliers, StartUpRejectsTheHandBeforeTheServersBounce) {
  const domain::BallFlightModel m;
  BallState s0;
  s0.position = Eigen::Vector3d(2.9, 0.1, 0.2);
  s0.velocity = Eigen::Vector3d(-5.0, 0.0, -2.0);
  const TruthFlight serve = simulate_truth(m, s0, 0.4);
  ASSERT_FALSE(serve.contacts.empty());
  const double bounce_t = serve.contacts.front().before.t;
  ASSERT_GT(bounce_t, 8.0 / 150);   // the bounce lies inside the start-up buffer
  ASSERT_LT(bounce_t, 14.0 / 150);
  auto obs = observe(serve, 0.0025, 31);
  const std::vector<std::size_t> hands{0, 2, 5};
  obs[0].position += Eigen::Vector3d(0.12, 0.05, 0.03);
  obs[2].position += Eigen::Vector3d(0.09, -0.06, 0.0);
  obs[5].position += Eigen::Vector3d(0.15, 0.0, 0.07);
  OutlierFilter f;
  const std::vector<Observation> released = released_by(f, obs);
  for (std::size_t h : hands) {
    EXPECT_TRUE(std::none_of(released.begin(), released.end(), [&](const Observation& o) { return o.t == obs[h].t; }))
        << "hand frame " << h << " released";
  }
  // Every ball frame is released (the consensus keeps the ball before the bounce).
  EXPECT_EQ(released.size(), obs.size() - hands.size());
  EXPECT_EQ(f.rejected_count(), static_cast<int>(hands.size()));
}

}  // namespace
}  // namespace topspin::ball_test
