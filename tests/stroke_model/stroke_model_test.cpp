// Racket rebound physics and the model-based stroke: signs, conservation, bad input, and that the
// inverse lands the predicted return on the target for balls like the rally's.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "topspin/domain/racket_rebound.h"
#include "topspin/policy/model_stroke.h"

namespace topspin {
namespace {

using domain::BallState;
using domain::racket_rebound;

BallState ball(Eigen::Vector3d v, Eigen::Vector3d w) {
  BallState b;
  b.position = Eigen::Vector3d(0.3, 0, 0.2);
  b.velocity = v;
  b.spin = w;
  return b;
}

TEST(RacketRebound, NormalImpactWithoutSpinKeepsTheDirectionAndLosesTheRestitution) {
  const domain::RacketReboundOptions o;  // e = 0.88 - 0.012 |u_n|
  const auto r = racket_rebound(ball({-5, 0, 0}, {0, 0, 0}), Eigen::Vector3d::UnitX(), Eigen::Vector3d::Zero(), o);
  ASSERT_TRUE(r && r->impact);
  const double e = 0.88 - 0.012 * 5;
  EXPECT_NEAR(r->after.velocity.x(), e * 5, 1e-12);
  EXPECT_NEAR(r->after.velocity.y(), 0, 1e-12);
  EXPECT_NEAR(r->after.velocity.z(), 0, 1e-12);
  EXPECT_NEAR(r->after.spin.norm(), 0, 1e-12);
}

TEST(RacketRebound, MovingRacketAddsItsVelocityAlongTheNormal) {
  const domain::RacketReboundOptions o;
  const auto r = racket_rebound(ball({-4, 0, 0}, {0, 0, 0}), Eigen::Vector3d::UnitX(), Eigen::Vector3d(1, 0, 0), o);
  ASSERT_TRUE(r && r->impact);
  const double e = 0.88 - 0.012 * 5;  // relative normal speed 5 m/s
  EXPECT_NEAR(r->after.velocity.x(), 1 + e * 5, 1e-12);
}

TEST(RacketRebound, TopspinLeavesAVerticalFaceUpwardBackspinDownward) {
  // Toward -x, topspin is w_y < 0 in the table frame (policy/stroke_action.h).
  const domain::RacketReboundOptions o;
  const auto top = racket_rebound(ball({-5, 0, 0}, {0, -150, 0}), Eigen::Vector3d::UnitX(), Eigen::Vector3d::Zero(), o);
  const auto back = racket_rebound(ball({-5, 0, 0}, {0, 150, 0}), Eigen::Vector3d::UnitX(), Eigen::Vector3d::Zero(), o);
  ASSERT_TRUE(top && back);
  EXPECT_GT(top->after.velocity.z(), 0.5);
  EXPECT_LT(back->after.velocity.z(), -0.5);
  EXPECT_NEAR(top->after.velocity.z(), -back->after.velocity.z(), 1e-12);  // mirror symmetry
}

TEST(RacketRebound, GripReversesTheContactSlipByTheTangentialRestitution) {
  domain::RacketReboundOptions o;
  o.friction = 100;  // grip for sure
  const BallState b = ball({-5, 0, 0}, {0, -150, 0});
  const auto r = racket_rebound(b, Eigen::Vector3d::UnitX(), Eigen::Vector3d::Zero(), o);
  ASSERT_TRUE(r);
  EXPECT_FALSE(r->sliding);
  const Eigen::Vector3d lever(-o.radius, 0, 0);
  const Eigen::Vector3d slip_in = b.velocity + b.spin.cross(lever);
  const Eigen::Vector3d slip_out = r->after.velocity + r->after.spin.cross(lever);
  EXPECT_NEAR(slip_out.z(), -o.tangential_restitution * slip_in.z(), 1e-9);
}

TEST(RacketRebound, SlidingImpulseIsBoundedByFriction) {
  domain::RacketReboundOptions o;
  o.friction = 0.05;
  const auto r = racket_rebound(ball({-5, 0, 0}, {0, -300, 0}), Eigen::Vector3d::UnitX(), Eigen::Vector3d::Zero(), o);
  ASSERT_TRUE(r);
  EXPECT_TRUE(r->sliding);
  const double e = 0.88 - 0.012 * 5;
  EXPECT_NEAR(r->after.velocity.z(), o.friction * (1 + e) * 5, 1e-9);
}

TEST(RacketRebound, BadInputIsRefusedAndSeparatingBallsPass) {
  const domain::RacketReboundOptions o;
  BallState nan = ball({-5, 0, 0}, {0, 0, 0});
  nan.velocity.x() = std::nan("");
  EXPECT_FALSE(racket_rebound(nan, Eigen::Vector3d::UnitX(), Eigen::Vector3d::Zero(), o));
  EXPECT_FALSE(racket_rebound(ball({-5, 0, 0}, {0, 0, 0}), Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), o));
  const auto away = racket_rebound(ball({5, 0, 0}, {0, 0, 0}), Eigen::Vector3d::UnitX(), Eigen::Vector3d::Zero(), o);
  ASSERT_TRUE(away);
  EXPECT_FALSE(away->impact);
  EXPECT_EQ(away->after.velocity, Eigen::Vector3d(5, 0, 0));
  domain::RacketReboundOptions bad;
  bad.friction = -1;
  EXPECT_THROW(bad.validate(), std::invalid_argument);
}

// Balls at the hitting plane as the rally's (docs/rally.md): rising after the bounce, topspin
// about -160 rad/s, backspin turned toward rolling by the table, about -10 rad/s.
policy::StateVector rally_ball(double vz, double wy, double y = 0.0) {
  policy::StateVector s;
  s << 0.3, y, 0.2, -4.0, 0.1, vz, 0.0, wy, 0.0;
  return s;
}

TEST(ModelStroke, LandsThePredictedReturnOnTheTarget) {
  policy::ModelStrokeOptions o;
  for (const auto& s : {rally_ball(1.2, -160), rally_ball(0.6, -10), rally_ball(1.0, -20, 0.3), rally_ball(0.8, -100, -0.4)}) {
    const policy::ModelStrokeResult m = policy::model_stroke(s, o);
    ASSERT_TRUE(m.ok) << m.reason;
    EXPECT_LT(m.error, 0.01) << "state " << s.transpose() << " pitch " << m.action(policy::kPitch);
    EXPECT_TRUE(m.predicted.clears_net);
    const policy::ReturnPrediction again = policy::predict_return(s, m.action, o);
    EXPECT_NEAR((again.landing - o.target).norm(), m.error, 1e-12);
    EXPECT_GT(m.predicted.height_halfway, o.table.net_height);
    EXPECT_GE(m.action(policy::kPitch), o.pitch_min);
    EXPECT_LE(m.action(policy::kPitch), o.pitch_max);
  }
}

TEST(ModelStroke, ClosesTheFaceForTopspinAndForAFasterRisingBall) {
  const policy::ModelStrokeOptions o;
  const auto top = policy::model_stroke(rally_ball(0.8, -160), o);
  const auto none = policy::model_stroke(rally_ball(0.8, 0), o);
  ASSERT_TRUE(top.ok && none.ok);
  EXPECT_GT(top.action(policy::kPitch), none.action(policy::kPitch) + 0.05);  // pitch > 0 closes
  const auto fast_rise = policy::model_stroke(rally_ball(1.4, -10), o);
  const auto slow_rise = policy::model_stroke(rally_ball(0.4, -10), o);
  ASSERT_TRUE(fast_rise.ok && slow_rise.ok);
  EXPECT_GT(fast_rise.action(policy::kPitch), slow_rise.action(policy::kPitch));
}

// Two speeds that both reach the target: kNearest takes whichever lands a fraction of a
// millimetre nearer (both, over a set of rally balls), so its choice follows the prediction's
// noise; kFirstOnTarget keeps the first.
TEST(ModelStroke, FirstOnTargetKeepsThePreferredSpeedWhereNearestFlips) {
  policy::ModelStrokeOptions nearest;
  nearest.speeds = {1.2, 1.6};
  policy::ModelStrokeOptions first = nearest;
  first.speed_choice = policy::ModelStrokeOptions::SpeedChoice::kFirstOnTarget;
  int nearest_fast = 0, first_fast = 0, both_reach = 0;
  for (int i = 0; i < 40; ++i) {
    // Rally balls, topspin and backspin, rising slowly and fast.
    policy::StateVector s = rally_ball(0.4 + 0.1 * (i % 10), i < 20 ? -160.0 + 3 * i : -10.0 - i % 7, 0.01 * (i % 3));
    const auto n = policy::model_stroke(s, nearest);
    const auto f = policy::model_stroke(s, first);
    ASSERT_TRUE(n.ok && f.ok);
    policy::ModelStrokeOptions slow = nearest, fast = nearest;
    slow.speeds = {1.2};
    fast.speeds = {1.6};
    const auto a = policy::model_stroke(s, slow), b = policy::model_stroke(s, fast);
    ASSERT_TRUE(a.ok && b.ok);
    if (a.error <= first.tolerance && b.error <= first.tolerance) ++both_reach;
    EXPECT_DOUBLE_EQ(n.error, std::min(a.error, b.error));  // nearest: the better of the two
    EXPECT_DOUBLE_EQ(f.action(policy::kSpeed), a.error <= first.tolerance ? 1.2 : n.action(policy::kSpeed));
    nearest_fast += n.action(policy::kSpeed) > 1.4;
    first_fast += f.action(policy::kSpeed) > 1.4;
  }
  EXPECT_EQ(both_reach, 40);
  EXPECT_GT(nearest_fast, 0);
  EXPECT_LT(nearest_fast, 40);
  EXPECT_EQ(first_fast, 0);
}

TEST(ModelStroke, FirstOnTargetFallsBackToTheNearestWhenTheFirstSpeedFallsShort) {
  policy::ModelStrokeOptions o;
  o.speeds = {0.3, 1.6};  // 0.3 m/s does not carry a backspin ball to 2.4 m
  o.speed_choice = policy::ModelStrokeOptions::SpeedChoice::kFirstOnTarget;
  const auto m = policy::model_stroke(rally_ball(0.6, -10), o);
  ASSERT_TRUE(m.ok);
  EXPECT_DOUBLE_EQ(m.action(policy::kSpeed), 1.6);
  EXPECT_LT(m.error, 0.01);
}

TEST(ModelStroke, AimsAcrossForATargetOffTheCentreLine) {
  policy::ModelStrokeOptions o;
  o.target = policy::GoalVector(2.2, 0.3);
  const auto m = policy::model_stroke(rally_ball(1.0, -100), o);
  ASSERT_TRUE(m.ok);
  EXPECT_LT(m.error, 0.01);
  EXPECT_GT(m.action(policy::kYaw), 0.0);
}

TEST(ModelStroke, ALowRisingBallIsMetLaterWhereItIsHigher) {
  policy::ModelStrokeOptions o;
  policy::StateVector low = rally_ball(1.5, -150);
  low(2) = 0.10;
  EXPECT_EQ(policy::later_hit(low, o).delay, 0.0);  // off by default
  o.min_hit_height = 0.14;
  const policy::LaterHit l = policy::later_hit(low, o);
  EXPECT_GT(l.delay, 0.02);
  EXPECT_LE(l.delay, o.max_hit_delay + 1e-12);
  EXPECT_GE(l.state(2), 0.14);
  EXPECT_LT(l.state(2), 0.14 + 1.5 * o.step);    // the first point that high
  EXPECT_LT(l.state(0), low(0) - 0.05);           // nearer the robot
  EXPECT_NEAR(l.state(0), low(0) + low(3) * l.delay, 0.01);
  policy::StateVector falling = low;
  falling(5) = -0.5;
  EXPECT_EQ(policy::later_hit(falling, o).delay, 0.0);  // falls lower still: no gain
  policy::StateVector slow = low;
  slow(5) = 0.3;  // peaks below 0.14 m: met at its apex, the highest it gets
  const policy::LaterHit s = policy::later_hit(slow, o);
  EXPECT_GT(s.delay, 0.0);
  EXPECT_LT(s.delay, o.max_hit_delay);
  EXPECT_LT(s.state(2), 0.14);
  EXPECT_LE(s.state(5), 0.0);
  EXPECT_GT(s.state(5), -0.1);
}

// min_hit_height_band: within a flight the choice between the plane and the later point is
// kept while the ball's height at the plane wavers inside the band (the serve drill's balls near
// their apex flipped between x = 0.28 and 0.12 m from one prediction to the next).
TEST(ModelStroke, TheBandKeepsAFlightsChoiceBetweenThePlaneAndTheLaterPoint) {
  policy::ModelStrokeOptions o;
  o.min_hit_height = 0.14;
  auto at_height = [](double z, double vz) {
    policy::StateVector s = rally_ball(vz, -100);
    s(2) = z;
    return s;
  };
  const policy::StateVector just_low = at_height(0.135, 0.8);
  const double delay = policy::later_hit(just_low, o).delay;
  ASSERT_GT(delay, 0.0);
  EXPECT_EQ(policy::later_hit(just_low, o, 0.0).delay, delay);  // no band: the previous choice is ignored
  o.min_hit_height_band = 0.02;
  EXPECT_EQ(policy::later_hit(just_low, o).delay, delay);       // the flight's first prediction
  EXPECT_EQ(policy::later_hit(just_low, o, 0.0).delay, 0.0);    // was met at the plane: stays there
  EXPECT_EQ(policy::later_hit(just_low, o, delay).delay, delay);
  EXPECT_GT(policy::later_hit(at_height(0.115, 0.8), o, 0.0).delay, 0.0);  // below the band: moves later
  const policy::StateVector just_high = at_height(0.15, 0.8);
  EXPECT_EQ(policy::later_hit(just_high, o).delay, 0.0);
  const policy::LaterHit kept = policy::later_hit(just_high, o, 0.03);  // was met later: keeps its delay
  EXPECT_EQ(kept.delay, 0.03);
  const policy::StateVector there = policy::flight_state_after(just_high, 0.03, o);
  EXPECT_TRUE(kept.state.isApprox(there)) << kept.state.transpose();
  EXPECT_LT(kept.state(0), just_high(0) - 0.1);
  EXPECT_EQ(policy::later_hit(at_height(0.165, 0.8), o, 0.03).delay, 0.0);  // above the band: the plane
  EXPECT_EQ(policy::later_hit(at_height(0.15, -0.3), o, 0.03).delay, 0.0);  // falling: later is lower
  policy::ModelStrokeOptions bad = o;
  bad.min_hit_height_band = 0.3;
  EXPECT_THROW(bad.validate(), std::invalid_argument);
}

TEST(ModelStroke, NonFiniteStateIsRefusedWithAReason) {
  policy::StateVector s = rally_ball(1.0, -100);
  s(4) = std::nan("");
  const auto m = policy::model_stroke(s, policy::ModelStrokeOptions{});
  EXPECT_FALSE(m.ok);
  EXPECT_FALSE(m.reason.empty());
  EXPECT_TRUE(m.action.allFinite());
  policy::ModelStrokeOptions bad;
  bad.target = policy::GoalVector(1.0, 0.0);  // own half
  EXPECT_THROW(bad.validate(), std::invalid_argument);
  bad = policy::ModelStrokeOptions{};
  bad.speeds.clear();
  EXPECT_THROW(bad.validate(), std::invalid_argument);
}

}  // namespace
}  // namespace topspin
