// The estimation nodes in graphs (YAML -> validate -> run): the four estimators behind the same
// ports, switched by `type:` only; flights of a rally one after another; the restart after a
// bounce and the predictor's post-bounce predictions; the Magnus spin source and the k_M tie;
// the constant spin source; the outlier filter; compute-time reporting; parameter errors.
// Flights are synthetic, from the estimators' own flight model (accuracy against a different
// physics is tested by the A/B evaluation in tests/eval).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <string>

#include <gtest/gtest.h>

#include "node_test_support.h"
#include "topspin/domain/ball_bounce.h"
#include "topspin/domain/ball_flight_id.h"
#include "topspin/domain/friction_bounce.h"

namespace topspin::est_test {
namespace {

const char* const kEstimators[] = {"estimation/Ekf", "estimation/PolyFit", "estimation/LmOptimizer",
                                   "estimation/CurveFit"};

// Truth position and velocity at time t (linear interpolation of the 0.1 ms truth samples).
domain::BallState truth_at(const domain::BallPrediction& truth, double t) {
  const auto& s = truth.samples;
  for (std::size_t j = 0; j + 1 < s.size(); ++j) {
    if (s[j + 1].t >= t) {
      const double a = (t - s[j].t) / (s[j + 1].t - s[j].t);
      domain::BallState out = s[j];
      out.t = t;
      out.position = s[j].position + a * (s[j + 1].position - s[j].position);
      out.velocity = s[j].velocity + a * (s[j + 1].velocity - s[j].velocity);
      return out;
    }
  }
  return s.back();
}

std::string chain_yaml(const std::string& type, const std::string& script, const std::string& est_params = "{}",
                       bool constant_spin = false, const std::string& spin_value = "[0, 0, 0]") {
  std::string y = "settings: {clock: virtual, seed: 1}\nnodes:\n";
  y += "  src: {type: test/ObservationPlayer, params: {script: " + script + "}}\n";
  y += "  est: {type: " + type + ", params: " + est_params + "}\n";
  y += "  pred: {type: estimation/Predictor}\n";
  y += "  sink: {type: core/NullSink}\n";
  if (constant_spin) y += "  spin: {type: estimation/ConstantSpin, params: {spin: " + spin_value + "}}\n";
  y += "edges:\n  - {from: src.observations, to: est.observations}\n";
  y += "  - {from: est.state, to: pred.state}\n  - {from: pred.trajectory, to: sink.in}\n";
  y += "  - {from: est.timing, to: sink.in}\n";
  if (constant_spin) {
    y += "  - {from: src.observations, to: spin.observations}\n";
    y += "  - {from: spin.spin, to: est.spin}\n";
  }
  return y;
}

// A scripted observation source feeding estimation/MagnusSpin alone.
std::string spin_source_yaml(const std::string& script, const std::string& spin_params) {
  return "settings: {clock: virtual, seed: 1}\nnodes:\n"
         "  src: {type: test/ObservationPlayer, params: {script: " + script + "}}\n"
         "  spin: {type: estimation/MagnusSpin, params: " + spin_params + "}\n"
         "  sink: {type: core/NullSink}\n"
         "edges:\n  - {from: src.observations, to: spin.observations}\n  - {from: spin.spin, to: sink.in}\n";
}

TEST(EstimatorNodes, FourEstimatorsBehindTheSamePortsSwitchedByTypeOnly) {
  const Eigen::Vector3d spin(0, -150, 0);  // topspin
  const SyntheticFlight f = synthetic_flight(incoming(spin), 0.002, 11);
  scripts()["switch"] = f.observations;
  ASSERT_TRUE(f.truth.reaches_plane()) << f.truth.message;
  // The last observation before the net (x > 1.37 m).
  std::size_t last_pre_net = 0;
  for (std::size_t i = 0; i < f.observations.size(); ++i)
    if (f.observations[i].position.x() > 1.37) last_pre_net = i;
  const double t_net = f.observations[last_pre_net].t;
  for (const char* type : kEstimators) {
    SCOPED_TRACE(type);
    Captured cap;
    const RunResult r = run_yaml(chain_yaml(type, "switch", "{}", true, "[0, -150, 0]"), &cap);
    ASSERT_TRUE(r.ok) << r.error;
    const auto states = cap.of<msg::BallState>("est.state");
    const auto preds = cap.of<msg::PredictedTrajectory>("pred.trajectory");
    const auto timing = cap.of<Scalar>("est.timing");
    ASSERT_EQ(states.size(), f.observations.size());  // one state per observation, same stamps
    ASSERT_EQ(preds.size(), f.observations.size());
    ASSERT_EQ(timing.size(), f.observations.size());
    for (std::size_t i = 0; i < states.size(); ++i) {
      EXPECT_EQ(states[i].first, Time::from_seconds(f.observations[i].t));
      EXPECT_TRUE(finite(states[i].second));
      EXPECT_TRUE(finite(preds[i].second));
      EXPECT_GE(timing[i].second.value, 0.0);
      EXPECT_EQ(timing[i].second.label, "est");
    }
    EXPECT_FALSE(states.front().second.valid);  // explicit "no estimate" with a reason
    EXPECT_EQ(states.front().second.invalid, msg::BallState::Invalid::kTooFewObservations) << states.front().second.note;
    EXPECT_EQ(preds.front().second.status, msg::PredictedTrajectory::Status::kNoEstimate);
    const msg::BallState& s = states[last_pre_net].second;
    ASSERT_TRUE(s.valid) << s.note;
    EXPECT_EQ(s.flight, domain::kEstimatorFlightIdBase);  // no ids: the node's own numbering
    const domain::BallState truth = truth_at(f.truth, t_net);
    EXPECT_LT((s.position - truth.position).norm(), 0.006);
    EXPECT_LT((s.velocity - truth.velocity).norm(), 0.2);
    EXPECT_TRUE(s.spin.isApprox(spin)) << s.spin.transpose();  // the constant spin source was used
    const msg::PredictedTrajectory& p = preds[last_pre_net].second;
    ASSERT_EQ(p.status, msg::PredictedTrajectory::Status::kOk) << p.note;
    // The polynomial fit ignores the spin while fitting (10 observations, biased by the
    // Magnus curvature); the model-based estimators use it.
    const bool poly = std::string(type) == "estimation/PolyFit";
    EXPECT_LT((p.hitting_point - f.truth.hit->position).norm(), poly ? 0.05 : 0.02);
    EXPECT_LT(std::abs(p.hitting_time.to_seconds() - f.truth.hit->t), poly ? 0.01 : 0.006);
    ASSERT_TRUE(p.has_bounce);
    EXPECT_LT((p.bounce_point - f.truth.bounce->before.position).head<2>().norm(), 0.02);
    EXPECT_FALSE(p.samples.empty());
    // Compute time per update in the summary.
    const Json& sum = r.summary.at("est");
    EXPECT_EQ(sum.at("updates").get<std::int64_t>(), static_cast<std::int64_t>(f.observations.size()));
    EXPECT_GT(sum.at("update_us_mean").get<double>(), 0.0);
    EXPECT_GE(sum.at("update_us_p99").get<double>(), sum.at("update_us_p50").get<double>());
    EXPECT_GT(r.summary.at("pred").at("update_us_mean").get<double>(), 0.0);
    EXPECT_GT(sum.at("estimates").get<std::int64_t>(), 50);
  }
}

TEST(EstimatorNodes, FlightsOfARallyOneAfterAnother) {
  // Two flights separated by a gap, first without flight ids, then with the source's ids.
  const SyntheticFlight a = synthetic_flight(incoming(), 0.002, 1);
  const double t2 = a.observations.back().t + 0.5;
  const SyntheticFlight b = synthetic_flight(incoming(Eigen::Vector3d(0, 80, 0), t2), 0.002, 2);
  for (int with_ids = 0; with_ids < 2; ++with_ids) {
    SCOPED_TRACE(with_ids ? "with flight ids" : "segmented by the gap");
    std::vector<ScriptedObservation> obs = a.observations;
    obs.insert(obs.end(), b.observations.begin(), b.observations.end());
    for (std::size_t i = 0; i < obs.size(); ++i) obs[i].flight = with_ids ? (i < a.observations.size() ? 7 : 8) : -1;
    scripts()["rally"] = obs;
    Captured cap;
    const RunResult r = run_yaml(chain_yaml("estimation/LmOptimizer", "rally"), &cap);
    ASSERT_TRUE(r.ok) << r.error;
    const auto states = cap.of<msg::BallState>("est.state");
    ASSERT_EQ(states.size(), obs.size());
    const std::size_t first_b = a.observations.size();
    // Without ids the node numbers the flights itself, in a range of its own that cannot clash
    // with a source's ids (ball_flight_id.h).
    const std::int64_t own = domain::kEstimatorFlightIdBase;
    EXPECT_EQ(states[first_b - 1].second.flight, with_ids ? 7 : own);
    EXPECT_EQ(states[first_b].second.flight, with_ids ? 8 : own + 1);
    EXPECT_EQ(domain::is_estimator_flight_id(states[first_b].second.flight), !with_ids);
    EXPECT_FALSE(states[first_b].second.valid);  // restarted: nothing of flight a is used
    EXPECT_TRUE(states[first_b + 5].second.valid);
    EXPECT_EQ(states[first_b + 5].second.observations, 6);
    EXPECT_EQ(r.summary.at("est").at("flights").get<std::int64_t>(), 2);
  }
}

TEST(EstimatorNodes, RestartAfterTheBounceAndPredictionsFromPostBounceStates) {
  const SyntheticFlight f = synthetic_flight(incoming(), 0.0015, 5);
  ASSERT_TRUE(f.truth.bounce.has_value());
  const double tb = f.truth.bounce->before.t;
  scripts()["bounce"] = f.observations;
  for (const char* type : kEstimators) {
    SCOPED_TRACE(type);
    Captured cap;
    const RunResult r = run_yaml(chain_yaml(type, "bounce"), &cap);
    ASSERT_TRUE(r.ok) << r.error;
    EXPECT_EQ(r.summary.at("est").at("bounces").get<std::int64_t>(), 1);
    const auto states = cap.of<msg::BallState>("est.state");
    const auto preds = cap.of<msg::PredictedTrajectory>("pred.trajectory");
    // After the contact: a few "no estimate" states (restart), then rising states.
    std::size_t first_post = 0;
    while (first_post < states.size() && states[first_post].first.to_seconds() < tb) ++first_post;
    int invalid_after = 0;
    std::size_t k = first_post;
    for (; k < states.size() && k < first_post + 10; ++k) invalid_after += !states[k].second.valid;
    EXPECT_GE(invalid_after, 1);
    const auto& last = states.back().second;
    ASSERT_TRUE(last.valid) << last.note;
    EXPECT_TRUE(last.after_bounce) << last.note;
    EXPECT_EQ(last.invalid, msg::BallState::Invalid::kNone);
    EXPECT_FALSE(states.front().second.after_bounce);
    std::size_t first_valid_post = first_post;
    while (first_valid_post < states.size() && !states[first_valid_post].second.valid) ++first_valid_post;
    ASSERT_LT(first_valid_post, states.size());
    EXPECT_GT(states[first_valid_post].second.velocity.z(), 0.5);  // rising: the segment restarted
    // Predictions from post-bounce states count the direct plane crossing as the hit, and get
    // better as the post-bounce observations accumulate.
    int post_ok = 0;
    double first_error = -1, last_error = -1;
    for (std::size_t i = first_post; i < preds.size(); ++i) {
      if (!states[i].second.valid) continue;
      EXPECT_EQ(preds[i].second.status, msg::PredictedTrajectory::Status::kOk) << preds[i].second.note;
      if (preds[i].second.ok()) {
        ++post_ok;
        last_error = (preds[i].second.hitting_point - f.truth.hit->position).norm();
        if (first_error < 0) first_error = last_error;
      }
    }
    EXPECT_LT(last_error, 0.015);
    EXPECT_LT(last_error, first_error);
    EXPECT_GE(post_ok, 5);
    EXPECT_GT(r.summary.at("pred").at("post_bounce_states").get<std::int64_t>(), 0);
  }
}

TEST(EstimatorNodes, MagnusSpinSourceFeedsEstimatorAndPredictor) {
  const Eigen::Vector3d spin(0, -150, 20);
  const SyntheticFlight f = synthetic_flight(incoming(spin), 0.001, 21);
  scripts()["magnus"] = f.observations;
  std::string y = chain_yaml("estimation/LmOptimizer", "magnus");
  y.replace(y.find("edges:"), 6,
            "  spin: {type: estimation/MagnusSpin}\nedges:\n  - {from: src.observations, to: spin.observations}\n"
            "  - {from: spin.spin, to: est.spin}\n  - {from: spin.spin, to: sink.in}");
  Captured cap;
  const RunResult r = run_yaml(y, &cap);
  ASSERT_TRUE(r.ok) << r.error;
  const auto spins = cap.of<msg::SpinEstimate>("spin.spin");
  const auto states = cap.of<msg::BallState>("est.state");
  ASSERT_EQ(spins.size(), f.observations.size());
  EXPECT_FALSE(spins.front().second.valid);  // not enough observations yet
  // Last estimate before the bounce.
  const double tb = f.truth.bounce->before.t;
  std::size_t i = 0;
  while (i + 1 < spins.size() && spins[i + 1].first.to_seconds() < tb - 0.01) ++i;
  const auto& s = spins[i].second;
  ASSERT_TRUE(s.valid) << s.note;
  EXPECT_NEAR(s.spin.y(), spin.y(), 25.0) << s.spin.transpose();
  EXPECT_NEAR(s.spin.z(), spin.z(), 25.0) << s.spin.transpose();
  EXPECT_GT(s.confidence, 0.0);
  EXPECT_LE(s.confidence, 1.0);
  ASSERT_TRUE(s.fitted_k_m.has_value());
  EXPECT_NEAR(*s.fitted_k_m, 0.00360, 5e-6);
  // The estimator used it (one observation later).
  EXPECT_TRUE(states[i + 1].second.spin.isApprox(s.spin)) << states[i + 1].second.spin.transpose() << " | "
                                                           << spins[i + 1].second.spin.transpose() << " | "
                                                           << s.spin.transpose();
  // After the bounce: the pre-bounce spin through the bounce model until a new fit.
  bool carried = false;
  for (const auto& [t, e] : spins)
    if (t.to_seconds() > tb && e.source == msg::SpinEstimate::Source::kCarriedThroughBounce) carried = e.valid;
  EXPECT_TRUE(carried);
  EXPECT_GT(r.summary.at("spin").at("carried_through_bounce").get<std::int64_t>(), 0);
  EXPECT_GT(r.summary.at("spin").at("update_us_mean").get<double>(), 0.0);
}

// The spin after a bounce: MagnusSpin puts its last pre-bounce fit through the chosen table
// contact model (bounce_model, the Predictor's parameter group), and the carried spin stands
// until a post-bounce fit is at least as confident (carry_until: confident_fit) - the first
// post-bounce fits rest on a dozen observations - or until the first one (first_fit).
TEST(EstimatorNodes, MagnusSpinCarriesItsFitThroughTheChosenBounceModelUntilAConfidentFit) {
  const Eigen::Vector3d spin(0, 150, 20);  // backspin: the two models' spins after the bounce differ by ~40 rad/s
  const SyntheticFlight f = synthetic_flight(incoming(spin), 0.001, 21);
  scripts()["carry"] = f.observations;
  ASSERT_TRUE(f.truth.bounce.has_value());
  const double tb = f.truth.bounce->before.t;
  const domain::BallState before = f.truth.bounce->before;
  const Eigen::Vector3d linear_after = domain::apply_bounce(before, domain::BounceOptions{}).spin;
  domain::FrictionBounceOptions fo;
  fo.restitution = domain::BounceOptions{}.normal_restitution;
  const Eigen::Vector3d friction_after = domain::friction_bounce(before, fo).after.spin;
  ASSERT_GT((linear_after - friction_after).norm(), 35.0) << "the two models must differ for this test to tell them apart";

  struct Run {
    Eigen::Vector3d first_carried = Eigen::Vector3d::Constant(std::nan(""));
    double carried_confidence = -1;
    int carried = 0, held_against_fit = 0, post_fits = 0;
    double lowest_post_fit_confidence = 2;
  };
  auto run = [&](const std::string& params) {
    Captured cap;
    const RunResult r = run_yaml(spin_source_yaml("carry", params), &cap);
    EXPECT_TRUE(r.ok) << r.error;
    Run out;
    for (const auto& [t, e] : cap.of<msg::SpinEstimate>("spin.spin")) {
      if (t.to_seconds() <= tb || !e.valid) continue;
      if (e.source == msg::SpinEstimate::Source::kCarriedThroughBounce) {
        if (out.carried++ == 0) {
          out.first_carried = e.spin;
          out.carried_confidence = e.confidence;
        }
        out.held_against_fit += e.fit_less_confident;
      } else {
        EXPECT_EQ(e.source, msg::SpinEstimate::Source::kMagnusFit) << e.note;
        EXPECT_FALSE(e.fit_less_confident);
        ++out.post_fits;
        out.lowest_post_fit_confidence = std::min(out.lowest_post_fit_confidence, e.confidence);
      }
    }
    return out;
  };

  const Run linear = run("{carry_until: first_fit}");
  const Run friction = run("{bounce_model: friction, carry_until: first_fit}");
  const Run confident = run("{bounce_model: friction}");  // carry_until: confident_fit is the default
  // The carried spin is the chosen model's output for the fitted spin (fit error a few rad/s).
  EXPECT_LT((linear.first_carried - linear_after).norm(), 12.0) << linear.first_carried.transpose();
  EXPECT_LT((friction.first_carried - friction_after).norm(), 12.0) << friction.first_carried.transpose();
  // first_fit: the first post-bounce fit replaces it, however uncertain.
  ASSERT_GT(friction.post_fits, 0);
  EXPECT_LT(friction.lowest_post_fit_confidence, friction.carried_confidence);
  EXPECT_EQ(friction.held_against_fit, 0);
  // confident_fit: the carried spin stands against those fits; any fit published after the
  // bounce is at least as confident as the carried spin.
  EXPECT_GT(confident.held_against_fit, 0);
  EXPECT_GT(confident.carried, friction.carried);
  if (confident.post_fits > 0) EXPECT_GE(confident.lowest_post_fit_confidence, confident.carried_confidence);
}

// fit_through_bounce: after the bounce MagnusSpin refits the pre-bounce spin with the post-bounce
// observations (the velocity after the contact, the post-bounce fit) and carries that one; the
// net-side estimates before the bounce are the same as without it.
TEST(EstimatorNodes, MagnusSpinFitsThroughTheBounceAfterEnoughPostBounceObservations) {
  const Eigen::Vector3d spin(30, 150, 20);
  const SyntheticFlight f = synthetic_flight(incoming(spin), 0.001, 23);
  scripts()["through"] = f.observations;
  ASSERT_TRUE(f.truth.bounce.has_value());
  const double tb = f.truth.bounce->before.t;
  const Eigen::Vector3d truth_after = f.truth.bounce->after.spin;
  auto run = [&](const std::string& params, const char* key) {
    Captured cap;
    const RunResult r = run_yaml(spin_source_yaml("through", params), &cap);
    EXPECT_TRUE(r.ok) << r.error;
    if (key) EXPECT_GT(r.summary.at("spin").at(key).get<std::int64_t>(), 0);
    return cap.of<msg::SpinEstimate>("spin.spin");
  };
  const auto plain = run("{}", nullptr);
  const auto through = run("{fit_through_bounce: true, through_bounce_min_observations: 6}", "fitted_through_bounce");
  ASSERT_EQ(plain.size(), through.size());
  int refitted = 0, post = 0;
  Eigen::Vector3d last_plain = Eigen::Vector3d::Zero(), last_through = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < plain.size(); ++i) {
    const auto& [t, a] = plain[i];
    const auto& b = through[i].second;
    if (t.to_seconds() <= tb) {
      EXPECT_EQ(a.spin, b.spin);  // before the bounce nothing changes
      EXPECT_EQ(a.valid, b.valid);
      continue;
    }
    ++post;
    if (b.valid && b.source == msg::SpinEstimate::Source::kCarriedThroughBounce &&
        b.note.find("refitted through the bounce") != std::string::npos) {
      ++refitted;
      last_through = b.spin;
      last_plain = a.spin;
      EXPECT_GE(b.confidence, a.confidence - 1e-12) << b.note;
    }
  }
  // From the 6th post-bounce observation on, the refit stands.
  EXPECT_GE(refitted, post - 6 - 2) << post;
  std::printf("spin after the bounce: truth (%.1f, %.1f, %.1f), carried (%.1f, %.1f, %.1f), refitted (%.1f, %.1f, %.1f)\n",
              truth_after.x(), truth_after.y(), truth_after.z(), last_plain.x(), last_plain.y(), last_plain.z(),
              last_through.x(), last_through.y(), last_through.z());
  EXPECT_LT((last_through - truth_after).norm(), (last_plain - truth_after).norm() + 3.0);
  EXPECT_LT((last_through - truth_after).norm(), 25.0);
}

// The expected spin (expect_from_flights): an approaching flight's opening segment starts with
// the mean of the recent approaching flights' opening fits, with a confidence from their spread,
// and keeps it until a fit at least as confident; flights moving away neither get nor feed it;
// fewer than 3 recorded flights give none; an opponent who varies gives a low confidence.
TEST(EstimatorNodes, MagnusSpinExpectsTheRecentFlightsOpeningSpinUntilAFitIsAsConfident) {
  struct Flight {
    std::int64_t id;
    bool approaching;
    Eigen::Vector3d spin;
  };
  auto script = [](const std::vector<Flight>& flights) {
    std::vector<ScriptedObservation> all;
    double t0 = 0.1;
    for (const Flight& f : flights) {
      // A receding flight is an incoming one mirrored at x = 1.37 m (spin (w_x, -w_y, -w_z)).
      const Eigen::Vector3d w = f.approaching ? f.spin : Eigen::Vector3d(f.spin.x(), -f.spin.y(), -f.spin.z());
      SyntheticFlight sf = synthetic_flight(incoming(w, t0), 0.002, 100 + static_cast<std::uint64_t>(f.id), 150.0, f.id);
      if (!f.approaching)
        for (auto& o : sf.observations) o.position.x() = 2.74 - o.position.x();
      all.insert(all.end(), sf.observations.begin(), sf.observations.end());
      t0 = all.back().t + 1.0;
    }
    return all;
  };
  struct Seen {
    std::map<std::int64_t, int> expected;           // per flight: published expected estimates
    std::map<std::int64_t, int> expected_before_fit;  // ... at fewer observations than a fit needs
    std::map<std::int64_t, Eigen::Vector3d> first_expected;
    std::map<std::int64_t, double> confidence;
    int fits_below_expectation = 0;  // opening-segment fits published while less confident than it
    std::int64_t counted = 0;
  };
  auto run = [&](const std::string& name, const std::vector<Flight>& flights, const std::string& params) {
    scripts()[name] = script(flights);
    Captured cap;
    const RunResult r = run_yaml(spin_source_yaml(name, params), &cap);
    EXPECT_TRUE(r.ok) << r.error;
    Seen out;
    std::map<std::int64_t, int> count;
    for (const auto& [t, e] : cap.of<msg::SpinEstimate>("spin.spin")) {
      const int n = ++count[e.flight];
      if (e.valid && e.source == msg::SpinEstimate::Source::kExpected) {
        if (out.expected[e.flight]++ == 0) {
          out.first_expected[e.flight] = e.spin;
          out.confidence[e.flight] = e.confidence;
        }
        out.expected_before_fit[e.flight] += n < 12;  // min_observations
      } else if (e.valid && e.source == msg::SpinEstimate::Source::kMagnusFit && out.confidence.count(e.flight) &&
                 e.confidence < out.confidence[e.flight]) {
        ++out.fits_below_expectation;
      }
    }
    if (r.ok && r.summary.at("spin").contains("expected_from_flights"))
      out.counted = r.summary.at("spin").at("expected_from_flights").get<std::int64_t>();
    return out;
  };
  const Eigen::Vector3d topspin(0, -150, 0), backspin(0, 150, 0);
  // Flights 1-3 (approaching, topspin) and 10 (moving away, backspin) before the test flights.
  std::vector<Flight> same = {{1, true, topspin}, {2, true, topspin}, {10, false, backspin}, {3, true, topspin},
                              {4, true, topspin}, {11, false, backspin}, {5, true, topspin}};
  const Seen s = run("expect_same", same, "{expect_from_flights: 10}");
  for (std::int64_t id : {1, 2, 3, 10, 11}) EXPECT_EQ(s.expected.count(id), 0u) << "flight " << id;
  for (std::int64_t id : {4, 5}) {
    SCOPED_TRACE(id);
    ASSERT_GT(s.expected.count(id), 0u);
    EXPECT_GT(s.expected_before_fit.at(id), 5);  // published long before the flight's own fit
    // The opening fits of the earlier flights, not the backspin of the receding ones.
    EXPECT_LT((s.first_expected.at(id) - topspin).norm(), 30.0) << s.first_expected.at(id).transpose();
    EXPECT_GT(s.confidence.at(id), 0.3);  // alike flights: a small spread
  }
  EXPECT_EQ(s.fits_below_expectation, 0);
  EXPECT_GT(s.counted, 0);

  // An opponent who varies: the same flights with alternating spins; the spread makes the
  // expectation far less confident, so the flight's own fits take over sooner.
  std::vector<Flight> varied = same;
  for (Flight& f : varied)
    if (f.approaching && f.id % 2 == 0) f.spin = backspin;
  const Seen v = run("expect_varied", varied, "{expect_from_flights: 10}");
  ASSERT_GT(v.expected.count(5), 0u);
  EXPECT_LT(v.confidence.at(5), 0.05);
  EXPECT_LT(v.expected.at(5), s.expected.at(5));

  // Off (the default): no expected spin at all.
  const Seen off = run("expect_off", same, "{}");
  EXPECT_TRUE(off.expected.empty());
  EXPECT_EQ(off.counted, 0);
}

TEST(EstimatorNodes, KmOfSpinSourceAndPredictorCancel) {
  // A spin fitted with k_M = 2 k_M0 is half the spin; a consumer with k_M0 rescales it, so the
  // Magnus acceleration (and the prediction) are those of a matched chain.
  const SyntheticFlight f = synthetic_flight(incoming(Eigen::Vector3d(0, -120, 0)), 0.002, 31);
  scripts()["km"] = f.observations;
  const double k_m0 = domain::BallFlightModel().k_m();
  std::vector<msg::PredictedTrajectory> last(2);
  std::vector<Eigen::Vector3d> raw_spin(2), used_spin(2);
  for (int mismatched = 0; mismatched < 2; ++mismatched) {
    std::string y = chain_yaml("estimation/LmOptimizer", "km");
    char km[64];
    std::snprintf(km, sizeof(km), "{ball.k_m: %.17g}", 2 * k_m0);
    const std::string spin_params = mismatched ? std::string(km) : "{}";
    y.replace(y.find("edges:"), 6,
              "  spin: {type: estimation/MagnusSpin, params: " + spin_params +
                  "}\nedges:\n  - {from: src.observations, to: spin.observations}\n"
                  "  - {from: spin.spin, to: est.spin}\n  - {from: spin.spin, to: sink.in}");
    Captured cap;
    const RunResult r = run_yaml(y, &cap);
    ASSERT_TRUE(r.ok) << r.error;
    const auto spins = cap.of<msg::SpinEstimate>("spin.spin");
    const auto states = cap.of<msg::BallState>("est.state");
    const auto preds = cap.of<msg::PredictedTrajectory>("pred.trajectory");
    const std::size_t k = 45;  // before the bounce, spin valid
    ASSERT_TRUE(spins[k - 1].second.valid);
    raw_spin[mismatched] = spins[k - 1].second.spin;
    used_spin[mismatched] = states[k].second.spin;
    last[mismatched] = preds[k].second;
  }
  EXPECT_TRUE(raw_spin[1].isApprox(0.5 * raw_spin[0], 1e-9)) << raw_spin[1].transpose() << " vs " << raw_spin[0].transpose();
  EXPECT_TRUE(used_spin[1].isApprox(used_spin[0], 1e-7)) << used_spin[1].transpose() << " vs " << used_spin[0].transpose();
  ASSERT_TRUE(last[0].ok() && last[1].ok());
  EXPECT_LT((last[0].hitting_point - last[1].hitting_point).norm(), 1e-6);
}

TEST(EstimatorNodes, OutlierFilterRemovesHandAndRandomOutliersAndFlushesShortFlights) {
  SyntheticFlight f = synthetic_flight(incoming(), 0.002, 41);
  std::vector<ScriptedObservation> obs = f.observations;
  for (int i = 0; i < 3; ++i) obs[i].position += Eigen::Vector3d(0.12, 0.05, 0.08);  // the player's hand
  obs[40].position.z() += 0.25;                                                    // a random false detection
  // A short second flight (10 observations, fewer than the start-up buffer of 20).
  const SyntheticFlight g = synthetic_flight(incoming(Eigen::Vector3d::Zero(), obs.back().t + 1.0), 0.002, 42);
  obs.insert(obs.end(), g.observations.begin(), g.observations.begin() + 10);
  scripts()["outliers"] = obs;
  const std::string y =
      "settings: {clock: virtual}\nnodes:\n  src: {type: test/ObservationPlayer, params: {script: outliers}}\n"
      "  filter: {type: estimation/OutlierFilter}\n  est: {type: estimation/PolyFit}\n  sink: {type: core/NullSink}\n"
      "edges:\n  - {from: src.observations, to: filter.observations}\n  - {from: filter.filtered, to: est.observations}\n"
      "  - {from: est.state, to: sink.in}\n";
  Captured cap;
  const RunResult r = run_yaml(y, &cap);
  ASSERT_TRUE(r.ok) << r.error;
  const auto out = cap.of<msg::BallObservation>("filter.filtered");
  EXPECT_EQ(out.size(), obs.size() - 4);
  for (std::size_t i = 1; i < out.size(); ++i) EXPECT_GT(out[i].first, out[i - 1].first);
  auto released = [&](std::size_t k) {
    for (const auto& [t, o] : out)
      if (t == Time::from_seconds(obs[k].t)) return true;
    return false;
  };
  for (std::size_t k : {0u, 1u, 2u, 40u}) EXPECT_FALSE(released(k)) << k;
  EXPECT_TRUE(released(3));
  EXPECT_TRUE(released(obs.size() - 1));  // the short flight came out by the flush timer
  EXPECT_EQ(r.summary.at("filter").at("rejected").get<std::int64_t>(), 4);
  EXPECT_EQ(r.summary.at("est").at("updates").get<std::int64_t>(), static_cast<std::int64_t>(obs.size() - 4));
}

// The short noisy arc of the closed-loop rally that gave |w| = 1401 rad/s (seed 2, flight 16; see
// tests/ball/spin_fit_test.cpp): MagnusSpin must not publish it as valid, must count it, and
// the estimator and predictor behind it must not use it.
TEST(EstimatorNodes, ImplausibleMagnusFitOfAShortRallyArcNeverGoesDownstream) {
  const double rows[][4] = {
      {18.653235763, 2.763184806083784, -0.04217719134743754, 0.27550534814893296},
      {18.660101764, 2.6625148706703268, -0.10147742723710362, 0.2779784653261084},
      {18.666612081, 2.6249011566819327, -0.10293989029517653, 0.28280410302155273},
      {18.680085000000002, 2.537825795718363, -0.09369901337966383, 0.3018366237513066},
      {18.686685945, 2.4920365266517757, -0.09748936827681347, 0.3004497998179767},
      {18.693331531000002, 2.4487246663436575, -0.09574723466336921, 0.31056910809726157},
      {18.70025799, 2.4037410994422244, -0.09451902323088876, 0.31407244688722114},
      {18.706590181000003, 2.3656160729620566, -0.09419098038115518, 0.3219595325467031},
      {18.713103012, 2.32537585924338, -0.0902420884777115, 0.3261255170633016},
      {18.720091626000002, 2.2885404214618896, -0.08938256502830803, 0.32875599662757304},
      {18.726619927, 2.244827720926053, -0.08545810904229034, 0.32782127736010064},
      {18.733545395, 2.202358626797961, -0.08424733114402376, 0.3320906319603234},
  };
  std::vector<ScriptedObservation> obs;
  for (const auto& r : rows) obs.push_back({r[0], Eigen::Vector3d(r[1], r[2], r[3]), 16});
  scripts()["rally_arc"] = obs;
  const std::string model = "ball.k_d: 0.131837, ball.k_m: 0.00259503, ball.gravity: 9.56353";
  for (const char* gate : {"", ", max_spin: 100000, max_stddev: 1e15"}) {
    SCOPED_TRACE(*gate ? "gates off" : "default gates");
    std::string y = chain_yaml("estimation/Ekf", "rally_arc", "{" + model + "}");
    y.replace(y.find("edges:"), 6,
              "  spin: {type: estimation/MagnusSpin, params: {" + model + ", spin_prior_stddev: 30" + gate +
                  "}}\nedges:\n  - {from: src.observations, to: spin.observations}\n"
                  "  - {from: spin.spin, to: est.spin}\n  - {from: spin.spin, to: pred.spin}\n"
                  "  - {from: spin.spin, to: sink.in}");
    Captured cap;
    const RunResult r = run_yaml(y, &cap);
    ASSERT_TRUE(r.ok) << r.error;
    const auto spins = cap.of<msg::SpinEstimate>("spin.spin");
    ASSERT_EQ(spins.size(), obs.size());
    const auto& last = spins.back().second;
    if (*gate) {
      // What the rally saw before the gates: a valid spin of ~1400 rad/s.
      ASSERT_TRUE(last.valid) << last.note;
      EXPECT_GT(last.spin.norm(), 1300.0);
      EXPECT_EQ(r.summary.at("spin").at("implausible").get<std::int64_t>(), 0);
      continue;
    }
    EXPECT_FALSE(last.valid);
    EXPECT_TRUE(last.implausible) << last.note;
    EXPECT_EQ(last.source, msg::SpinEstimate::Source::kNone);
    for (const auto& [t, s] : spins) EXPECT_FALSE(s.valid) << s.note;  // 11 too few, then implausible
    EXPECT_EQ(r.summary.at("spin").at("implausible").get<std::int64_t>(), 1);
    EXPECT_GE(r.summary.at("spin").at("warnings").get<std::int64_t>(), 1);
    for (const auto& [t, s] : cap.of<msg::BallState>("est.state")) EXPECT_LE(s.spin.norm(), 1000.0);
    for (const auto& [t, p] : cap.of<msg::PredictedTrajectory>("pred.trajectory")) EXPECT_LE(p.hitting_spin.norm(), 1000.0);
  }
}

// The predictor: a spin input above max_spin is ignored, an implausible state spin is replaced by
// zero, and the dribbling ball of the rally (tests/ball/ball_prediction_test.cpp) ends as
// "stops bouncing" instead of a hitting spin of -1e6 rad/s.
TEST(EstimatorNodes, PredictorNeverPublishesAnImplausibleHittingState) {
  // The rally's dribbling state (t = 8.780 s of seed 2) as 8 noise-free observations of free
  // flight (150 Hz, the rally's g), before the ball comes down again.
  std::vector<ScriptedObservation> obs;
  const Eigen::Vector3d p0(1.349067156776338, 0.4750188903252869, 0.02764088907496606);
  const Eigen::Vector3d v0(-0.07484899318145899, 0.11945645193879112, 0.14714686853138043);
  for (int k = 0; k < 8; ++k) {
    const double dt = k / 150.0;
    obs.push_back({0.1 + dt, p0 + v0 * dt + Eigen::Vector3d(0, 0, -0.5 * 9.56353 * dt * dt), -1});
  }
  scripts()["dribble"] = obs;
  std::string y = chain_yaml("estimation/Ekf", "dribble", "{default_spin: [77, -7, 0.6]}");
  y.replace(y.find("  pred: {type: estimation/Predictor}"), 36,
            "  pred: {type: estimation/Predictor, params: {plane_x: 0.3, bounce_model: friction, ball.k_d: 0.131837, "
            "ball.k_m: 0.00259503, ball.gravity: 9.56353, bounce_restitution: 0.933481, bounce_tangential: 0.775456, "
            "bounce_spin_to_v: 0.00175142, bounce_vy_to_wx: -24.6603, bounce_vx_to_wy: 16.4681, "
            "bounce_spin_keep: [0.621978, 0.906435, 1]}}");
  Captured cap;
  const RunResult r = run_yaml(y, &cap);
  ASSERT_TRUE(r.ok) << r.error;
  const auto preds = cap.of<msg::PredictedTrajectory>("pred.trajectory");
  ASSERT_EQ(preds.size(), obs.size());
  for (const auto& [t, p] : preds) {
    EXPECT_LE(p.hitting_spin.norm(), 1000.0) << p.note;
    EXPECT_LE(p.hitting_velocity.norm(), 50.0) << p.note;
    EXPECT_NE(p.status, msg::PredictedTrajectory::Status::kOk) << p.note;
  }
  EXPECT_EQ(r.summary.at("pred").at("implausible_predictions").get<std::int64_t>(), 0);  // the bounce limits stop it
  // With the bounce limits off the old cascade happens (hitting spin ~1e6 rad/s at ~6000 m/s);
  // the last line of defence, the plausibility gate on the hitting state, still publishes it as
  // no_estimate.
  std::string off = y;
  off.replace(off.find("plane_x: 0.3,"), 13, "plane_x: 0.3, min_bounce_speed: 0, max_contacts: 1000,");
  Captured cap_off;
  const RunResult r_off = run_yaml(off, &cap_off);
  ASSERT_TRUE(r_off.ok) << r_off.error;
  int implausible = 0;
  for (const auto& [t, p] : cap_off.of<msg::PredictedTrajectory>("pred.trajectory")) {
    EXPECT_LE(p.hitting_spin.norm(), 1000.0) << p.note;
    if (p.implausible) {
      ++implausible;
      EXPECT_EQ(p.status, msg::PredictedTrajectory::Status::kNoEstimate);
    }
  }
  EXPECT_GT(implausible, 0);
  EXPECT_EQ(r_off.summary.at("pred").at("implausible_predictions").get<std::int64_t>(), implausible);
}

TEST(EstimatorNodes, ParameterErrorsAreReportedByValidation) {
  scripts()["params"] = synthetic_flight(incoming(), 0.002, 51).observations;
  // Out of the declared range: refused by validation, naming the parameter.
  try {
    (void)validate_graph(parse_graph_text(chain_yaml("estimation/Ekf", "params", "{measurement_stddev: -1}"),
                                          "/tmp/p.yaml"),
                         registry());
    FAIL() << "validation accepted measurement_stddev = -1";
  } catch (const GraphError& e) {
    EXPECT_NE(std::string(e.what()).find("measurement_stddev"), std::string::npos) << e.what();
  }
  // Inconsistent with each other: refused by validation too (the node type's rule builds the
  // library estimator), naming the node and the parameters.
  try {
    (void)validate_graph(parse_graph_text(chain_yaml("estimation/PolyFit", "params", "{window: 4, min_observations: 6}"),
                                          "/tmp/p.yaml"),
                         registry());
    FAIL() << "validation accepted window 4 < min_observations 6";
  } catch (const GraphError& e) {
    EXPECT_NE(std::string(e.what()).find("node 'est' (estimation/PolyFit): PolynomialStateOptions: window must be >= "
                                         "min_observations"),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace topspin::est_test
