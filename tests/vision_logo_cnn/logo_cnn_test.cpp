// The logo CNN library: the conditional loss (zero for a perfect prediction, blind to the pose's
// sign and to the pose of a hidden logo), the two pose representations, the quarter-turn
// augmentation against the crop's view frame convention, batched inference equal to one crop at
// a time, a tiny network that beats chance on visibility and logo position after seconds of
// training on a few hundred rendered crops, training deterministic on one thread, training
// continued from a model (train(crops, initial, ...) and `spin-train --init`), rendering
// independent of its threads, and the committed model's accuracy on fresh rendered crops.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <random>
#include <sstream>

#include <nlohmann/json.hpp>

#include "logo_cnn_test_util.h"
#include "topspin/domain/ball_logo.h"

namespace topspin::logo_cnn::test {
namespace {

constexpr double kDeg = 180.0 / std::numbers::pi;
// The tiny training run (seconds on one thread): rendered crops, epochs, batch; fresh crops of
// another seed to score it.
constexpr int kTinyCrops = 400;
constexpr int kTinyEpochs = 15;
constexpr int kTinyBatch = 16;
constexpr int kFreshCrops = 200;

Eigen::Quaterniond random_rotation(std::mt19937_64& rng) {
  std::normal_distribution<double> n;
  return Eigen::Quaterniond(n(rng), n(rng), n(rng), n(rng)).normalized();
}

std::vector<float> row(float v, const std::vector<float>& pose) {
  std::vector<float> r{v};
  r.insert(r.end(), pose.begin(), pose.end());
  return r;
}

std::vector<float> negated(std::vector<float> v) {
  for (float& x : v) x = -x;
  return v;
}

TEST(ConditionalLoss, ZeroForAPerfectPredictionAndBlindToTheSignAndToHiddenPoses) {
  std::mt19937_64 rng(3);
  for (const RotationOutput rot : {RotationOutput::kQuaternion, RotationOutput::kAxisAngle}) {
    for (const LossNorm norm : {LossNorm::kAbsolute, LossNorm::kSquared}) {
      const auto pv = pose_target(random_rotation(rng), rot), ph = pose_target(random_rotation(rng), rot);
      const std::vector<std::vector<float>> targets{row(1, pv), row(-1, ph)};
      // Perfect; the hidden logo's pose output is anything (it is not learnt).
      EXPECT_NEAR(conditional_loss({row(1, pv), row(-1, {0.3f, -2.f, 5.f, 1.f})}, targets, norm), 0.0, 1e-7);
      // The other sign of the same rotation costs nothing.
      EXPECT_NEAR(conditional_loss({row(1, negated(pv)), row(-1, ph)}, targets, norm), 0.0, 1e-7);
      EXPECT_NEAR(conditional_loss({row(1, pv), row(-1, ph)}, {row(1, negated(pv)), row(-1, negated(ph))}, norm), 0.0, 1e-7);
      // A wrong visibility costs |o_v - t_v| (or its square), averaged over the rows.
      const double miss = conditional_loss({row(0.5f, pv), row(-1, ph)}, targets, norm);
      EXPECT_NEAR(miss, (norm == LossNorm::kAbsolute ? 0.5 : 0.25) / 2, 1e-6);
      // A pose off by 0.1 in one component costs exactly that (nearer sign).
      std::vector<float> off = pv;
      off[1] += 0.1f;
      EXPECT_NEAR(conditional_loss({row(1, off), row(-1, ph)}, targets, norm),
                  (norm == LossNorm::kAbsolute ? 0.1 : 0.01) / 2, 1e-6);
      // A wrong pose of a visible logo is never free.
      EXPECT_GT(conditional_loss({row(1, ph), row(-1, ph)}, targets, norm), 0.01);
    }
  }
}

TEST(PoseRepresentation, RoundTripsAndTheNegatedOutputIsTheSameRotation) {
  std::mt19937_64 rng(5);
  for (int i = 0; i < 200; ++i) {
    const Eigen::Quaterniond q = random_rotation(rng);
    for (const RotationOutput rot : {RotationOutput::kQuaternion, RotationOutput::kAxisAngle}) {
      const auto t = pose_target(q, rot);
      ASSERT_EQ(t.size(), 4u);
      bool ok = false;
      EXPECT_LT(domain::geodesic_distance(pose_from_outputs(t.data(), rot, &ok), q), 1e-5) << to_string(rot);
      EXPECT_TRUE(ok);
      const auto n = negated(t);
      EXPECT_LT(domain::geodesic_distance(pose_from_outputs(n.data(), rot, &ok), q), 1e-5) << to_string(rot);
    }
  }
  const float zero[4] = {0, 0, 0, 0};
  bool ok = true;
  (void)pose_from_outputs(zero, RotationOutput::kQuaternion, &ok);
  EXPECT_FALSE(ok) << "a zero quaternion is no rotation";
  const float nan[4] = {NAN, 0, 0, 1};
  (void)pose_from_outputs(nan, RotationOutput::kAxisAngle, &ok);
  EXPECT_FALSE(ok);
}

// Centroid of the dark pixels (the dot) inside the ball, relative to the crop centre.
cv::Point2d dark_centroid(const cv::Mat& img) {
  double sx = 0, sy = 0, n = 0;
  const double c = (img.cols - 1) / 2.0;
  for (int y = 0; y < img.rows; ++y)
    for (int x = 0; x < img.cols; ++x) {
      const cv::Vec3b p = img.at<cv::Vec3b>(y, x);
      if (std::hypot(x - c, y - c) < 20 && p[0] + p[1] + p[2] < 200) {
        sx += x - c;
        sy += y - c;
        n += 1;
      }
    }
  return n > 0 ? cv::Point2d(sx / n, sy / n) : cv::Point2d(1e9, 1e9);
}

TEST(Augmentation, TheTurnedCropShowsTheTurnedLabel) {
  // The crop's view frame (topspin.BallCrop): a ball point at pixel offset (dx, dy) is
  // (dx / r, dy / r, -sqrt(...)). A dot drawn where the label's logo is must, after turning the
  // crop, lie where the turned label's logo is.
  std::mt19937_64 rng(9);
  const double r = 22;
  for (int i = 0; i < 12; ++i) {
    std::uniform_real_distribution<double> u(-0.6, 0.6);
    const Eigen::Vector3d logo = Eigen::Vector3d(u(rng), u(rng), -1).normalized();
    // A pose whose +z is that logo, turned about it at random.
    const Eigen::Quaterniond q = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), logo) *
                                 Eigen::Quaterniond(Eigen::AngleAxisd(u(rng) * 5, Eigen::Vector3d::UnitZ()));
    ASSERT_LT(((q * Eigen::Vector3d::UnitZ()) - logo).norm(), 1e-9);
    const cv::Mat crop = synthetic_crop(cv::Point2d(r * logo.x(), r * logo.y()), 100 + i);
    for (int k = -1; k <= 4; ++k) {
      const cv::Mat turned = turn_crop(crop, k);
      const Eigen::Vector3d expect = turn_label(q, k) * Eigen::Vector3d::UnitZ();
      const cv::Point2d seen = dark_centroid(turned);
      EXPECT_NEAR(seen.x, r * expect.x(), 1.0) << "sample " << i << ", " << k << " quarter turns";
      EXPECT_NEAR(seen.y, r * expect.y(), 1.0) << "sample " << i << ", " << k << " quarter turns";
      // Turning does not move the logo towards or away from the camera.
      EXPECT_NEAR(expect.z(), logo.z(), 1e-9);
    }
  }
}

TEST(Inference, ABatchGivesWhatEachCropGivesAlone) {
  set_torch_threads(1);
  NetworkConfig cfg = tiny_network();
  for (const RotationOutput rot : {RotationOutput::kQuaternion, RotationOutput::kAxisAngle}) {
    cfg.rotation = rot;
    const LogoCnn model(cfg, 11);
    std::vector<cv::Mat> crops;
    for (int i = 0; i < 7; ++i) crops.push_back(synthetic_crop(cv::Point2d(3 * i - 9, 10 - 2 * i), 50 + i));
    const auto batch = model.predict(crops);
    const auto raw = model.raw_outputs(crops);
    ASSERT_EQ(batch.size(), crops.size());
    for (std::size_t i = 0; i < crops.size(); ++i) {
      const auto one = model.predict({crops[i]});
      ASSERT_EQ(one.size(), 1u);
      EXPECT_NEAR(one[0].visibility, batch[i].visibility, 1e-5) << i;
      EXPECT_LT(domain::geodesic_distance(one[0].view_from_ball, batch[i].view_from_ball), 1e-4) << i;
      EXPECT_NEAR((one[0].logo_view - batch[i].logo_view).norm(), 0.0, 1e-4) << i;
      EXPECT_NEAR((batch[i].view_from_ball * Eigen::Vector3d::UnitZ() - batch[i].logo_view).norm(), 0.0, 1e-12);
      EXPECT_GE(batch[i].visibility, -1.0);
      EXPECT_LE(batch[i].visibility, 1.0);
      EXPECT_NEAR(raw[i][0], batch[i].visibility, 1e-6);
    }
    // Different crops give different outputs (the network looks at the pixels).
    EXPECT_GT(std::abs(raw[0][1] - raw[6][1]) + std::abs(raw[0][2] - raw[6][2]), 1e-5);
  }
  const LogoCnn model(tiny_network(), 1);
  EXPECT_THROW(model.predict({cv::Mat(32, 32, CV_8UC3, cv::Scalar(0))}), std::invalid_argument);
  EXPECT_THROW(model.predict({cv::Mat(64, 64, CV_8UC1, cv::Scalar(0))}), std::invalid_argument);
  EXPECT_TRUE(model.predict({}).empty());
}

TEST(NetworkConfig, JsonRoundTripAndDifferences) {
  NetworkConfig a;
  a.base_width = 12;
  a.rotation = RotationOutput::kAxisAngle;
  a.dropout = 0.25;
  a.coordinate_channels = false;
  const NetworkConfig b = NetworkConfig::from_json(a.to_json());
  EXPECT_TRUE(a.differences(b).empty());
  EXPECT_FALSE(b.coordinate_channels);
  EXPECT_EQ(b.base_width, 12);
  EXPECT_EQ(b.rotation, RotationOutput::kAxisAngle);
  EXPECT_DOUBLE_EQ(b.dropout, 0.25);
  NetworkConfig c = a;
  c.blocks_per_stage = 2;
  ASSERT_EQ(a.differences(c).size(), 1u);
  EXPECT_EQ(a.differences(c)[0], "blocks_per_stage: 1 vs 2");
  EXPECT_THROW(NetworkConfig::from_json("{\"kind\":\"topspin.LogoCnn\"}"), std::invalid_argument);
  EXPECT_THROW(NetworkConfig::from_json("[1,2]"), std::invalid_argument);
  // Another kind of model, and a field this build does not know: refused, not guessed.
  std::string other = a.to_json();
  other.replace(other.find("topspin.LogoCnn"), 15, "topspin.Other");
  EXPECT_THROW(NetworkConfig::from_json(other), std::invalid_argument);
  std::string unknown = a.to_json();
  unknown.insert(1, "\"attention_heads\":4,");
  EXPECT_THROW(NetworkConfig::from_json(unknown), std::invalid_argument);
  NetworkConfig bad;
  bad.base_width = 0;
  EXPECT_FALSE(bad.validate().empty());
  EXPECT_THROW(LogoCnn{bad}, std::invalid_argument);
  // The paper's ResNet-18 width costs ~30x the default's multiply-adds.
  NetworkConfig r18;
  r18.base_width = 64;
  r18.blocks_per_stage = 2;
  r18.fc_width = 512;
  EXPECT_GT(r18.multiply_adds(), 20 * NetworkConfig{}.multiply_adds());
}

// Mean vector angles [deg] over the crops the metric scores (truly visible, called visible) of two
// answers that know nothing of the crop: a random direction (chance), and always "the logo
// faces the camera" (0, 0, -1), the best constant answer.
struct PositionBaselines {
  double chance_deg = 0, facing_deg = 0;
};
PositionBaselines position_baselines(const LogoCnn& model, const std::vector<LabelledCrop>& crops) {
  PositionBaselines b;
  int n = 0;
  std::vector<cv::Mat> images;
  for (const auto& c : crops) images.push_back(c.image);
  const auto pred = model.predict(images);
  std::mt19937_64 rng(77);
  std::normal_distribution<double> g;
  for (std::size_t i = 0; i < crops.size(); ++i) {
    if (!(crops[i].visible && pred[i].visibility > 0)) continue;
    const Eigen::Vector3d truth = crops[i].view_from_ball * Eigen::Vector3d::UnitZ();
    b.facing_deg += domain::vector_angle(truth, -Eigen::Vector3d::UnitZ()) * kDeg;
    b.chance_deg += domain::vector_angle(truth, Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized()) * kDeg;
    ++n;
  }
  if (n) {
    b.chance_deg /= n;
    b.facing_deg /= n;
  }
  return b;
}

TEST(Training, ATinyNetworkBeatsChanceWithinSeconds) {
  set_torch_threads(1);
  const auto crops = rendered_crops(kTinyCrops, 21);
  ASSERT_EQ(crops.size(), static_cast<std::size_t>(kTinyCrops));
  TrainingConfig t;
  t.epochs = kTinyEpochs;
  t.batch = kTinyBatch;
  t.learning_rate = 3e-3;
  t.validation_fraction = 0.2;
  t.seed = 4;
  const NetworkConfig net = tiny_network();
  std::vector<EpochReport> seen;
  int batches = 0, total = 0;
  const TrainingResult a = train(
      crops, net, t, [&](const EpochReport& e) { seen.push_back(e); },
      [&](int done, int all) {
        batches = done;
        total = all;
      });
  for (const auto& e : a.history)
    std::printf("epoch %d: train loss %.4f, validation accuracy %.3f, vector angle %.2f deg\n", e.epoch, e.train_loss,
                e.validation.accuracy, e.validation.mean_vector_angle_deg);
  ASSERT_EQ(a.history.size(), static_cast<std::size_t>(t.epochs));
  ASSERT_EQ(seen.size(), a.history.size());
  EXPECT_EQ(batches, total);
  EXPECT_EQ(a.validation_crops, static_cast<int>(std::lround(0.2 * kTinyCrops)));
  EXPECT_EQ(a.train_crops + a.validation_crops, kTinyCrops);
  ASSERT_TRUE(a.history.back().validated);
  EXPECT_LT(a.history.back().train_loss, 0.8 * a.history.front().train_loss);
  // Scored on fresh crops of another seed. Chance: 0.5 for the visibility (half the random
  // orientations show the logo), a random direction for the position. A few seconds of training
  // does not yet beat the best constant answer ("facing the camera") on the position: that takes
  // thousands of steps (the committed model's test below holds the real accuracy).
  const auto fresh = rendered_crops(kFreshCrops, 22);
  const Metrics f = evaluate(a.model, fresh);
  const PositionBaselines b = position_baselines(a.model, fresh);
  std::printf("tiny network: validation %s\n  fresh crops %s\n  chance %.2f deg, facing %.2f deg\n",
              a.history.back().validation.to_json().c_str(), f.to_json().c_str(), b.chance_deg, b.facing_deg);
  EXPECT_GT(f.accuracy, 0.80);
  EXPECT_GT(f.scored, kFreshCrops / 4);
  EXPECT_GT(b.chance_deg, 75.0);
  EXPECT_LT(f.mean_vector_angle_deg, 0.75 * b.chance_deg);
  EXPECT_LT(f.mean_vector_angle_deg, b.facing_deg + 5.0);
}

// The committed model (graphs/models/logo_cnn.pt) on rendered crops of a seed it was neither
// trained nor tested on: what its record claims, with margin.
TEST(CommittedModel, HoldsItsAccuracyOnFreshRenderedCrops) {
  const std::string path = std::string(TOPSPIN_SOURCE_DIR) + "/graphs/models/logo_cnn.pt";
  if (!std::filesystem::exists(path)) GTEST_SKIP() << path << " is not there";
  set_torch_threads(1);
  const LogoCnn model = LogoCnn::load(path);
  const auto crops = rendered_crops(300, 4242);
  const Metrics m = evaluate(model, crops);
  const PositionBaselines b = position_baselines(model, crops);
  std::printf("committed model on 300 crops of seed 4242: %s\n  chance %.2f deg, facing %.2f deg\n", m.to_json().c_str(),
              b.chance_deg, b.facing_deg);
  EXPECT_GT(m.accuracy, 0.95);
  EXPECT_GT(m.scored, 100);
  EXPECT_LT(m.mean_vector_angle_deg, 5.0);
  EXPECT_LT(m.mean_vector_angle_deg, 0.15 * b.facing_deg);
  EXPECT_LT(m.mean_geodesic_deg, 20.0);
}

// Labelled synthetic crops: a dot where the logo is (no rendering, for tests of the mechanics).
std::vector<LabelledCrop> synthetic_set(int n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::vector<LabelledCrop> out;
  for (int i = 0; i < n; ++i) {
    const Eigen::Quaterniond q = random_rotation(rng);
    const Eigen::Vector3d logo = q * Eigen::Vector3d::UnitZ();
    out.push_back(LabelledCrop{synthetic_crop(cv::Point2d(22 * logo.x(), 22 * logo.y()), seed * 1000 + static_cast<std::uint64_t>(i)),
                               logo.z() < 0, q});
  }
  return out;
}

TEST(Training, IsDeterministicForASeedOnOneThread) {
  set_torch_threads(1);
  const auto crops = synthetic_set(80, 3);
  TrainingConfig t;
  t.epochs = 2;
  t.batch = 16;
  t.seed = 8;
  NetworkConfig n = tiny_network();
  n.dropout = 0.3;  // dropout draws from torch's generator: seeded as well
  std::vector<cv::Mat> probe;
  for (int i = 0; i < 6; ++i) probe.push_back(crops[static_cast<std::size_t>(i)].image);
  const auto a = train(crops, n, t).model.raw_outputs(probe);
  const auto b = train(crops, n, t).model.raw_outputs(probe);
  EXPECT_EQ(a, b);
  t.seed = 9;
  EXPECT_NE(a, train(crops, n, t).model.raw_outputs(probe));
}

// train(crops, initial, ...) continues the initial model's weights and batch-norm statistics:
// at a negligible learning rate the continued network answers as the initial one does (a new
// network does not), the result is reproducible, and the initial model itself is not changed.
TEST(Training, ContinuesACopyOfAnInitialModel) {
  set_torch_threads(1);
  const auto crops = synthetic_set(120, 5);
  TrainingConfig t;
  t.epochs = 3;
  t.batch = 16;
  t.learning_rate = 3e-3;
  t.seed = 11;
  const TrainingResult first = train(crops, tiny_network(), t);
  std::vector<cv::Mat> probe;
  for (int i = 0; i < 8; ++i) probe.push_back(crops[static_cast<std::size_t>(i)].image);
  const auto before = first.model.raw_outputs(probe);

  TrainingConfig more = t;
  more.epochs = 1;
  more.learning_rate = 1e-8;
  const TrainingResult cont = train(crops, first.model, more);
  const TrainingResult fresh = train(crops, tiny_network(), more);
  auto max_diff = [&](const std::vector<std::vector<float>>& o) {
    double d = 0;
    for (std::size_t i = 0; i < o.size(); ++i)
      for (std::size_t j = 0; j < o[i].size(); ++j) d = std::max(d, std::abs(double(o[i][j]) - before[i][j]));
    return d;
  };
  const double d_cont = max_diff(cont.model.raw_outputs(probe)), d_fresh = max_diff(fresh.model.raw_outputs(probe));
  std::printf("largest output difference from the initial model: continued %.5f, new network %.5f\n", d_cont, d_fresh);
  EXPECT_EQ(first.model.raw_outputs(probe), before);
  EXPECT_TRUE(cont.model.config().differences(first.model.config()).empty());
  EXPECT_GT(d_fresh, 0.1);
  EXPECT_LT(d_cont, 0.25 * d_fresh);
  EXPECT_NEAR(cont.history.back().validation.loss, first.history.back().validation.loss,
              0.02 * first.history.back().validation.loss);
  EXPECT_EQ(cont.model.raw_outputs(probe), train(crops, first.model, more).model.raw_outputs(probe));
}

// `spin-train --init`: refuses, before rendering, a model of another architecture than the
// command's options (naming the option, the file and the difference), and continues one of the
// same architecture, the record naming the initial model and the run that made it.
TEST(SpinTrain, InitContinuesAModelOfTheSameArchitectureAndRecordsTheChain) {
  set_torch_threads(1);
  const auto dir = temp_dir("spin_train_init");
  const std::string a = (dir / "a.pt").string(), b = (dir / "b.pt").string();
  const std::vector<std::string> tiny = {"--width", "8", "--fc", "32", "--crops", "40", "--epochs", "1",
                                         "--batch", "8", "--threads", "1", "--quiet"};
  auto run = [&](std::vector<std::string> args, std::string& err_text) {
    args.insert(args.end(), tiny.begin(), tiny.end());
    std::ostringstream out, err;
    const int rc = spin_train_command(args, out, err);
    err_text = err.str();
    return rc;
  };
  std::string err;
  ASSERT_EQ(run({"--out", a, "--seed", "3"}, err), 0) << err;
  ASSERT_EQ(run({"--out", b, "--seed", "4", "--init", a}, err), 0) << err;
  std::ifstream f(record_path_for(b));
  const nlohmann::json record = nlohmann::json::parse(f);
  ASSERT_TRUE(record.contains("init")) << record.dump();
  EXPECT_EQ(record["init"]["model"], a);
  EXPECT_EQ(record["init"]["arguments"].get<std::string>().rfind("--out " + a + " --seed 3", 0), 0u) << record["init"];
  EXPECT_TRUE(record["init"].contains("validation"));
  EXPECT_FALSE(record["init"].contains("init"));
  EXPECT_EQ(LogoCnn::load(b).config().base_width, 8);

  // The default architecture (width 16, FC 128) is not a's.
  std::ostringstream out, err2;
  const std::string c = (dir / "c.pt").string();
  EXPECT_EQ(spin_train_command({"--init", a, "--out", c, "--crops", "40", "--epochs", "1", "--quiet"}, out, err2), 2);
  EXPECT_NE(err2.str().find("--init: " + a), std::string::npos) << err2.str();
  EXPECT_NE(err2.str().find("base_width"), std::string::npos) << err2.str();
  EXPECT_FALSE(std::filesystem::exists(c));
  EXPECT_EQ(run({"--out", c, "--init", (dir / "absent.pt").string()}, err), 2);
  EXPECT_NE(err.find("absent.pt: no such model file"), std::string::npos) << err;
}

TEST(RenderedCrops, DependOnTheSeedNotOnTheThreads) {
  const auto one = render_labelled_crops(6, 31, {}, 1);
  const auto two = render_labelled_crops(6, 31, {}, 2);
  ASSERT_EQ(one.size(), 6u);
  ASSERT_EQ(two.size(), 6u);
  for (std::size_t i = 0; i < 6; ++i) {
    EXPECT_EQ(cv::norm(one[i].image, two[i].image, cv::NORM_INF), 0.0) << i;
    EXPECT_EQ(one[i].view_from_ball.coeffs(), two[i].view_from_ball.coeffs()) << i;
    EXPECT_EQ(one[i].visible, two[i].visible);
  }
  const auto other = render_labelled_crops(2, 32, {}, 1);
  EXPECT_GT(cv::norm(one[0].image, other[0].image, cv::NORM_INF), 0.0);
}

TEST(Training, RefusesBadInput) {
  std::vector<LabelledCrop> crops(10, LabelledCrop{cv::Mat(64, 64, CV_8UC3, cv::Scalar(9)), true, {}});
  crops[4].image = cv::Mat(60, 60, CV_8UC3, cv::Scalar(0));
  TrainingConfig t;
  t.epochs = 1;
  try {
    (void)train(crops, tiny_network(), t);
    FAIL() << "a crop of another size was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("crop 4"), std::string::npos) << e.what();
  }
  t.batch = 1;
  EXPECT_THROW((void)train(crops, tiny_network(), t), std::invalid_argument);
}

}  // namespace
}  // namespace topspin::logo_cnn::test
