// The table as a graph setting (settings.table): a net-less table and a frame whose surface is not
// at z = 0, read by the estimators and the predictor alike.
#include "node_test_support.h"

namespace topspin::est_test {
namespace {

// A low launcher ball from near the centre line: it crosses x = net_x 7-8 cm above the surface
// (below a net's top) and bounces on the robot's half.
domain::BallState low_ball() {
  return launch(Eigen::Vector3d(2.3, 0.0, 0.10), Eigen::Vector3d(-4.5, 0.05, 0.9), Eigen::Vector3d::Zero());
}

std::string graph(const std::string& script, const std::string& table) {
  std::string y = "settings: {clock: virtual, seed: 1" + (table.empty() ? "" : ", table: " + table) + "}\nnodes:\n";
  y += "  src: {type: test/ObservationPlayer, params: {script: " + script + "}}\n";
  y += "  est: {type: estimation/Ekf}\n";
  y += "  pred: {type: estimation/Predictor}\n";
  y += "  sink: {type: core/NullSink}\n";
  y += "edges:\n  - {from: src.observations, to: est.observations}\n";
  y += "  - {from: est.state, to: pred.state}\n  - {from: pred.trajectory, to: sink.in}\n";
  return y;
}

// The last prediction made from observations before the net (x > net_x + 0.1).
msg::PredictedTrajectory last_before_net(Captured& c, const std::vector<ScriptedObservation>& obs) {
  double t_cut = 0;
  for (const auto& o : obs)
    if (o.position.x() > 1.47) t_cut = o.t;
  msg::PredictedTrajectory last;
  for (const auto& [stamp, p] : c.of<msg::PredictedTrajectory>("pred.trajectory"))
    if (stamp.to_seconds() <= t_cut + 1e-9) last = p;
  return last;
}

TEST(TableSettings, WithoutANetALowBallIsPredictedToThePlaneInsteadOfIntoTheNet) {
  domain::TableGeometry no_net;
  no_net.net_height = 0;
  const SyntheticFlight f = synthetic_flight(low_ball(), 0.001, 21, 150.0, -1, domain::BallFlightModel(), no_net);
  ASSERT_TRUE(f.truth.reaches_plane()) << f.truth.message;
  scripts()["table_low"] = f.observations;

  Captured with_net;
  ASSERT_TRUE(run_yaml(graph("table_low", ""), &with_net).ok);
  EXPECT_EQ(last_before_net(with_net, f.observations).status, msg::PredictedTrajectory::Status::kHitsNet);

  Captured without;
  ASSERT_TRUE(run_yaml(graph("table_low", "{net_height: 0}"), &without).ok);
  const auto p = last_before_net(without, f.observations);
  ASSERT_EQ(p.status, msg::PredictedTrajectory::Status::kOk) << p.note;
  EXPECT_LT((p.hitting_point - f.truth.hit->position).norm(), 0.03);
}

TEST(TableSettings, ASurfaceBelowTheOriginIsFollowedByEstimatorAndPredictor) {
  // The same flight in a frame whose origin is the ball's centre at contact: z is 20 mm lower.
  domain::TableGeometry no_net;
  no_net.net_height = 0;
  const SyntheticFlight f = synthetic_flight(low_ball(), 0.001, 22, 150.0, -1, domain::BallFlightModel(), no_net);
  ASSERT_TRUE(f.truth.reaches_plane()) << f.truth.message;
  std::vector<ScriptedObservation> shifted = f.observations;
  for (auto& o : shifted) o.position.z() -= 0.02;
  scripts()["table_shifted"] = shifted;
  const Eigen::Vector3d truth_hit = f.truth.hit->position - Eigen::Vector3d(0, 0, 0.02);

  Captured right;
  ASSERT_TRUE(run_yaml(graph("table_shifted", "{net_height: 0, surface_z: -0.02}"), &right).ok);
  const auto p = last_before_net(right, shifted);
  ASSERT_EQ(p.status, msg::PredictedTrajectory::Status::kOk) << p.note;
  EXPECT_LT((p.hitting_point - truth_hit).norm(), 0.03);
  EXPECT_NEAR(p.bounce_point.z(), -0.02 + 0.02, 0.005);  // the ball's centre one radius above the surface

  // Told nothing, the predictor bounces the ball 20 mm too high: a worse hitting point.
  Captured wrong;
  ASSERT_TRUE(run_yaml(graph("table_shifted", "{net_height: 0}"), &wrong).ok);
  const auto q = last_before_net(wrong, shifted);
  if (q.ok()) EXPECT_GT((q.hitting_point - truth_hit).norm(), (p.hitting_point - truth_hit).norm() + 0.01);
}

TEST(TableSettings, ATableThatIsNoTableFailsValidationNamingTheNode) {
  try {
    validate_graph(parse_graph_text(graph("table_low", "{net_x: 3.5}"), "t.yaml"), registry());
    FAIL() << "validated";
  } catch (const GraphError& e) {
    EXPECT_THAT(std::string(e.what()), ::testing::HasSubstr("net_x must lie inside the table"));
    EXPECT_THAT(std::string(e.what()), ::testing::HasSubstr("node 'est' (estimation/Ekf)"));
  }
}

}  // namespace
}  // namespace topspin::est_test
