// Impulsive contact with restitution and Coulomb friction: the two regimes, the switch between
// them, energy, spin effects on the table bounce, bad input.
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "topspin/sim/contact.h"
#include "topspin/sim/truth_physics.h"

namespace topspin::sim {
namespace {

const Eigen::Vector3d kUp = Eigen::Vector3d::UnitZ();

double kinetic_energy(const BallProperties& b, const Eigen::Vector3d& v, const Eigen::Vector3d& w) {
  return 0.5 * b.mass * v.squaredNorm() + 0.5 * b.inertia() * w.squaredNorm();
}

TEST(Contact, NormalImpactWithoutSpin) {
  const BallProperties ball;
  ContactMaterial m;
  m.restitution = 0.9;
  const auto r = resolve_contact(ball, m, Eigen::Vector3d(0, 0, -3), Eigen::Vector3d::Zero(), kUp);
  ASSERT_TRUE(r);
  EXPECT_NEAR(r->velocity.z(), 2.7, 1e-12);
  EXPECT_NEAR(r->velocity.head<2>().norm(), 0.0, 1e-12);
  EXPECT_NEAR(r->spin.norm(), 0.0, 1e-12);
  EXPECT_NEAR(r->normal_impulse, ball.mass * 1.9 * 3.0, 1e-15);
}

TEST(Contact, RestitutionFallsWithImpactSpeed) {
  const ContactMaterial table = table_contact_material();
  EXPECT_NEAR(table.restitution_at(0.0), 0.96, 1e-12);
  EXPECT_NEAR(table.restitution_at(3.0), 0.93, 1e-12);
  EXPECT_NEAR(table.restitution_at(100.0), 0.75, 1e-12);   // bounded below
}

TEST(Contact, GrazingBallSlidesThroughTheImpact) {
  // Fast and flat: friction cannot stop the slip, |J| = mu P.
  const BallProperties ball;
  const ContactMaterial m = table_contact_material();
  const Eigen::Vector3d v(-6.0, 0.0, -1.0);
  const auto r = resolve_contact(ball, m, v, Eigen::Vector3d::Zero(), kUp);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->regime, ContactRegime::kSliding);
  const double e = m.restitution_at(1.0);
  EXPECT_NEAR(r->velocity.z(), e * 1.0, 1e-12);
  EXPECT_NEAR(r->velocity.x(), -6.0 + m.friction * (1.0 + e) * 1.0, 1e-12);
  // The friction spins the ball up in the topspin sense of a ball flying toward -x (w_y < 0).
  const double dw = ball.radius * ball.mass * m.friction * (1.0 + e) * 1.0 / ball.inertia();
  EXPECT_NEAR(r->spin.y(), -dw, 1e-9);
}

TEST(Contact, SteepBallEndsRolling) {
  const BallProperties ball;
  const ContactMaterial m = table_contact_material();
  const Eigen::Vector3d v(-1.0, 0.5, -4.0);
  const auto r = resolve_contact(ball, m, v, Eigen::Vector3d::Zero(), kUp);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->regime, ContactRegime::kRolling);
  // Rolling: the contact point's tangential velocity is zero after the impact.
  const Eigen::Vector3d slip = r->velocity + r->spin.cross(-ball.radius * kUp);
  EXPECT_NEAR(slip.head<2>().norm(), 0.0, 1e-12);
  // For a ball without spin the tangential speed keeps 1 / (1 + k) = 60 % (hollow sphere).
  EXPECT_NEAR(r->velocity.x(), -1.0 * 0.6, 1e-12);
  EXPECT_NEAR(r->velocity.y(), 0.5 * 0.6, 1e-12);
}

TEST(Contact, RegimeSwitchesAtTheCriticalSlipRatio) {
  // Grip needs |J| = k/(1+k) m |s_t| <= mu m (1+e) |u_n|: the switch at
  // |s_t| / |u_n| = mu (1+e) (1+k) / k.
  const BallProperties ball;
  ContactMaterial m;
  m.restitution = 0.9;
  m.friction = 0.3;
  const double critical = m.friction * (1.0 + 0.9) * (1.0 + ball.inertia_factor) / ball.inertia_factor;
  const double below = critical * 0.98, above = critical * 1.02;
  EXPECT_EQ(resolve_contact(ball, m, Eigen::Vector3d(-below, 0, -1), Eigen::Vector3d::Zero(), kUp)->regime,
            ContactRegime::kRolling);
  EXPECT_EQ(resolve_contact(ball, m, Eigen::Vector3d(-above, 0, -1), Eigen::Vector3d::Zero(), kUp)->regime,
            ContactRegime::kSliding);
  // Continuous across the switch (the two formulas agree at the critical ratio).
  const auto a = resolve_contact(ball, m, Eigen::Vector3d(-critical * 0.9999, 0, -1), Eigen::Vector3d::Zero(), kUp);
  const auto b = resolve_contact(ball, m, Eigen::Vector3d(-critical * 1.0001, 0, -1), Eigen::Vector3d::Zero(), kUp);
  EXPECT_NEAR(a->velocity.x(), b->velocity.x(), 1e-3);
}

TEST(Contact, SpinChangesTheTableBounce) {
  // Same incoming velocity; topspin leaves the table faster and flatter, backspin slower:
  // the regime depends on the spin, a nonlinearity the linear matrix of eq. 3.8 cannot express.
  const BallProperties ball;
  const ContactMaterial m = table_contact_material();
  const Eigen::Vector3d v(-3.0, 0.0, -3.0);
  const auto none = resolve_contact(ball, m, v, Eigen::Vector3d::Zero(), kUp);
  const auto top = resolve_contact(ball, m, v, Eigen::Vector3d(0, -200, 0), kUp);
  const auto back = resolve_contact(ball, m, v, Eigen::Vector3d(0, 200, 0), kUp);
  ASSERT_TRUE(none && top && back);
  // No spin: slip 3 m/s, grip needs 0.4 * 3 = 1.2 <= mu (1 + e) 3 = 1.4475 (m/s): rolls.
  EXPECT_EQ(none->regime, ContactRegime::kRolling);
  EXPECT_NEAR(none->velocity.x(), -1.8, 1e-12);
  // Topspin 200 rad/s (r w = 4 m/s): the slip reverses to +1 m/s, grip: v_x = -3 - 0.4.
  EXPECT_EQ(top->regime, ContactRegime::kRolling);
  EXPECT_NEAR(top->velocity.x(), -3.4, 1e-12);
  // Backspin: slip 7 m/s, it slides: v_x = -3 + 1.4475.
  EXPECT_EQ(back->regime, ContactRegime::kSliding);
  EXPECT_NEAR(back->velocity.x(), -1.5525, 1e-12);
  EXPECT_NEAR(top->velocity.z(), none->velocity.z(), 1e-12);  // normal part independent of spin
}

TEST(Contact, NeverCreatesEnergyWithoutTangentialRebound) {
  const BallProperties ball;
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int sliding = 0, rolling = 0;
  for (int i = 0; i < 2000; ++i) {
    ContactMaterial m;
    m.restitution = 0.5 + 0.5 * std::abs(u(rng));
    m.friction = std::abs(u(rng));
    const Eigen::Vector3d v(8 * u(rng), 8 * u(rng), -0.1 - 6 * std::abs(u(rng)));
    const Eigen::Vector3d w(300 * u(rng), 300 * u(rng), 300 * u(rng));
    const auto r = resolve_contact(ball, m, v, w, kUp);
    ASSERT_TRUE(r);
    EXPECT_LE(kinetic_energy(ball, r->velocity, r->spin), kinetic_energy(ball, v, w) * (1 + 1e-12));
    EXPECT_GE(r->velocity.z(), 0.0);
    (r->regime == ContactRegime::kSliding ? sliding : rolling)++;
  }
  EXPECT_GT(sliding, 200);  // the sweep covers both regimes
  EXPECT_GT(rolling, 200);
}

TEST(Contact, TangentialReboundReversesTheSlip) {
  const BallProperties ball;
  ContactMaterial m;
  m.friction = 10.0;  // always grip
  m.tangential_restitution = 0.4;
  const Eigen::Vector3d v(-2.0, 0, -3.0);
  const auto r = resolve_contact(ball, m, v, Eigen::Vector3d::Zero(), kUp);
  ASSERT_TRUE(r);
  const Eigen::Vector3d slip_in = v;  // no spin
  const Eigen::Vector3d slip_out = r->velocity + r->spin.cross(-ball.radius * kUp);
  EXPECT_NEAR(slip_out.x(), -0.4 * slip_in.x(), 1e-12);
}

TEST(Contact, MovingSurfaceAndBadInput) {
  const BallProperties ball;
  const ContactMaterial m = table_contact_material();
  // A surface moving up at 2 m/s into a ball at rest: the ball leaves at (1 + e) 2 m/s.
  const auto r = resolve_contact(ball, m, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), kUp, Eigen::Vector3d(0, 0, 2));
  ASSERT_TRUE(r);
  EXPECT_NEAR(r->velocity.z(), (1.0 + m.restitution_at(2.0)) * 2.0, 1e-12);
  // Separating: unchanged.
  const auto sep = resolve_contact(ball, m, Eigen::Vector3d(1, 0, 1), Eigen::Vector3d(0, 5, 0), kUp);
  ASSERT_TRUE(sep);
  EXPECT_EQ(sep->regime, ContactRegime::kSeparating);
  EXPECT_EQ(sep->velocity, Eigen::Vector3d(1, 0, 1));
  // Non-finite or degenerate input: no response.
  EXPECT_FALSE(resolve_contact(ball, m, Eigen::Vector3d(NAN, 0, -1), Eigen::Vector3d::Zero(), kUp));
  EXPECT_FALSE(resolve_contact(ball, m, Eigen::Vector3d(0, 0, -1), Eigen::Vector3d(INFINITY, 0, 0), kUp));
  EXPECT_FALSE(resolve_contact(ball, m, Eigen::Vector3d(0, 0, -1), Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()));
  ContactMaterial bad;
  bad.restitution = 1.5;
  EXPECT_THROW(bad.validate("test"), std::invalid_argument);
}

}  // namespace
}  // namespace topspin::sim
