// The ball model fit to observed flights (ball_model_fit.h): a seeded synthetic set with a known
// model is recovered; shapes the CSV reader accepts but a fit cannot use are skipped with a
// reason, and no residual the fit evaluates is non-finite.
#include <gtest/gtest.h>

#include <map>
#include <random>

#include "ball_model_fit_synthetic.h"
#include "topspin/eval/ball_model_fit.h"

namespace topspin::eval {
namespace {

TEST(BallModelFit, RecoversAKnownModelFromPositions) {
  const BallModel truth = test::synthetic_truth_model();
  const auto flights = test::synthetic_flights(truth, 16, 7);
  BallModelFitOptions o;
  o.position_sigma = 0.001;
  o.spin_prior = 200;
  const BallModel start;  // the dissertation's defaults
  const BallModelFitResult r = fit_ball_model(flights, start, o);
  ASSERT_TRUE(r.ok) << r.message;
  EXPECT_EQ(r.flights_used, 16);
  EXPECT_EQ(r.non_finite_residuals, 0);
  EXPECT_NEAR(r.model.k_d, truth.k_d, 0.005);
  EXPECT_NEAR(r.model.k_m, truth.k_m, 0.0005);
  EXPECT_NEAR(r.model.table_z, truth.table_z, 0.001);
  EXPECT_NEAR(r.model.restitution, truth.restitution, 0.005);
  EXPECT_NEAR(r.model.tangential, truth.tangential, 0.01);
  EXPECT_NEAR(r.model.spin_to_v, truth.spin_to_v, 0.0005);
  EXPECT_LT(r.rms_after, 0.0015);  // the noise is 1 mm
  EXPECT_GT(r.rms_before, 3 * r.rms_after);
  // The fitted model predicts the later flight better than the defaults.
  const BallModelScore before = score_ball_model(flights, start, o);
  const BallModelScore after = score_ball_model(flights, r.model, o);
  EXPECT_GE(after.scored, 10);  // a flight that bounces before the net has no observations up to the net
  EXPECT_EQ(after.scored, before.scored);
  EXPECT_LT(after.plane_time_error_s.mean, before.plane_time_error_s.mean);
  EXPECT_LT(after.plane_position_error_m.mean, 0.5 * before.plane_position_error_m.mean);
  EXPECT_LT(after.plane_position_error_m.median, 0.03);
}

TEST(BallModelFit, FrictionModelRecoversRestitutionAndFriction) {
  BallModel truth = test::synthetic_truth_model();
  truth.friction = true;
  truth.friction_mu = 0.2;
  truth.friction_restitution = 0.9;
  const auto flights = test::synthetic_flights(truth, 12, 11);
  BallModel start;
  start.friction = true;
  BallModelFitOptions o;
  o.position_sigma = 0.001;
  o.spin_prior = 200;
  const BallModelFitResult r = fit_ball_model(flights, start, o);
  ASSERT_TRUE(r.ok) << r.message;
  EXPECT_NEAR(r.model.friction_restitution, 0.9, 0.01);
  EXPECT_NEAR(r.model.friction_mu, 0.2, 0.03);
  EXPECT_NEAR(r.model.k_d, truth.k_d, 0.01);
}

TEST(BallModelFit, OffendingShapesAreSkippedWithAReasonAndResidualsStayFinite) {
  const BallModel truth = test::synthetic_truth_model();
  auto flights = test::synthetic_flights(truth, 3, 3);
  auto add = [&](std::string name, std::vector<TrackSample> s) { flights.push_back({std::move(name), std::move(s)}); };
  add("short", {flights[0].samples.begin(), flights[0].samples.begin() + 4});
  auto dup = flights[0].samples;
  dup[5].t = dup[4].t;  // a duplicated stamp: zero dt
  add("duplicated_stamp", dup);
  auto jump = flights[0].samples;
  jump[6].position.x() += 5;  // another ball (or a glitch): 500 m/s
  add("jump", jump);
  auto below = flights[0].samples;
  for (auto& s : below) s.position.z() -= 2;
  add("below_table", below);
  auto huge = flights[0].samples;
  huge[3].position.y() = 1e200;
  add("huge", huge);
  auto nan = flights[0].samples;
  nan[2].position.z() = std::nan("");
  add("non_finite", nan);
  // No bounce (the observations end before the table), a very low flight, a zero-speed point:
  // usable, and must stay finite.
  add("no_bounce", {flights[1].samples.begin(), flights[1].samples.begin() + 20});
  std::vector<TrackSample> rest;
  for (int i = 0; i < 30; ++i) rest.push_back({0.01 * i, Eigen::Vector3d(1.0, 0.0, 0.02)});
  add("at_rest_on_table", rest);
  const BallModelFitResult r = fit_ball_model(flights, BallModel{}, BallModelFitOptions{});
  ASSERT_TRUE(r.ok) << r.message;
  std::map<std::string, std::string> why;
  for (const auto& d : r.flights)
    if (!d.used) why[d.flight] = d.reason;
  EXPECT_EQ(r.flights_used, 5);
  EXPECT_NE(why["short"].find("fewer than 10"), std::string::npos) << why["short"];
  EXPECT_NE(why["duplicated_stamp"].find("not positive"), std::string::npos) << why["duplicated_stamp"];
  EXPECT_NE(why["jump"].find("implied speed"), std::string::npos) << why["jump"];
  EXPECT_NE(why["below_table"].find("below the contact height"), std::string::npos) << why["below_table"];
  EXPECT_NE(why["huge"].find("from the origin"), std::string::npos) << why["huge"];
  EXPECT_NE(why["non_finite"].find("not finite"), std::string::npos) << why["non_finite"];
  EXPECT_EQ(why.count("no_bounce"), 0u);
  EXPECT_EQ(why.count("at_rest_on_table"), 0u);
  EXPECT_EQ(r.non_finite_residuals, 0);
  const ResidualCheck c = check_fit_residuals(flights, BallModel{}, BallModelFitOptions{});
  EXPECT_GT(c.evaluated, 0u);
  EXPECT_EQ(c.non_finite, 0u);
  // Nothing usable at all: no fit, a clear message, no solve.
  const std::vector<ObservedFlight> bad(flights.end() - 5, flights.end() - 2);
  const BallModelFitResult none = fit_ball_model(bad, BallModel{}, BallModelFitOptions{});
  EXPECT_FALSE(none.ok);
  EXPECT_NE(none.message.find("no usable flight"), std::string::npos);
}

}  // namespace
}  // namespace topspin::eval
