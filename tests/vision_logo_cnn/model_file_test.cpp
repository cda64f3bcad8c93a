// The logo CNN's model file: a save/load round trip keeps the architecture, the weights (the same
// outputs bit for bit) and the training record; files of another architecture, damaged files
// and libtorch archives that are not logo CNN models are refused with an error naming the file
// and what is wrong. The foreign archives are written here with libtorch itself, as another
// program would write them.
#include <torch/torch.h>

#include <gtest/gtest.h>

#include <fstream>
#include <iterator>

#include "logo_cnn_test_util.h"

namespace topspin::logo_cnn::test {
namespace {

std::vector<cv::Mat> probe_crops() {
  std::vector<cv::Mat> crops;
  for (int i = 0; i < 4; ++i) crops.push_back(synthetic_crop(cv::Point2d(4 * i - 6, 3 - 2 * i), 70 + i));
  return crops;
}

// The error text of loading `path` ("" if it loads).
std::string load_error(const std::string& path, const NetworkConfig* expected = nullptr) {
  try {
    (void)LogoCnn::load(path, expected);
  } catch (const ModelFileError& e) {
    return e.what();
  }
  return "";
}

std::string bytes_of(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(f), {});
}

void write_bytes(const std::string& path, const std::string& bytes) {
  std::ofstream f(path, std::ios::binary);
  f << bytes;
}

TEST(ModelFile, RoundTripKeepsArchitectureWeightsAndRecord) {
  set_torch_threads(1);
  const auto dir = temp_dir("round_trip");
  for (const RotationOutput rot : {RotationOutput::kQuaternion, RotationOutput::kAxisAngle}) {
    NetworkConfig cfg = tiny_network();
    cfg.rotation = rot;
    cfg.fc_width = 24;
    const LogoCnn model(cfg, 17);
    const std::string path = (dir / (std::string(to_string(rot)) + ".pt")).string();
    model.save(path, R"({"note":"round trip"})");
    ASSERT_TRUE(std::filesystem::exists(path));
    EXPECT_FALSE(std::filesystem::exists(path + ".partial"));
    const LogoCnn back = LogoCnn::load(path, &cfg);
    EXPECT_TRUE(back.config().differences(cfg).empty());
    EXPECT_EQ(back.training_json(), R"({"note":"round trip"})");
    EXPECT_EQ(back.parameter_count(), model.parameter_count());
    EXPECT_EQ(back.raw_outputs(probe_crops()), model.raw_outputs(probe_crops()));
    // Another seed's network is another network: the comparison above is not trivial.
    EXPECT_NE(LogoCnn(cfg, 18).raw_outputs(probe_crops()), model.raw_outputs(probe_crops()));
  }
  // A training record must be JSON; a folder that does not exist cannot be written.
  const LogoCnn model(tiny_network(), 1);
  EXPECT_THROW(model.save((dir / "x.pt").string(), "not json"), ModelFileError);
  EXPECT_THROW(model.save((dir / "missing_folder" / "x.pt").string()), ModelFileError);
}

TEST(ModelFile, AnotherArchitectureThanExpectedIsRefusedNamingFileAndDifference) {
  const auto dir = temp_dir("expected");
  const std::string path = (dir / "narrow.pt").string();
  LogoCnn(tiny_network(), 1).save(path);
  NetworkConfig wide = tiny_network();
  wide.base_width = 16;
  wide.rotation = RotationOutput::kAxisAngle;
  const std::string e = load_error(path, &wide);
  EXPECT_NE(e.find(path), std::string::npos) << e;
  EXPECT_NE(e.find("base_width: 16 vs 8"), std::string::npos) << e;
  EXPECT_NE(e.find("rotation: axis_angle vs quaternion"), std::string::npos) << e;
}

// A file whose stored architecture says one network and whose tensors are another's.
TEST(ModelFile, TensorsThatDoNotFitTheStoredArchitectureAreRefused) {
  const auto dir = temp_dir("mismatch");
  const std::string narrow = (dir / "narrow.pt").string();
  LogoCnn(tiny_network(), 1).save(narrow);
  torch::serialize::InputArchive in;
  in.load_from(narrow);
  c10::IValue format, state;
  in.read("topspin_logo_cnn/format", format);
  in.read("net", state);
  NetworkConfig wide = tiny_network();
  wide.base_width = 16;
  torch::serialize::OutputArchive out;
  out.write("topspin_logo_cnn/format", format);
  out.write("topspin_logo_cnn/config", c10::IValue(wide.to_json()));
  out.write("net", state);
  const std::string forged = (dir / "forged.pt").string();
  out.save_to(forged);
  const std::string e = load_error(forged);
  EXPECT_NE(e.find(forged), std::string::npos) << e;
  EXPECT_NE(e.find("shape"), std::string::npos) << e;
  EXPECT_NE(e.find("'stem.weight' has shape [8, 5, 3, 3]"), std::string::npos) << e;  // width 8 in the file (B, G, R, x, y)
  EXPECT_NE(e.find("needs [16, 5, 3, 3]"), std::string::npos) << e;                   // what width 16 needs

  // A tensor missing, and one too many.
  auto dict = state.toGenericDict().copy();
  ASSERT_EQ(dict.erase("head.bias"), 1u);
  torch::serialize::OutputArchive missing;
  missing.write("topspin_logo_cnn/format", format);
  missing.write("topspin_logo_cnn/config", c10::IValue(tiny_network().to_json()));
  missing.write("net", c10::IValue(dict));
  const std::string missing_path = (dir / "missing.pt").string();
  missing.save_to(missing_path);
  EXPECT_NE(load_error(missing_path).find("'head.bias'"), std::string::npos) << load_error(missing_path);
  dict.insert("extra.weight", torch::zeros({2}));
  dict.insert("head.bias", torch::zeros({5}));
  torch::serialize::OutputArchive extra;
  extra.write("topspin_logo_cnn/format", format);
  extra.write("topspin_logo_cnn/config", c10::IValue(tiny_network().to_json()));
  extra.write("net", c10::IValue(dict));
  const std::string extra_path = (dir / "extra.pt").string();
  extra.save_to(extra_path);
  EXPECT_NE(load_error(extra_path).find("'extra.weight'"), std::string::npos) << load_error(extra_path);
}

TEST(ModelFile, DamagedAndForeignFilesAreRefusedNamingTheFile) {
  const auto dir = temp_dir("damaged");
  const std::string good = (dir / "good.pt").string();
  LogoCnn(tiny_network(), 1).save(good);
  const std::string bytes = bytes_of(good);
  ASSERT_GT(bytes.size(), 1000u);

  const std::string truncated = (dir / "truncated.pt").string();
  write_bytes(truncated, bytes.substr(0, bytes.size() / 2));
  std::string e = load_error(truncated);
  EXPECT_NE(e.find(truncated), std::string::npos) << e;
  EXPECT_NE(e.find("corrupt"), std::string::npos) << e;

  const std::string garbage = (dir / "garbage.pt").string();
  write_bytes(garbage, "this is not a model file\n");
  e = load_error(garbage);
  EXPECT_NE(e.find(garbage), std::string::npos) << e;

  // A libtorch archive of something else (a policy file, say).
  torch::serialize::OutputArchive other;
  other.write("weights", torch::ones({3, 3}));
  const std::string foreign = (dir / "foreign.pt").string();
  other.save_to(foreign);
  e = load_error(foreign);
  EXPECT_NE(e.find(foreign), std::string::npos) << e;
  EXPECT_NE(e.find("not a logo CNN model file"), std::string::npos) << e;

  // A newer format version.
  torch::serialize::OutputArchive newer;
  newer.write("topspin_logo_cnn/format", c10::IValue(static_cast<std::int64_t>(kModelFormatVersion + 1)));
  const std::string newer_path = (dir / "newer.pt").string();
  newer.save_to(newer_path);
  e = load_error(newer_path);
  EXPECT_NE(e.find("format version " + std::to_string(kModelFormatVersion + 1)), std::string::npos) << e;

  // Non-finite weights.
  torch::serialize::InputArchive in;
  in.load_from(good);
  c10::IValue format, state;
  in.read("topspin_logo_cnn/format", format);
  in.read("net", state);
  auto dict = state.toGenericDict().copy();
  dict.insert_or_assign("fc1.bias", torch::full_like(dict.at("fc1.bias").toTensor(), NAN));
  torch::serialize::OutputArchive nan_file;
  nan_file.write("topspin_logo_cnn/format", format);
  nan_file.write("topspin_logo_cnn/config", c10::IValue(tiny_network().to_json()));
  nan_file.write("net", c10::IValue(dict));
  const std::string nan_path = (dir / "nan.pt").string();
  nan_file.save_to(nan_path);
  e = load_error(nan_path);
  EXPECT_NE(e.find("non-finite"), std::string::npos) << e;

  e = load_error((dir / "absent.pt").string());
  EXPECT_NE(e.find("absent.pt: no such model file"), std::string::npos) << e;
  // The intact file still loads.
  EXPECT_EQ(load_error(good), "");
}

TEST(CropCache, RoundTripAndRefusesOtherCrops) {
  const auto dir = temp_dir("cache");
  std::vector<LabelledCrop> crops;
  for (int i = 0; i < 5; ++i)
    crops.push_back(LabelledCrop{synthetic_crop(cv::Point2d(i, -i), 90 + i), i % 2 == 0,
                                 Eigen::Quaterniond(Eigen::AngleAxisd(0.3 * i, Eigen::Vector3d::UnitY()))});
  const std::string path = (dir / "crops.bin").string();
  std::vector<LabelledCrop> back;
  EXPECT_FALSE(read_crop_cache(path, 5, 3, 64, back));
  write_crop_cache(path, crops, 3);
  ASSERT_TRUE(read_crop_cache(path, 5, 3, 64, back));
  ASSERT_EQ(back.size(), 5u);
  for (std::size_t i = 0; i < 5; ++i) {
    EXPECT_EQ(back[i].visible, crops[i].visible);
    EXPECT_EQ(back[i].view_from_ball.coeffs(), crops[i].view_from_ball.coeffs());
    EXPECT_EQ(cv::norm(back[i].image, crops[i].image, cv::NORM_INF), 0.0);
  }
  EXPECT_THROW(read_crop_cache(path, 6, 3, 64, back), std::runtime_error);
  EXPECT_THROW(read_crop_cache(path, 5, 4, 64, back), std::runtime_error);
  write_bytes(path, bytes_of(path).substr(0, 200));
  EXPECT_THROW(read_crop_cache(path, 5, 3, 64, back), std::runtime_error);
}

}  // namespace
}  // namespace topspin::logo_cnn::test
