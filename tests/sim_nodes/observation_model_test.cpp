// sim/ObservationModel in graphs: the 150 Hz exposure grid, noise per axis, timestamp jitter and
// latency against their parameters, dropout fractions (independent and bursts), hand outliers
// only after human launches, determinism, and bad input (parameters, non-finite truth).
#include <algorithm>
#include <cmath>
#include <map>

#include "sim_nodes_test_util.h"

namespace topspin::sim::test {
namespace {

// Ten ball-machine balls; the observation model with every effect off unless overridden.
const char* kGraph = R"(
settings: {clock: virtual, seed: 11, duration: 60.0}
nodes:
  world:
    type: sim/BallWorld
    params: {source: ball_machine, machine_setting: topspin_medium, balls: 10, machine_period: 1.0}
  observe:
    type: sim/ObservationModel
    params:
      noise_sigma: [0.002, 0.003, 0.004]
      dropout_probability: 0.0
      burst_start_probability: 0.0
      random_outlier_probability: 0.0
      timestamp_jitter_sigma: 0.0003
      latency_mean: 0.012
      latency_sigma: 0.002
      latency_min: 0.004
  obs: {type: test/Probe}
  truth: {type: test/Probe}
edges:
  - {from: world.truth, to: observe.truth}
  - {from: observe.observations, to: obs.in}
  - {from: observe.exposure_truth, to: truth.in}
)";

struct Frames {
  std::vector<const Delivery*> obs, truth;
};
Frames frames() {
  Frames f{from("obs", "observe.observations"), from("truth", "observe.exposure_truth")};
  EXPECT_EQ(f.obs.size(), f.truth.size());
  return f;
}

TEST(ObservationModel, RateNoiseJitterAndLatencyMatchTheirParameters) {
  const RunResult r = bench().run_text(kGraph);
  ASSERT_TRUE(r.ok) << r.error;
  const Frames f = frames();
  ASSERT_GT(f.obs.size(), 800u);  // ten flights of ~0.7 s visible at 150 Hz
  std::vector<double> ex, ey, ez, jitter, latency;
  std::map<std::int64_t, std::vector<long long>> frames_of_flight;
  for (std::size_t i = 0; i < f.obs.size(); ++i) {
    const auto& o = f.obs[i]->as<msg::BallObservation>();
    const auto& t = f.truth[i]->as<msg::BallState>();
    ASSERT_TRUE(o.position.allFinite());
    ASSERT_EQ(o.flight, t.flight);
    EXPECT_EQ(o.cameras, std::vector<std::string>{"observation_model"});
    EXPECT_FALSE(t.outlier);  // no outliers configured
    // The true exposure lies on the 150 Hz grid.
    const double k = f.truth[i]->stamp.to_seconds() * 150.0;
    EXPECT_NEAR(k, std::round(k), 1e-6);
    frames_of_flight[o.flight].push_back(std::llround(k));
    ex.push_back(o.position.x() - t.position.x());
    ey.push_back(o.position.y() - t.position.y());
    ez.push_back(o.position.z() - t.position.z());
    jitter.push_back((f.obs[i]->stamp - f.truth[i]->stamp).to_seconds());
    latency.push_back((f.obs[i]->at - f.truth[i]->stamp).to_seconds());
    // Published when the latency has passed, stamped with the exposure.
    EXPECT_EQ(f.obs[i]->at, f.truth[i]->at);
  }
  const double n = static_cast<double>(ex.size());
  // Noise: zero mean (within 4 standard errors) and the configured sigma per axis (within 8 %).
  EXPECT_LT(std::abs(mean(ex)), 4 * 0.002 / std::sqrt(n));
  EXPECT_LT(std::abs(mean(ey)), 4 * 0.003 / std::sqrt(n));
  EXPECT_LT(std::abs(mean(ez)), 4 * 0.004 / std::sqrt(n));
  EXPECT_NEAR(stddev(ex), 0.002, 0.08 * 0.002);
  EXPECT_NEAR(stddev(ey), 0.003, 0.08 * 0.003);
  EXPECT_NEAR(stddev(ez), 0.004, 0.08 * 0.004);
  EXPECT_NEAR(mean(jitter), 0.0, 4 * 0.0003 / std::sqrt(n));
  EXPECT_NEAR(stddev(jitter), 0.0003, 0.08 * 0.0003);
  EXPECT_NEAR(mean(latency), 0.012, 4 * 0.002 / std::sqrt(n));
  EXPECT_NEAR(stddev(latency), 0.002, 0.1 * 0.002);
  EXPECT_GE(*std::min_element(latency.begin(), latency.end()), 0.004 - 1e-9);
  std::cout << "noise sigma x/y/z [mm]: " << 1e3 * stddev(ex) << " " << 1e3 * stddev(ey) << " " << 1e3 * stddev(ez)
            << "; jitter sigma " << 1e3 * stddev(jitter) << " ms; latency " << 1e3 * mean(latency) << " +- "
            << 1e3 * stddev(latency) << " ms (n = " << ex.size() << ")\n";
  // No dropouts configured: within a flight every frame is there, one per 1/150 s.
  ASSERT_EQ(frames_of_flight.size(), 10u);
  for (const auto& [flight, ks] : frames_of_flight) {
    for (std::size_t i = 1; i < ks.size(); ++i) EXPECT_EQ(ks[i] - ks[i - 1], 1) << "flight " << flight;
    EXPECT_GT(ks.size(), 80u);
  }
  EXPECT_EQ(r.summary["observe"]["frames_dropped"], 0);
  EXPECT_EQ(r.summary["observe"]["late_publications"], 0);
  EXPECT_EQ(r.summary["observe"]["observations"].get<std::size_t>(), f.obs.size());
}

// Fraction of frames missing inside each flight's first..last observed frame, and the mean
// length of the runs of missing frames.
std::pair<double, double> gaps(const Frames& f) {
  std::map<std::int64_t, std::vector<long long>> ks;
  for (std::size_t i = 0; i < f.truth.size(); ++i)
    ks[f.truth[i]->as<msg::BallState>().flight].push_back(std::llround(f.truth[i]->stamp.to_seconds() * 150.0));
  long long span = 0, missing = 0, runs = 0;
  for (const auto& [flight, v] : ks) {
    span += v.back() - v.front() + 1;
    for (std::size_t i = 1; i < v.size(); ++i) {
      if (v[i] - v[i - 1] > 1) {
        missing += v[i] - v[i - 1] - 1;
        ++runs;
      }
    }
  }
  return {static_cast<double>(missing) / static_cast<double>(span),
          runs > 0 ? static_cast<double>(missing) / static_cast<double>(runs) : 0.0};
}

TEST(ObservationModel, IndependentDropoutFractionMatchesTheParameter) {
  const RunResult r = bench().run_text(kGraph, {"nodes.observe.params.dropout_probability=0.1", "nodes.world.params.balls=20",
                                         "settings.duration=120"});
  ASSERT_TRUE(r.ok) << r.error;
  const auto [fraction, run_length] = gaps(frames());
  const double frames_seen = r.summary["observe"]["frames"].get<double>();
  const double reported = r.summary["observe"]["dropout_fraction"].get<double>();
  const double se = std::sqrt(0.1 * 0.9 / frames_seen);
  std::cout << "dropout 0.1: measured " << fraction << " (reported " << reported << ", " << frames_seen
            << " frames), mean gap " << run_length << " frames\n";
  EXPECT_NEAR(fraction, 0.1, 4 * se);
  EXPECT_NEAR(reported, 0.1, 4 * se);
  EXPECT_NEAR(run_length, 1.0 / 0.9, 0.1);  // geometric runs of i.i.d. losses
}

TEST(ObservationModel, BurstDropoutsFollowTheGilbertChain) {
  // Bursts start with q = 0.02 per frame and last L = 5 frames on average: a stationary loss
  // fraction of q / (q + 1/L) = 0.0909. Measured inside flights (~130 frames each), bursts cut
  // by a flight's ends are missed, which biases both figures low (a simulation of the chain in
  // such windows gives 0.078 and 4.6 frames).
  const RunResult r = bench().run_text(kGraph, {"nodes.observe.params.burst_start_probability=0.02",
                                         "nodes.observe.params.burst_mean_length=5", "nodes.world.params.balls=60",
                                         "settings.duration=200"});
  ASSERT_TRUE(r.ok) << r.error;
  const auto [fraction, run_length] = gaps(frames());
  const double reported = r.summary["observe"]["dropout_fraction"].get<double>();
  std::cout << "bursts q 0.02, L 5: loss inside flights " << fraction << " (all frames: " << reported
            << "), mean burst " << run_length << " frames\n";
  EXPECT_NEAR(reported, 0.02 / (0.02 + 0.2), 0.02);
  EXPECT_NEAR(fraction, 0.078, 0.02);
  EXPECT_NEAR(run_length, 4.6, 1.0);
}

TEST(ObservationModel, HandOutliersOnlyInTheWindowAfterAHumanLaunch) {
  const std::vector<std::string> human = {"nodes.world.params.source=human", "nodes.world.params.drill=serve",
                                          "nodes.world.params.balls=6", "nodes.observe.params.hand_outlier_probability=1.0",
                                          "nodes.observe.params.hand_window=0.05"};
  const RunResult r = bench().run_text(kGraph, human);
  ASSERT_TRUE(r.ok) << r.error;
  const Frames f = frames();
  // Launch times: the first visible frame of each flight.
  std::map<std::int64_t, double> launch;
  int outliers = 0;
  for (std::size_t i = 0; i < f.truth.size(); ++i) {
    const auto& t = f.truth[i]->as<msg::BallState>();
    const auto& o = f.obs[i]->as<msg::BallObservation>();
    if (!launch.count(t.flight)) launch[t.flight] = f.truth[i]->stamp.to_seconds();  // first visible frame
    if (!t.outlier) continue;
    ++outliers;
    const Eigen::Vector3d off = o.position - t.position;
    EXPECT_GE(off.norm(), 0.05 - 1e-9);
    EXPECT_LE(off.norm(), 0.25 + 1e-9);
    EXPECT_GT(off.x(), 0.0);  // on the player's side
    EXPECT_LE(f.truth[i]->stamp.to_seconds() - launch[t.flight], 0.05 + 1e-9);
  }
  // Every frame of the 50 ms window (7 or 8 at 150 Hz) is the hand, for every serve.
  EXPECT_GE(outliers, 6 * 7);
  EXPECT_LE(outliers, 6 * 8);
  EXPECT_EQ(r.summary["observe"]["outliers"], outliers);
  // A ball machine has no hand.
  const RunResult m = bench().run_text(kGraph, {"nodes.observe.params.hand_outlier_probability=1.0"});
  ASSERT_TRUE(m.ok) << m.error;
  EXPECT_EQ(m.summary["observe"]["outliers"], 0);
}

TEST(ObservationModel, SameSeedSameObservationsOtherSeedOthers) {
  const std::vector<std::string> o = {"nodes.world.params.balls=3", "nodes.observe.params.dropout_probability=0.05",
                                      "nodes.observe.params.random_outlier_probability=0.01"};
  auto capture = [](const std::vector<std::string>& overrides) {
    const RunResult r = bench().run_text(kGraph, overrides);
    EXPECT_TRUE(r.ok) << r.error;
    std::vector<std::pair<std::int64_t, Eigen::Vector3d>> out;
    for (const Delivery* d : from("obs", "observe.observations"))
      out.emplace_back(d->stamp.ns, d->as<msg::BallObservation>().position);
    return out;
  };
  const auto a = capture(o);
  const auto b = capture(o);
  ASSERT_EQ(a.size(), b.size());
  ASSERT_GT(a.size(), 100u);
  for (std::size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(a[i].first, b[i].first);
    ASSERT_EQ(a[i].second, b[i].second);
  }
  // Another graph seed: other launches and other noise.
  auto o2 = o;
  o2.push_back("settings.seed=12");
  const auto c = capture(o2);
  ASSERT_FALSE(c.empty());
  EXPECT_NE(c[0].second, a[0].second);
}

// --- bad input -------------------------------------------------------------------------------

TEST(ObservationModelBadInput, NonFiniteAndOutOfRangeParametersAreRefusedAtValidation) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"nodes.observe.params.rate=.nan", "'rate' must be a finite number"},
      {"nodes.observe.params.rate=0", "'rate' = 0 is out of range"},
      {"nodes.observe.params.noise_sigma=[0.002, .inf, 0.002]", "must be a finite number"},
      {"nodes.observe.params.noise_sigma=[0.002, -0.001, 0.002]", "out of range"},
      {"nodes.observe.params.noise_sigma=[0.002]", "exactly 3 elements"},
      {"nodes.observe.params.dropout_probability=1.5", "'dropout_probability' = 1.5 is out of range"},
      {"nodes.observe.params.latency_mean=-0.01", "'latency_mean' = -0.01 is out of range"},
      {"nodes.observe.params.burst_mean_length=0.5", "'burst_mean_length' = 0.5 is out of range"},
  };
  for (const auto& [override_text, expected] : cases) {
    const std::string err = bench().validation_error(kGraph, {override_text});
    EXPECT_NE(err.find(expected), std::string::npos) << override_text << "\n" << err;
    EXPECT_NE(err.find("sim/ObservationModel"), std::string::npos) << err;
  }
  for (const auto& [override_text, expected] :
       std::vector<std::pair<std::string, std::string>>{{"nodes.observe.params.hand_offset_max=0.01", "hand_offset_max"},
                                                        {"nodes.observe.params.visible_max=[3.6, -2.0, 2.5]", "visible_min"}}) {
    const std::string err = bench().validation_error(kGraph, {override_text});  // a rule of the spec
    EXPECT_NE(err.find(expected), std::string::npos) << override_text << "\n" << err;
    EXPECT_NE(err.find("node 'observe' (sim/ObservationModel): "), std::string::npos) << err;
  }
}

// Publishes truth at 1 kHz along a straight flight; every 5th state has a NaN, every 7th is
// marked invalid.
class BadTruth final : public Node {
 public:
  static NodeSpec spec() {
    return NodeSpec("test/BadTruth", "truth with NaN").add_output(PortSpec{"truth", std::string(msg::BallState::kTypeName), ""});
  }
  void configure(NodeContext& ctx) override {
    ctx.add_timer(Duration::milliseconds(1), [this, &ctx] {
      const double t = ctx.now().to_seconds();
      if (t > 1.0) return;
      msg::BallState b;
      b.valid = true;
      b.flight = 1;
      b.position = Eigen::Vector3d(2.5 - 4.0 * t, 0.0, 0.3);
      b.velocity = Eigen::Vector3d(-4.0, 0.0, 0.0);
      ++n_;
      if (n_ % 5 == 0) b.position.z() = std::numeric_limits<double>::quiet_NaN();
      if (n_ % 7 == 0) b.valid = false;
      ctx.publish_packet("truth", make_packet(ctx.now(), b));
    });
  }

 private:
  long n_ = 0;
};

TEST(ObservationModelBadInput, NonFiniteOrInvalidTruthIsIgnoredAndNeverGivesNaN) {
  registry().add<BadTruth>();
  const std::string graph = R"(
settings: {clock: virtual, seed: 1, duration: 1.2}
nodes:
  source: {type: test/BadTruth}
  observe: {type: sim/ObservationModel, params: {dropout_probability: 0.0, burst_start_probability: 0.0}}
  obs: {type: test/Probe}
edges:
  - {from: source.truth, to: observe.truth}
  - {from: observe.observations, to: obs.in}
)";
  const RunResult r = bench().run_text(graph);
  ASSERT_TRUE(r.ok) << r.error;
  const auto obs = from("obs", "observe.observations");
  EXPECT_GT(obs.size(), 100u);  // most of the 150 frames of the second survive
  for (const Delivery* d : obs) ASSERT_TRUE(d->as<msg::BallObservation>().position.allFinite());
  // 1001 states (t = 0 .. 1 s): 200 with NaN, 143 invalid, 28 both.
  EXPECT_EQ(r.summary["observe"]["truth_ignored"], 200 + 143 - 28);
}

}  // namespace
}  // namespace topspin::sim::test
