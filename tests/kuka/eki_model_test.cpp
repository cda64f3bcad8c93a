// The PC's model of the KR C4's EKI motions (eki_motion_model.h): it reproduces the controller's
// PTP execution, its calibration recovers the controller's parameters from a logged run, and the
// stroke optimiser on it makes the predicted racket pass the hitting point with the wanted
// velocity (eki_stroke.h).
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "topspin/domain/robot_model.h"
#include "topspin/kuka/eki_motion_model.h"
#include "topspin/kuka/eki_stroke.h"

using namespace topspin::kuka;
namespace domain = topspin::domain;

namespace {

const domain::RobotModel& robot() {
  static const domain::RobotModel m(domain::kr6r900sixx_default_options());
  return m;
}

JointVector joints_at(const Eigen::Vector3d& p) {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();  // tool x (the face normal) toward the opponent
  pose.translation() = p;
  const domain::IkSolution ik = robot().inverse_nearest(pose, JointVector::Zero());
  EXPECT_TRUE(ik.ok) << ik.message;
  return ik.q;
}

EkiMotionModelOptions model_options() {
  EkiMotionModelOptions o;
  o.program.limits = robot().limits();
  return o;
}

PtpProgramTarget target(const JointVector& q, bool approximate, double velocity = 1.0) {
  PtpProgramTarget t;
  t.q = q;
  t.approximate = approximate;
  t.velocity_fraction = velocity;
  t.last_of_command = true;
  return t;
}

TEST(EkiMotionModel, StandsStillWithoutCommandsAndReachesAnExactTarget) {
  EkiMotionModel m(model_options());
  const JointVector q0 = joints_at({0.05, 0, 0.25}), q1 = joints_at({0.1, -0.3, 0.3});
  m.reset(q0, 0.0);
  m.advance_to(0.1);
  EXPECT_LT((m.last().actual - q0).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_NEAR(m.last().time_s, 0.1, 1e-12);
  m.command(0.1, {target(q1, false)});
  // Read by the first cycle 8 ms later or after: nothing moves before.
  for (const EkiModelSample& x : m.run_until(0.104)) EXPECT_FALSE(x.moving) << x.time_s;
  const std::vector<EkiModelSample> read = m.run_until(0.108);
  ASSERT_EQ(read.size(), 1u);
  EXPECT_TRUE(read[0].moving);
  m.advance_to(1.5);
  EXPECT_FALSE(m.last().moving);
  EXPECT_LT((m.last().commanded - q1).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT((m.last().actual - q1).cwiseAbs().maxCoeff(), 1e-4);  // the axes' lag settled
  EXPECT_TRUE(m.idle());
}

TEST(EkiMotionModel, ANewerCommandReadInTheSameCycleSupersedesTheOlder) {
  EkiMotionModel a(model_options()), b(model_options());
  const JointVector q0 = joints_at({0.05, 0, 0.25}), q1 = joints_at({0.1, -0.3, 0.3}), q2 = joints_at({0.2, 0.4, 0.2});
  a.reset(q0, 0);
  b.reset(q0, 0);
  a.command(0.0101, {target(q1, false)});
  a.command(0.0102, {target(q2, false)});
  b.command(0.0102, {target(q2, false)});
  a.advance_to(1.5);
  b.advance_to(1.5);
  EXPECT_LT((a.last().commanded - q2).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT((a.last().actual - b.last().actual).cwiseAbs().maxCoeff(), 1e-15);
}

// A logged run of a "controller" with other parameters than the model's defaults: random joint
// targets, approximated and exact, states every 12 ms.
void make_log(const EkiMotionModelOptions& truth, std::vector<EkiLoggedCommand>& commands, std::vector<EkiLoggedState>& states) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> x(0.05, 0.3), y(-0.5, 0.5), z(0.15, 0.4);
  std::bernoulli_distribution approx(0.6);
  const JointVector q0 = joints_at({0.05, 0, 0.25});
  double t = 0.05;
  for (int i = 0; i < 24; ++i) {
    EkiLoggedCommand c;
    c.sent_s = t;
    c.targets = {target(joints_at({x(rng), y(rng), z(rng)}), approx(rng), i % 3 == 0 ? 0.5 : 1.0)};
    commands.push_back(c);
    t += i % 2 == 0 ? 0.17 : 0.45;  // some commands arrive while the last one still runs
  }
  EkiMotionModel m(truth);
  m.reset(q0, 0.0);
  std::size_t next = 0;
  for (double s = 0.0; s < t + 0.8; s += 0.012) {
    while (next < commands.size() && commands[next].sent_s <= s) {
      m.command(commands[next].sent_s, commands[next].targets);
      ++next;
    }
    m.advance_to(s);
    states.push_back(EkiLoggedState{s, m.last().actual});
  }
}

TEST(EkiMotionModel, CalibrationRecoversTheControllersParametersFromALog) {
  EkiMotionModelOptions truth = model_options();
  truth.read_latency_s = 0.016;
  truth.program.approximation_fraction = 0.35;
  truth.program.velocity_override = 0.8;
  truth.program.acceleration_override = 0.7;
  truth.tracking.delay_cycles = 3;
  truth.tracking.natural_frequency_hz = 10.0;
  truth.tracking.damping = 0.7;
  std::vector<EkiLoggedCommand> commands;
  std::vector<EkiLoggedState> states;
  make_log(truth, commands, states);

  const EkiCalibrationResult r = calibrate_eki_model(model_options(), commands, states);
  ASSERT_TRUE(r.message.empty()) << r.message;
  EXPECT_GT(r.initial_rms_error_rad, 0.02);  // the default model is far off
  // The search is a coordinate scan, not exact: it ends near, not at, the controller's values
  // (docs/robot.md gives the figures).
  EXPECT_LT(r.rms_error_rad, 0.4 * r.initial_rms_error_rad);
  EXPECT_LT(r.rms_error_rad, 0.01);
  EXPECT_NEAR(r.options.program.approximation_fraction, 0.35, 0.03);
  EXPECT_NEAR(r.options.program.velocity_override, 0.8, 0.05);
  EXPECT_NEAR(r.options.program.acceleration_override, 0.7, 0.03);
  EXPECT_NEAR(r.options.tracking.natural_frequency_hz, 10.0, 1.5);
  // The latency matters only to the cycle that reads a command, and the pure delay trades against it.
  EXPECT_NEAR(r.options.read_latency_s + r.options.cycle_s * r.options.tracking.delay_cycles,
              truth.read_latency_s + truth.cycle_s * truth.tracking.delay_cycles, 2.01 * truth.cycle_s);
}

TEST(EkiMotionModel, CalibrationRefusesALogItCannotUse) {
  std::vector<EkiLoggedCommand> commands(1);
  commands[0].targets = {target(joints_at({0.1, 0, 0.3}), false)};
  std::vector<EkiLoggedState> states = {{0.0, JointVector::Zero()}, {-1.0, JointVector::Zero()}};
  EXPECT_NE(calibrate_eki_model(model_options(), commands, states).message.find("older"), std::string::npos);
  states = {{0.0, JointVector::Zero()}, {0.1, JointVector::Constant(NAN)}};
  EXPECT_NE(calibrate_eki_model(model_options(), commands, states).message.find("finite"), std::string::npos);
  EXPECT_FALSE(calibrate_eki_model(model_options(), {}, states).message.empty());
}

TEST(EkiStrokeOptimizer, TheStrikeOnTheModelPassesTheHittingPointWithTheWantedVelocity) {
  const EkiStrokeOptimizer opt(robot(), EkiStrokeOptimizerOptions{});
  EkiMotionModel m(model_options());
  const JointVector ready = joints_at({0.05, 0, 0.25});
  m.reset(ready, 0.0);
  StrokeRequest r;
  r.racket_pose.translation() = Eigen::Vector3d(0.12, -0.30, 0.30);
  r.racket_velocity = Eigen::Vector3d(1.2, 0.0, 0.2);
  r.hit_time_s = 0.7;
  r.time_s = 0.05;
  const std::optional<EkiStrike> st = opt.strike(r, ready, 0.03);
  ASSERT_TRUE(st.has_value());
  EXPECT_TRUE(st->preparation.approximate);
  EXPECT_FALSE(st->through.approximate);
  EXPECT_GT(st->through.velocity_percent, 5.0);
  EXPECT_LE(st->through.velocity_percent, 100.0);
  // The preparation pose first; the strike when sending it later would pass after the hit.
  m.command(r.time_s, to_program_targets({st->preparation}));
  double send = -1;
  for (double t = 0.06; t < r.hit_time_s; t += 0.004) {
    m.advance_to(t);
    StrokeRequest now = r;
    now.time_s = t;
    if (opt.pass_time(m, now, {st->through}, 0.6) >= r.hit_time_s - 0.002) {
      send = t;
      break;
    }
  }
  ASSERT_GT(send, 0.1);
  StrokeRequest now = r;
  now.time_s = send;
  const EkiStrokePlan plan = opt.plan(m, now, {st->through});
  // The unoptimised strike passes close but too slow or too fast; the optimum trades a little of
  // the position for the velocity and the face.
  EXPECT_GT(plan.initial.velocity_error_mps, 2 * plan.predicted.velocity_error_mps);
  EXPECT_LT(plan.predicted.position_error_m, 0.015);
  EXPECT_LT(plan.predicted.velocity_error_mps, 0.15);
  EXPECT_LT(plan.predicted.normal_error_rad, 0.1);
  EXPECT_FALSE(plan.predicted.collides);
  // What the optimiser predicted is what the model then does.
  EkiMotionModel check = m;
  check.command(send, to_program_targets(plan.targets));
  double best = 1e9;
  for (const EkiModelSample& s : check.run_until(r.hit_time_s + 0.1))
    best = std::min(best, (robot().tool_in_table(s.actual).translation() - r.racket_pose.translation()).norm());
  EXPECT_LT(best, plan.predicted.position_error_m + 1e-9);
}

TEST(EkiStrokeOptimizer, RefusesBadOptions) {
  EkiStrokeOptimizerOptions o;
  o.accept_normal_rad = 0;
  EXPECT_THROW(EkiStrokeOptimizer(robot(), o), std::invalid_argument);
  o = {};
  o.start_offsets_s = {{-0.1, 0.1}};
  EXPECT_THROW(EkiStrokeOptimizer(robot(), o), std::invalid_argument);
}

}  // namespace

TEST(EkiStrokeOptimizer, TheErrorAcrossTheBallsPathLeavesOutARacketEarlyOrLateAlongIt) {
  // A racket standing at p0 and a hitting point 5 cm from it: along the ball's path relative to the
  // racket the ball still meets the face (a few milliseconds off), across it the ball misses.
  const EkiStrokeOptimizer opt(robot(), EkiStrokeOptimizerOptions{});
  EkiMotionModel m(model_options());
  const JointVector q0 = joints_at({0.2, 0.0, 0.3});
  m.reset(q0, 0.0);
  const Eigen::Vector3d p0 = robot().tool_in_table(q0).translation();
  StrokeRequest r;
  r.time_s = 0.0;
  r.hit_time_s = 0.1;
  r.racket_velocity = Eigen::Vector3d(1.2, 0, 0);
  r.ball_velocity = Eigen::Vector3d(-4.8, 0, 0);  // relative path along -x
  EkiJointTarget stay;
  stay.q = q0;
  r.racket_pose.translation() = p0 + Eigen::Vector3d(0.05, 0, 0);
  EkiStrokePrediction p = opt.predict(m, r, {stay});
  EXPECT_NEAR(p.position_error_m, 0.05, 1e-6);
  EXPECT_LT(p.across_path_error_m, 1e-6);
  r.racket_pose.translation() = p0 + Eigen::Vector3d(0, 0.03, 0.04);
  p = opt.predict(m, r, {stay});
  EXPECT_NEAR(p.across_path_error_m, 0.05, 1e-6);
  // Without the ball's velocity every error counts as across.
  r.ball_velocity.setZero();
  r.racket_pose.translation() = p0 + Eigen::Vector3d(0.05, 0, 0);
  EXPECT_NEAR(opt.predict(m, r, {stay}).across_path_error_m, 0.05, 1e-6);
}

TEST(EkiStrokeOptimizer, LaterAlongTheBallsPathTheStrikeThatCameTooLateMeetsTheBall) {
  StrokeRequest r;
  r.time_s = 0.0;
  r.hit_time_s = 0.3;
  r.racket_pose.translation() = Eigen::Vector3d(0.30, -0.25, 0.20);
  r.racket_velocity = Eigen::Vector3d(1.6, 0.0, 0.0);
  r.ball_velocity = Eigen::Vector3d(-4.5, 0.3, 1.0);
  const Eigen::Vector3d g(0, 0, -9.81);
  const StrokeRequest later = later_along_ball_path(r, 0.04, g);
  EXPECT_DOUBLE_EQ(later.hit_time_s, 0.34);
  EXPECT_LT((later.racket_pose.translation() - (r.racket_pose.translation() + 0.04 * r.ball_velocity + 0.5 * 0.04 * 0.04 * g)).norm(), 1e-12);
  EXPECT_LT((later.ball_velocity - (r.ball_velocity + 0.04 * g)).norm(), 1e-12);
  EXPECT_TRUE(later.racket_pose.linear().isApprox(r.racket_pose.linear()));
  EXPECT_EQ(later.racket_velocity, r.racket_velocity);
  // From the ready pose with 0.3 s left the strike cannot pass the far point in time; 40 ms later
  // along the ball's path (nearer the robot) the model's racket meets the ball.
  const EkiStrokeOptimizer opt(robot(), EkiStrokeOptimizerOptions{});
  EkiMotionModel m(model_options());
  const JointVector ready = joints_at({0.05, 0, 0.25});
  m.reset(ready, 0.0);
  auto best = [&](const StrokeRequest& q) {
    const std::optional<EkiStrike> st = opt.strike(q, ready, 0.03);
    EXPECT_TRUE(st.has_value());
    if (!st) return EkiStrokePrediction{};
    const EkiStrokePlan plan = opt.plan(m, q, {st->through});
    return opt.score(plan.predicted) < opt.score(plan.initial) ? plan.predicted : plan.initial;
  };
  const EkiStrokePrediction now = best(r), then = best(later);
  std::printf("across the ball's path: at the point %.3f m, 40 ms later %.3f m\n", now.across_path_error_m, then.across_path_error_m);
  EXPECT_GT(now.across_path_error_m, 0.07);
  EXPECT_LT(then.across_path_error_m, 0.5 * now.across_path_error_m);
}
