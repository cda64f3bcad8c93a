// Spin benefit: per flight observed past its bounce, the hitting-point error predicted from the
// pre-net state with the fitted spin against zero spin. Synthetic flights of the estimators' own
// model with strong topspin: the chain given the true spin must be counted as helping, a chain
// given the opposite spin as hurting, and flights without a post-bounce part must not count.
#include <cmath>
#include <sstream>

#include <gtest/gtest.h>

#include "topspin/domain/ball_prediction.h"
#include "topspin/eval/prediction_evaluation.h"
#include "topspin/eval/spin_benefit.h"

namespace topspin::eval {
namespace {

domain::PredictionOptions options() {
  domain::PredictionOptions po;
  po.step = 1e-4;
  return po;
}

// The flight's state when it crosses x (flying toward -x), from the recorded samples.
domain::BallState state_at_x(const domain::BallPrediction& p, double x) {
  for (std::size_t i = 1; i < p.samples.size(); ++i)
    if (p.samples[i - 1].position.x() >= x && p.samples[i].position.x() < x) return p.samples[i];
  ADD_FAILURE() << "the flight does not cross x = " << x;
  return p.samples.back();
}

PredictionRecord record_from(const domain::BallState& start, const Eigen::Vector3d& spin) {
  domain::BallState s = start;
  s.spin = spin;
  const domain::BallPrediction p = domain::predict_to_plane(domain::BallFlightModel(), s, options());
  PredictionRecord r;
  r.stamp = start.t;
  r.status = p.reaches_plane() ? 0 : 3;
  r.has_bounce = p.bounce.has_value();
  if (p.bounce) {
    r.bounce_point = p.bounce->before.position;
    r.bounce_time = p.bounce->before.t;
  }
  if (p.hit) {
    r.hit_point = p.hit->position;
    r.hit_time = p.hit->t;
  }
  return r;
}

TEST(SpinBenefit, TheTrueSpinHelpsTheOppositeSpinHurts) {
  PredictionEvaluation ev;  // cutoffs quarter and net
  const double spins[] = {150.0, -120.0, 180.0};  // rad/s about y: topspin > 0 for a ball flying toward -x
  for (int f = 0; f < 3; ++f) {
    domain::BallState s;
    s.position = Eigen::Vector3d(2.9, 0.05 * f, 0.3);
    s.velocity = Eigen::Vector3d(-5.0, 0.1, 2.0);
    s.spin = Eigen::Vector3d(0, spins[f], 0);
    const domain::BallPrediction truth = domain::predict_to_plane(domain::BallFlightModel(), s, options());
    ASSERT_TRUE(truth.reaches_plane()) << truth.message;
    FlightTruth& t = ev.truth(f);
    t.label = spins[f] > 0 ? "topspin" : "backspin";
    t.has_bounce = true;
    t.bounce_time = truth.bounce->before.t;
    t.bounce_point = truth.bounce->before.position;
    // Flight 2 is not observed past its bounce: it must not count.
    t.has_plane = f != 2;
    t.plane_time = truth.hit->t;
    t.plane_point = truth.hit->position;
    const domain::BallState at_quarter = state_at_x(truth, 2.055), at_net = state_at_x(truth, 1.37);
    t.cutoff_times = {at_quarter.t, at_net.t};
    for (const auto& st : {at_quarter, at_net}) {
      ev.add_prediction("with", f, record_from(st, st.spin));
      ev.add_prediction("without", f, record_from(st, Eigen::Vector3d::Zero()));
      ev.add_prediction("opposite", f, record_from(st, -st.spin));
    }
  }
  const EvaluationResult r = ev.evaluate();
  const SpinBenefit b = evaluate_spin_benefit(r, {{"with", "without"}, {"opposite", "without"}});
  ASSERT_EQ(b.rows.size(), 2u * 2u * 2u);  // 2 pairs x 2 cutoffs x 2 flights past their bounce
  for (const auto& row : b.rows) {
    EXPECT_NE(row.flight, 2);
    if (row.with_source == "with") {
      EXPECT_EQ(row.verdict, 1) << row.flight << " " << row.cutoff;
      EXPECT_LT(row.with_error, 1e-3);     // the model's own spin: the true hitting point
      EXPECT_GT(row.without_error, 0.005);  // 120-180 rad/s move the hitting point by millimetres to centimetres
    } else {
      EXPECT_EQ(row.verdict, -1) << row.flight << " " << row.cutoff;
      EXPECT_GT(row.with_error, row.without_error);
    }
  }
  const SpinBenefitStats& all = b.stats.at("with").at("net").at("all");
  EXPECT_EQ(all.flights, 2);
  EXPECT_EQ(all.helps, 2);
  EXPECT_EQ(all.hurts, 0);
  EXPECT_LT(all.delta.mean(), -0.005);
  const SpinBenefitStats& top = b.stats.at("opposite").at("net").at("topspin");
  EXPECT_EQ(top.flights, 1);
  EXPECT_EQ(top.hurts, 1);
  EXPECT_EQ(b.stats.at("opposite").at("net").at("all").hurts, 2);

  std::ostringstream csv;
  write_spin_benefit_csv(csv, b);
  const std::string text = csv.str();
  EXPECT_EQ(text.rfind("flight,label,cutoff,with_source,without_source,with_hit_error_m", 0), 0u);
  EXPECT_NE(text.find(",with,without,"), std::string::npos);
  EXPECT_NE(text.find(",helps\n"), std::string::npos);
  EXPECT_NE(text.find(",hurts\n"), std::string::npos);
  EXPECT_EQ(std::count(text.begin(), text.end(), '\n'), 1 + 8);
  EXPECT_THROW(evaluate_spin_benefit(r, {{"with", "without"}}, -1.0), std::invalid_argument);
}

// A chain that gives no hitting point is counted as failed, not compared.
TEST(SpinBenefit, AChainWithoutAHittingPointIsCountedAsFailed) {
  PredictionEvaluation ev;
  FlightTruth& t = ev.truth(1);
  t.label = "x";
  t.has_bounce = true;
  t.bounce_time = 0.5;
  t.bounce_point = Eigen::Vector3d(0.6, 0, 0.02);
  t.has_plane = true;
  t.plane_time = 0.6;
  t.plane_point = Eigen::Vector3d(0.1, 0, 0.25);
  t.cutoff_times = {0.2, 0.3};
  PredictionRecord ok;
  ok.stamp = 0.25;
  ok.status = 0;
  ok.hit_point = Eigen::Vector3d(0.1, 0.01, 0.25);
  ok.hit_time = 0.6;
  PredictionRecord net = ok;
  net.status = 2;  // hits the net
  ev.add_prediction("with", 1, net);
  ev.add_prediction("without", 1, ok);
  const SpinBenefit b = evaluate_spin_benefit(ev.evaluate(), {{"with", "without"}});
  EXPECT_TRUE(b.rows.empty());
  const SpinBenefitStats& s = b.stats.at("with").at("net").at("all");
  EXPECT_EQ(s.flights, 0);
  EXPECT_EQ(s.failed_with, 1);
  EXPECT_EQ(s.failed_without, 0);
}

}  // namespace
}  // namespace topspin::eval
