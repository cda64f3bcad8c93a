// LogoEvaluation: a logo method's crops scored against the truth's orientation at their stamp
// (Table 4.3 analogue): the vector angle, the geodesic distance of the pose, the visibility.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "topspin/eval/logo_evaluation.h"

namespace topspin::eval {
namespace {

constexpr double kDeg = std::numbers::pi / 180;

TEST(LogoEvaluation, ScoresEachCropAgainstTheTruthTurnedToItsStamp) {
  LogoEvaluation ev;
  // The logo faces the camera (view z points down: table -z) at t = 1 s and turns about table y.
  const Eigen::Quaterniond table_from_view(Eigen::AngleAxisd(std::numbers::pi, Eigen::Vector3d::UnitX()));
  const Eigen::Quaterniond up = Eigen::Quaterniond::Identity();  // ball +z = table +z: toward the camera above
  const Eigen::Vector3d w(0, 100, 0);
  ev.add_truth(1.0, up, w);
  // 2 ms later the logo has turned 0.2 rad about y.
  const Eigen::Quaterniond turned(Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitY()));
  const Eigen::Vector3d true_view = table_from_view.conjugate() * (turned * Eigen::Vector3d::UnitZ());
  LogoRecord exact{1.002, true, true, true_view, Eigen::Quaterniond(table_from_view.conjugate() * turned), table_from_view};
  ev.add("m", exact);
  LogoRecord off = exact;
  off.logo_view = Eigen::AngleAxisd(3 * kDeg, true_view.cross(Eigen::Vector3d::UnitX()).normalized()) * true_view;
  off.view_from_ball.reset();
  ev.add("m", off);
  LogoRecord missed = exact;
  missed.visible = false;
  ev.add("m", missed);
  LogoRecord bad_crop = exact;
  bad_crop.scorable = false;
  ev.add("m", bad_crop);
  LogoRecord no_pose = exact;
  no_pose.table_from_view.reset();
  ev.add("m", no_pose);
  LogoRecord too_late = exact;
  too_late.stamp = 1.5;  // no truth within 5 ms
  ev.add("m", too_late);

  const LogoSourceStats& s = ev.stats().at("m");
  EXPECT_EQ(s.records, 6);
  EXPECT_EQ(s.not_scorable, 1);
  EXPECT_EQ(s.unscored, 2);
  EXPECT_EQ(s.scored, 3);
  EXPECT_EQ(s.truth_visible, 3);
  EXPECT_EQ(s.both_visible, 2);
  EXPECT_NEAR(s.visibility_accuracy(), 2.0 / 3.0, 1e-12);
  ASSERT_EQ(s.vector_angle_deg.n(), 2u);
  EXPECT_NEAR(s.vector_angle_deg.values[0], 0.0, 1e-6);
  EXPECT_NEAR(s.vector_angle_deg.values[1], 3.0, 1e-6);
  ASSERT_EQ(s.geodesic_deg.n(), 1u);
  EXPECT_NEAR(s.geodesic_deg.values[0], 0.0, 1e-5);
}

}  // namespace
}  // namespace topspin::eval
