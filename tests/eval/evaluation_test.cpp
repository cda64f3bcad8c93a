// The evaluation library: truth from recorded flights (bounce by polynomial fits, crossings),
// the metrics of PredictionEvaluation (which prediction counts for a cutoff, errors, failures,
// spin classification by nearest median, compute time), the report tables and CSV files, and
// the model calibration fits (they recover the constants that generated the data).
#include <cmath>
#include <random>
#include <sstream>

#include <gtest/gtest.h>

#include "topspin/domain/ball_physics.h"
#include "topspin/domain/friction_bounce.h"
#include "topspin/eval/flight_truth.h"
#include "topspin/eval/model_calibration.h"
#include "topspin/eval/prediction_evaluation.h"
#include "topspin/eval/report_tables.h"

namespace topspin::eval {
namespace {

// A flight of the estimators' model through a bounce, sampled at 180 Hz with noise.
std::vector<TrackSample> recorded_flight(double noise, std::uint64_t seed, domain::BallPrediction* truth) {
  domain::BallState s;
  s.t = 0.0;
  s.position = Eigen::Vector3d(2.8, 0.0, 0.3);
  s.velocity = Eigen::Vector3d(-5.0, 0.1, 1.5);
  domain::PredictionOptions po;
  po.step = 1e-4;
  po.plane_x = -0.3;  // fly on past the usual plane so the flight has a later part
  po.table.length = 2.74;
  *truth = domain::predict_to_plane(domain::BallFlightModel(), s, po);
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n(0, noise);
  std::vector<TrackSample> out;
  const auto& smp = truth->samples;
  std::size_t j = 0;
  for (int k = 0;; ++k) {
    const double t = k / 180.0;
    while (j + 1 < smp.size() && smp[j + 1].t < t) ++j;
    if (j + 1 >= smp.size()) break;
    const double a = (t - smp[j].t) / (smp[j + 1].t - smp[j].t);
    out.push_back({t, smp[j].position + a * (smp[j + 1].position - smp[j].position) +
                          Eigen::Vector3d(n(rng), n(rng), n(rng))});
  }
  return out;
}

TEST(FlightTruth, BounceFromNoisySamplesAndCrossings) {
  domain::BallPrediction truth;
  const auto track = recorded_flight(0.002, 3, &truth);
  ASSERT_FALSE(truth.contacts.empty());
  const auto& c = truth.contacts.front().before;
  const MeasuredBounce b = measure_bounce(track);
  ASSERT_TRUE(b.valid);
  EXPECT_NEAR(b.t, c.t, 0.002);
  EXPECT_LT((b.point - c.position).head<2>().norm(), 0.006);
  EXPECT_NEAR(b.point.z(), 0.02, 0.006);
  EXPECT_LT(b.v_before.z(), 0);
  EXPECT_GT(b.v_after.z(), 0);
  EXPECT_GT(track[b.first_post_index].t, b.t);
  EXPECT_LT(track[b.first_post_index - 1].t, b.t);
  // Without a bounce (only the part before the contact) nothing is measured.
  std::vector<TrackSample> pre(track.begin(), track.begin() + static_cast<long>(b.first_post_index) - 2);
  EXPECT_FALSE(measure_bounce(pre).valid);
  // Crossings, exact on straight segments.
  const std::vector<TrackSample> line = {{0.0, {2.0, 0, 0.3}}, {0.1, {1.5, 0, 0.3}}, {0.2, {1.0, 0.1, 0.2}}};
  EXPECT_NEAR(*crossing_time(line, 1.37), 0.1 + 0.26 * 0.1, 1e-12);
  EXPECT_FALSE(crossing_time(line, 2.5));
  EXPECT_FALSE(crossing_time(line, 0.5));
  const auto pc = plane_crossing(line, 1.25);
  ASSERT_TRUE(pc);
  EXPECT_NEAR(pc->t, 0.15, 1e-12);
  EXPECT_TRUE(pc->position.isApprox(Eigen::Vector3d(1.25, 0.05, 0.25)));
  EXPECT_FALSE(plane_crossing(line, 1.25, 2));  // searched from index 2 on: none
}

PredictionRecord pred(double stamp, int status, Eigen::Vector3d bounce, double bt, Eigen::Vector3d hit, double ht) {
  PredictionRecord r;
  r.stamp = stamp;
  r.status = status;
  r.has_bounce = status != 1;
  r.bounce_point = bounce;
  r.bounce_time = bt;
  r.hit_point = hit;
  r.hit_time = ht;
  return r;
}

TEST(PredictionEvaluation, PicksTheLastPredictionBeforeEachCutoffAndScoresIt) {
  PredictionEvaluation ev;  // cutoffs quarter (2.055 m) and net (1.37 m)
  for (std::int64_t f = 1; f <= 2; ++f) {
    FlightTruth& t = ev.truth(f);
    t.label = f == 1 ? "topspin_low" : "backspin_high";
    t.has_bounce = true;
    t.bounce_time = 0.5;
    t.bounce_point = Eigen::Vector3d(0.6, 0.0, 0.02);
    t.has_plane = true;
    t.plane_time = 0.6;
    t.plane_point = Eigen::Vector3d(0.1, 0.0, 0.25);
    t.cutoff_times = {0.2, 0.3};
  }
  // Source a: at the quarter the last prediction is at 0.19 (10 mm, 2 ms off); at the net the
  // last real one is 0.29 (a later "no estimate" at 0.30 is skipped): 4 mm / 1 ms.
  const Eigen::Vector3d hit(0.1, 0.0, 0.25), bounce(0.6, 0.0, 0.02);
  for (std::int64_t f = 1; f <= 2; ++f) {
    ev.add_prediction("a", f, pred(0.10, 0, bounce + Eigen::Vector3d(0.1, 0, 0), 0.5, hit + Eigen::Vector3d(0, 0.1, 0), 0.6));
    ev.add_prediction("a", f, pred(0.19, 0, bounce + Eigen::Vector3d(0.01, 0, 0), 0.503, hit + Eigen::Vector3d(0, 0, 0.01), 0.602));
    ev.add_prediction("a", f, pred(0.29, 0, bounce + Eigen::Vector3d(0, 0.003, 0), 0.501, hit + Eigen::Vector3d(0, 0.004, 0), 0.599));
    ev.add_prediction("a", f, pred(0.30, 1, bounce, 0, hit, 0));
    ev.add_prediction("a", f, pred(0.40, 0, bounce, 0.5, hit, 0.6));  // after the cutoffs: unused
  }
  // Source b: flight 1 says "hits the net" at the net cutoff; flight 2 has nothing.
  ev.add_prediction("b", 1, pred(0.25, 2, bounce, 0.5, hit, 0.6));
  ev.add_timing("a", 10e-6);
  ev.add_timing("a", 30e-6);
  ev.set_source_order({"b"});
  const EvaluationResult r = ev.evaluate();
  EXPECT_EQ(r.sources, (std::vector<std::string>{"b", "a"}));
  EXPECT_EQ(r.labels, (std::vector<std::string>{"backspin_high", "topspin_low"}));  // Table 4.4 order
  const ErrorStats* q = r.find("a", "quarter");
  ASSERT_TRUE(q);
  EXPECT_EQ(q->flights, 2);
  ASSERT_EQ(q->hit_pos.n(), 2u);
  EXPECT_NEAR(q->hit_pos.mean(), 0.01, 1e-12);
  EXPECT_NEAR(q->hit_time.mean(), 0.002, 1e-12);
  EXPECT_NEAR(q->bounce_pos.mean(), 0.01, 1e-12);
  EXPECT_NEAR(q->bounce_time.mean(), 0.003, 1e-12);
  const ErrorStats* n = r.find("a", "net", "topspin_low");
  ASSERT_TRUE(n);
  EXPECT_EQ(n->flights, 1);
  EXPECT_NEAR(n->hit_pos.mean(), 0.004, 1e-12);
  EXPECT_NEAR(n->hit_time.mean(), 0.001, 1e-12);
  EXPECT_NEAR(n->bounce_pos.mean(), 0.003, 1e-12);
  const ErrorStats* b = r.find("b", "net");
  ASSERT_TRUE(b);
  EXPECT_EQ(b->flights, 2);
  EXPECT_EQ(b->no_prediction, 1);
  EXPECT_EQ(b->hit_failed, 1);
  EXPECT_EQ(b->hit_pos.n(), 0u);
  EXPECT_EQ(b->bounce_pos.n(), 1u);  // a net prediction still has its bounce point
  EXPECT_EQ(r.timing.at("a").count, 2u);
  EXPECT_NEAR(r.timing.at("a").mean_us, 20.0, 1e-9);
  // Rows: 2 sources x 2 cutoffs x 2 flights.
  EXPECT_EQ(r.rows.size(), 8u);
  std::ostringstream csv;
  write_flight_rows_csv(csv, r);
  EXPECT_NE(csv.str().find("1,topspin_low,a,net,0.3,0.29,0,0.6,0.003,0.501,0.6,0,0.5,3,1,0.1,0.004,0.25,0.599,0.1,0,0.25,0.6,4,1"),
            std::string::npos)
      << csv.str();
  // Markdown: the Table 4.6 analogue with the dissertation's figure and the goal column.
  ReportOptions ro;
  ro.display_names = {{"a", "Estimator A"}};
  const std::string md = format_markdown(r, ro);
  EXPECT_NE(md.find("| topspin_low | – / – (1 failed) | 4.0 / 1.0 | 15.0 | **no**: b |"), std::string::npos) << md;
  ro.goal_sources = {"a"};  // only source a has to beat the figure
  EXPECT_NE(format_markdown(r, ro).find("| 15.0 | yes |"), std::string::npos);
  EXPECT_NE(md.find("| Estimator A | quarter | 10.0 ± 0.0 | 3.0 ± 0.0 | 10.0 ± 0.0 | 2.0 ± 0.0 | 2 | 0 | 0 / 0 |"),
            std::string::npos)
      << md;
}

TEST(PredictionEvaluation, SpinClassificationByNearestMedian) {
  PredictionEvaluation ev;
  std::mt19937_64 rng(5);
  std::normal_distribution<double> n(0, 10);
  const Eigen::Vector3d centre[3] = {{0, -150, 0}, {0, -120, 0}, {0, 120, -20}};
  const char* labels[3] = {"topspin_high", "topspin_medium", "backspin_medium"};
  std::int64_t id = 0;
  for (int c = 0; c < 3; ++c)
    for (int k = 0; k < 20; ++k) {
      FlightTruth& t = ev.truth(++id);
      t.label = labels[c];
      t.has_bounce = true;
      t.bounce_time = 1.0;
      ev.add_spin("magnus", id, SpinRecord{0.5, centre[c] + Eigen::Vector3d(n(rng), n(rng), n(rng)), 0.9});
      ev.add_spin("magnus", id, SpinRecord{1.5, Eigen::Vector3d(0, 999, 0), 0.9});  // after the bounce: unused
    }
  ev.truth(++id).label = "topspin_high";  // a labelled flight without any spin estimate
  const EvaluationResult r = ev.evaluate();
  const auto& s = r.spin.at("magnus");
  // The two topspins 30 rad/s apart with 10 rad/s noise per axis: a few mixed up; backspin never.
  EXPECT_EQ(s.at("backspin_medium").correct, 20);
  EXPECT_GE(s.at("topspin_high").correct, 15);
  EXPECT_GE(s.at("topspin_medium").correct, 15);
  EXPECT_EQ(s.at("topspin_high").flights, 20);
  EXPECT_EQ(s.at("topspin_high").missing, 1);
  EXPECT_EQ(s.at("all").flights, 60);
  EXPECT_NEAR(s.at("topspin_high").median.y(), -150, 6);
  EXPECT_NEAR(s.at("backspin_medium").median.z(), -20, 6);
  EXPECT_EQ(r.spin_rows.size(), 60u);
  int correct = 0;
  for (const auto& row : r.spin_rows) correct += row.correct;
  EXPECT_EQ(correct, s.at("all").correct);
  const std::string md = format_markdown(r, {});
  EXPECT_NE(md.find("| backspin_medium | 100.0 % (20/20) | 84.0 % | 92.0 % | 94.0 % | 58.0 % |"), std::string::npos) << md;
}

TEST(PredictionEvaluation, SpinErrorAgainstTheTruthAtItsOwnCutoff) {
  EvaluationOptions o;
  o.spin_at = "bounce";
  o.spin_error_at = "net";
  PredictionEvaluation ev(o);
  for (std::int64_t id = 1; id <= 10; ++id) {
    FlightTruth& t = ev.truth(id);
    t.label = id % 2 ? "topspin_high" : "backspin_medium";
    t.has_bounce = true;
    t.bounce_time = 1.0;
    t.cutoff_times = {0.6, 0.8};  // quarter, net
    t.spin = Eigen::Vector3d(0, id % 2 ? -150.0 : 120.0, 0);
    // 12 rad/s off before the net, 3 rad/s off at the bounce.
    ev.add_spin("logo", id, SpinRecord{0.7, *t.spin + Eigen::Vector3d(12, 0, 0), 0.9});
    ev.add_spin("logo", id, SpinRecord{0.9, *t.spin + Eigen::Vector3d(0, 3, 0), 0.9});
  }
  const EvaluationResult r = ev.evaluate();
  const auto& all = r.spin.at("logo").at("all");
  EXPECT_EQ(all.correct, 10);
  ASSERT_EQ(all.spin_error.n(), 10u);
  EXPECT_NEAR(all.spin_error.median(), 12.0, 1e-9);  // the estimate at the net, not the bounce's
  const std::string md = format_markdown(r, {});
  EXPECT_NE(md.find("## Spin error against the truth [rad/s]"), std::string::npos) << md;
  EXPECT_NE(md.find("| all | 12.0 (12.0) |"), std::string::npos) << md;
  o.spin_error_at = "middle";
  EXPECT_THROW(o.validate(), std::invalid_argument);
}

TEST(PredictionEvaluation, BadOptionsAndOutOfOrderInput) {
  EvaluationOptions o;
  o.spin_at = "middle";
  EXPECT_THROW((void)PredictionEvaluation(o), std::invalid_argument);
  o = {};
  o.cutoffs.push_back({"net", 1.0});
  EXPECT_THROW((void)PredictionEvaluation(o), std::invalid_argument);
  PredictionEvaluation ev;
  // A late record (an older stamp after a newer one) is put in its place: the pick at the
  // quarter cutoff (0.15 s) is the 0.1 s prediction.
  ev.add_prediction("a", 1, pred(0.2, 0, {}, 0, Eigen::Vector3d(0.1, 0.2, 0.2), 0.6));
  ev.add_prediction("a", 1, pred(0.1, 0, {}, 0, Eigen::Vector3d(0.1, 0.1, 0.2), 0.6));
  FlightTruth& t = ev.truth(1);
  t.has_plane = true;
  t.plane_time = 0.6;
  t.plane_point = Eigen::Vector3d(0.1, 0.0, 0.2);
  t.cutoff_times = {0.15, 0.25};
  const EvaluationResult r = ev.evaluate();
  EXPECT_NEAR(r.find("a", "quarter")->hit_pos.mean(), 0.1, 1e-12);
  EXPECT_NEAR(r.find("a", "net")->hit_pos.mean(), 0.2, 1e-12);
  // A flight with truth but no bounce and no plane crossing is not scored.
  t.has_plane = false;
  EXPECT_TRUE(ev.evaluate().rows.empty());
}

TEST(ModelCalibration, RecoversTheFlightModelAndBothBounceModels) {
  domain::BallPhysicsOptions po;
  po.k_d_override = 0.13;
  po.k_m_override = 0.0026;
  po.gravity = 9.6;
  const domain::BallFlightModel model(po);
  std::vector<std::vector<FlightSample3>> tracks;
  for (int f = 0; f < 6; ++f) {
    domain::BallState s;
    s.velocity = Eigen::Vector3d(-5.0 - 0.3 * f, 0.2 * f - 0.5, 1.0 + 0.2 * f);
    s.spin = Eigen::Vector3d(10.0 * f, 150.0 - 50.0 * f, 30.0 - 10.0 * f);
    std::vector<FlightSample3> tr;
    for (int k = 0; k < 400; ++k) {
      tr.push_back({s.t, s.velocity, s.spin});
      s = model.integrate(s, 0.001, 1e-4);
    }
    tracks.push_back(tr);
  }
  const FlightModelFit fm = fit_flight_model(tracks);
  ASSERT_TRUE(fm.valid);
  EXPECT_NEAR(fm.k_d, 0.13, 1e-4);
  EXPECT_NEAR(fm.k_m, 0.0026, 1e-6);
  EXPECT_NEAR(fm.gravity, 9.6, 1e-3);
  EXPECT_LT(fm.rms, 1e-3);

  domain::BounceOptions bo;
  bo.tangential_x = bo.tangential_y = 0.7;
  bo.normal_restitution = 0.9;
  bo.spin_to_vx = 0.002;
  bo.spin_to_vy = -0.002;
  bo.vx_to_wy = 20;
  bo.vy_to_wx = -22;
  bo.spin_keep_x = 0.5;
  bo.spin_keep_y = 0.7;
  bo.spin_keep_z = 0.95;
  domain::FrictionBounceOptions fo;
  fo.friction = 0.22;
  fo.restitution = 0.95;
  fo.restitution_slope = 0.01;
  std::vector<Contact> linear, friction;
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int i = 0; i < 60; ++i) {
    domain::BallState b;
    b.velocity = Eigen::Vector3d(-5 + u(rng), 0.5 * u(rng), -2.5 + 0.8 * u(rng));
    b.spin = Eigen::Vector3d(30 * u(rng), 150 * u(rng), 100 * u(rng));
    const domain::BallState a = domain::apply_bounce(b, bo);
    linear.push_back({b.velocity, a.velocity, b.spin, a.spin});
    const auto fb = domain::friction_bounce(b, fo);
    friction.push_back({b.velocity, fb.after.velocity, b.spin, fb.after.spin});
  }
  const BounceModelFit bm = fit_bounce_model(linear);
  ASSERT_TRUE(bm.valid);
  EXPECT_NEAR(bm.restitution, 0.9, 1e-9);
  EXPECT_NEAR(bm.tangential, 0.7, 1e-9);
  EXPECT_NEAR(bm.spin_to_v, 0.002, 1e-9);
  EXPECT_NEAR(bm.vx_to_wy, 20, 1e-6);
  EXPECT_NEAR(bm.vy_to_wx, -22, 1e-6);
  EXPECT_TRUE(bm.spin_keep.isApprox(Eigen::Vector3d(0.5, 0.7, 0.95), 1e-9));
  EXPECT_LT(bm.rms_velocity, 1e-9);
  const FrictionFit ff = fit_friction_bounce(friction);
  ASSERT_TRUE(ff.valid);
  EXPECT_NEAR(ff.friction, 0.22, 1e-9);
  EXPECT_NEAR(ff.restitution, 0.95, 1e-9);
  EXPECT_NEAR(ff.restitution_slope, 0.01, 1e-9);
  EXPECT_GT(ff.sliding, 0);
  EXPECT_LT(ff.sliding, 60);  // both regimes occur
  EXPECT_LT(ff.rms_velocity, 1e-9);
  // The linear rows cannot describe the friction contacts: a clearly larger residual.
  EXPECT_GT(fit_bounce_model(friction).rms_velocity, 0.05);
  // Too few contacts: no fit.
  EXPECT_FALSE(fit_bounce_model(std::span<const Contact>(linear.data(), 2)).valid);
}

TEST(FrictionBounce, SlidingAndRollingRegimes) {
  domain::FrictionBounceOptions o;  // mu 0.25, e 0.93
  domain::BallState b;
  b.velocity = Eigen::Vector3d(-5.0, 0.0, -2.0);
  // No spin: slip 5 m/s; gripping would need an impulse of 0.4 * 5 = 2 > mu p = 0.25 * 1.93 * 2:
  // the ball slides and loses mu (1 + e)|vz| = 0.965 m/s, and picks up topspin (w_y < 0).
  auto r = domain::friction_bounce(b, o);
  EXPECT_TRUE(r.sliding);
  EXPECT_NEAR(r.after.velocity.x(), -5.0 + 0.965, 1e-12);
  EXPECT_NEAR(r.after.velocity.z(), 1.86, 1e-12);
  EXPECT_NEAR(r.after.spin.y(), -0.965 / (2.0 / 3.0 * 0.02), 1e-9);
  // Strong topspin (contact point nearly at rest): the ball rolls off with v_x - r w_y = 0.
  b.spin = Eigen::Vector3d(0, -200.0, 0);
  r = domain::friction_bounce(b, o);
  EXPECT_FALSE(r.sliding);
  EXPECT_NEAR(r.after.velocity.x() - 0.02 * r.after.spin.y(), 0.0, 1e-12);
  // Not approaching the table: unchanged.
  b.velocity.z() = 1.0;
  r = domain::friction_bounce(b, o);
  EXPECT_EQ(r.after.velocity, b.velocity);
  o.friction = -1;
  EXPECT_THROW(o.validate(), std::invalid_argument);
}

}  // namespace
}  // namespace topspin::eval
