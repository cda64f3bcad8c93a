// vision/CropWriter and vision/CropFolderSource: a folder written from crops plays back the same
// crops bit for bit (pixels, stamps, every metadata field), a folder that holds crops is not
// overwritten unless asked, bad files (badly named, not PNG, truncated, 16-bit, another size) are
// skipped with a warning and counted, a folder without an index gives centre = crop centre and
// radius 0; and the crop folder format's fuzz entry over its corpus and regressions.
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>

#include <opencv2/imgcodecs.hpp>

#include "crop_folder_format.h"
#include "crop_folder_fuzz_entry.h"
#include "logo_nodes_test_util.h"

namespace topspin::logo::test {
namespace {

namespace fs = std::filesystem;

// Seeded random crops: 64 x 64 BGR (and a grey one), distinct metadata, half with a pose.
std::vector<std::pair<Time, msg::BallCrop>> random_crops(int n) {
  std::mt19937 rng(7);
  std::vector<std::pair<Time, msg::BallCrop>> out;
  for (int k = 0; k < n; ++k) {
    cv::Mat img(64, 64, k == 3 ? CV_8UC1 : CV_8UC3);
    cv::randu(img, 0, 256);
    img.at<std::uint8_t>(0, 0) = static_cast<std::uint8_t>(rng());
    // Stamps like a 380 fps camera's: not round seconds.
    const Time stamp = Time::from_nanoseconds(1'234'567'890 + k * 2'631'579);
    out.emplace_back(stamp, crop_message(img, k, k % 2 == 0));
  }
  return out;
}

std::string writer_graph(const fs::path& folder, const std::string& extra = "") {
  return R"(
settings: {clock: virtual, log_level: error}
nodes:
  src: {type: test/CropSource}
  png: {type: vision/CropWriter, params: {folder: )" +
         folder.string() + extra + R"(}}
edges:
  - {from: src.out, to: png.crops}
)";
}

std::string source_graph(const fs::path& folder, const std::string& extra = "") {
  return R"(
settings: {clock: virtual, log_level: error}
nodes:
  src: {type: vision/CropFolderSource, params: {folder: )" +
         folder.string() + extra + R"(}}
  crops: {type: test/Probe}
edges:
  - {from: src.crops, to: crops.in}
)";
}

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

TEST(CropFolder, WriterThenSourceReproducesTheCropsBitForBit) {
  const auto folder = bench().temp_dir("round_trip");
  queued<msg::BallCrop>() = random_crops(9);
  const RunResult w = bench().run_text(writer_graph(folder));
  ASSERT_TRUE(w.ok) << w.error;
  EXPECT_EQ(w.summary["png"]["files"], 9);
  EXPECT_TRUE(fs::exists(folder / "1234567890.png"));
  EXPECT_TRUE(fs::exists(folder / "index.csv"));
  const RunResult r = bench().run_text(source_graph(folder));
  ASSERT_TRUE(r.ok) << r.error;
  const auto got = from("crops", "src.crops");
  ASSERT_EQ(got.size(), 9u);
  EXPECT_EQ(r.summary["src"]["skipped"], 0);
  for (std::size_t k = 0; k < got.size(); ++k) {
    const auto& [stamp, want] = queued<msg::BallCrop>()[k];
    const auto& c = got[k]->as<msg::BallCrop>();
    EXPECT_EQ(got[k]->stamp, stamp) << k;
    EXPECT_EQ(got[k]->at, stamp) << "published at its stamp";
    EXPECT_EQ(c.camera_id, want.camera_id);
    EXPECT_EQ(c.frame_sequence, want.frame_sequence);
    EXPECT_EQ(c.flight, want.flight);
    EXPECT_EQ(c.width, want.width);
    EXPECT_EQ(c.height, want.height);
    EXPECT_EQ(c.step, want.step);
    EXPECT_EQ(c.encoding, want.encoding);
    EXPECT_EQ(c.exposure, want.exposure);
    for (int i = 0; i < 2; ++i) {
      EXPECT_TRUE(same_bits(c.origin_px[i], want.origin_px[i])) << k;
      EXPECT_TRUE(same_bits(c.ball_center_px[i], want.ball_center_px[i])) << k;
    }
    EXPECT_TRUE(same_bits(c.ball_radius_px, want.ball_radius_px)) << k;
    ASSERT_EQ(c.table_from_view.has_value(), want.table_from_view.has_value()) << k;
    if (want.table_from_view)
      for (int i = 0; i < 4; ++i) EXPECT_TRUE(same_bits(c.table_from_view->coeffs()[i], want.table_from_view->coeffs()[i]));
    ASSERT_EQ(*c.data, *want.data) << "pixels of crop " << k;
  }
  // time_offset shifts every stamp.
  const RunResult s = bench().run_text(source_graph(folder, ", time_offset: 0.5, frames: 3"));
  ASSERT_TRUE(s.ok) << s.error;
  const auto shifted = from("crops", "src.crops");
  ASSERT_EQ(shifted.size(), 3u);
  EXPECT_EQ(shifted[0]->stamp, queued<msg::BallCrop>()[0].first + Duration::milliseconds(500));
}

TEST(CropFolder, WriterRefusesAFolderThatHoldsCropsUnlessOverwrite) {
  const auto folder = bench().temp_dir("no_overwrite");
  queued<msg::BallCrop>() = random_crops(2);
  ASSERT_TRUE(bench().run_text(writer_graph(folder)).ok);
  const RunResult again = bench().run_text(writer_graph(folder));
  EXPECT_FALSE(again.ok);
  EXPECT_NE(again.error.find("already holds crops"), std::string::npos) << again.error;
  EXPECT_NE(again.error.find("overwrite: true"), std::string::npos) << again.error;
  const RunResult forced = bench().run_text(writer_graph(folder, ", overwrite: true"));
  EXPECT_TRUE(forced.ok) << forced.error;
  EXPECT_EQ(forced.summary["png"]["files"], 2);
  // The folder has no default: a graph without it does not validate.
  const std::string err = bench().validation_error(R"(
nodes:
  src: {type: test/CropSource}
  png: {type: vision/CropWriter}
edges:
  - {from: src.out, to: png.crops}
)");
  EXPECT_NE(err.find("folder"), std::string::npos) << err;
}

TEST(CropFolder, SourceSkipsBadFilesAndWorksWithoutAnIndex) {
  const auto folder = bench().temp_dir("bad_files");
  cv::Mat good(48, 48, CV_8UC3, cv::Scalar(20, 120, 240));
  cv::imwrite((folder / "3000.png").string(), good);
  cv::imwrite((folder / "1000.png").string(), good);
  cv::imwrite((folder / "2000.png").string(), cv::Mat(40, 48, CV_8UC3, cv::Scalar(0)));    // another size
  cv::imwrite((folder / "4000.png").string(), cv::Mat(48, 48, CV_16UC1, cv::Scalar(7)));   // 16-bit
  cv::imwrite((folder / "crop_5000.png").string(), good);                                   // badly named
  write_file(folder / "6000.png", "this is not a png");
  std::vector<std::uint8_t> png;
  cv::imencode(".png", good, png);
  write_file(folder / "7000.png", std::string(png.begin(), png.begin() + static_cast<long>(png.size() / 2)));  // truncated
  write_file(folder / "notes.txt", "hello");
  cv::imwrite((folder / "8000.png").string(), cv::Mat(48, 48, CV_8UC1, cv::Scalar(90)));   // grey: fine
  const RunResult r = bench().run_text(source_graph(folder, ", camera: spin"), {"settings.log_level=warn"});
  ASSERT_TRUE(r.ok) << r.error;
  const auto got = from("crops", "src.crops");
  ASSERT_EQ(got.size(), 3u);
  EXPECT_EQ(r.summary["src"]["skipped"], 6);
  const std::int64_t stamps[3] = {1000, 3000, 8000};
  for (std::size_t k = 0; k < 3; ++k) {
    const auto& c = got[k]->as<msg::BallCrop>();
    EXPECT_EQ(got[k]->stamp.ns, stamps[k]);
    EXPECT_EQ(c.camera_id, "spin");
    EXPECT_EQ(c.frame_sequence, static_cast<std::int64_t>(k));
    EXPECT_EQ(c.ball_center_px, Eigen::Vector2d(23.5, 23.5));
    EXPECT_EQ(c.ball_radius_px, 0.0);
    EXPECT_FALSE(c.table_from_view.has_value());
  }
  EXPECT_EQ(got[2]->as<msg::BallCrop>().encoding, "mono8");
}

TEST(CropFolder, IndexLinesAreCheckedFieldByField) {
  using vision::nodes::parse_crop_index;
  const std::string good = "5.png,5,overhead,1,2,bgr8,250000,1.5,2.5,31.5,31.5,22.25,1,0,0,0\n";
  const std::string text = vision::nodes::crop_index_header() + good +
                           "6.png,7,overhead,1,2,bgr8,250000,1,2,3,4,5,,,,\n"          // stamp is not the name's
                           "8.png,8,overhead,1,2,rgb16,250000,1,2,3,4,5,,,,\n"         // encoding
                           "9.png,9,overhead,1,2,bgr8,250000,1,2,nan,4,5,,,,\n"        // NaN centre
                           "10.png,10,overhead,1,2,bgr8,250000,1,2,3,4,-5,,,,\n"       // negative radius
                           "11.png,11,overhead,1,2,bgr8,250000,1,2,3,4,5,2,0,0,0\n"    // not a unit quaternion
                           "12.png,12,overhead,1,2,bgr8\n"                              // short line
                           "x.png,1,overhead,1,2,bgr8,250000,1,2,3,4,5,,,,\n" + good;  // bad name; repeat
  std::vector<std::string> w;
  const auto r = parse_crop_index(text, "dir/index.csv", w);
  ASSERT_EQ(r.size(), 1u);
  EXPECT_EQ(r.at("5.png").ball_radius_px, 22.25);
  ASSERT_EQ(w.size(), 8u);
  EXPECT_NE(w[0].find("dir/index.csv:3: stamp_ns"), std::string::npos) << w[0];
  EXPECT_NE(w[1].find(":4: encoding"), std::string::npos) << w[1];
  EXPECT_NE(w[2].find(":5: ball_center"), std::string::npos) << w[2];
  EXPECT_NE(w[3].find(":6: ball_radius_px"), std::string::npos) << w[3];
  EXPECT_NE(w[4].find(":7: table_from_view"), std::string::npos) << w[4];
  EXPECT_NE(w[5].find(":8: expected 16"), std::string::npos) << w[5];
  EXPECT_NE(w[6].find(":9: file"), std::string::npos) << w[6];
  EXPECT_NE(w[7].find("listed twice"), std::string::npos) << w[7];
  EXPECT_EQ(vision::nodes::stamp_of_crop_file("0001.png"), 1);
  EXPECT_FALSE(vision::nodes::stamp_of_crop_file("1234567890123456789.png"));  // beyond int64 digits
  EXPECT_FALSE(vision::nodes::stamp_of_crop_file("-5.png"));
  EXPECT_FALSE(vision::nodes::stamp_of_crop_file(".png"));
  // A forged PNG header asking for a huge image is refused before decoding.
  std::vector<std::uint8_t> png;
  cv::imencode(".png", cv::Mat(8, 8, CV_8UC3, cv::Scalar(1, 2, 3)), png);
  png[16] = 0x7f;
  EXPECT_NE(vision::nodes::decode_crop_png(png).problem.find("at most"), std::string::npos);
}

int replay(const fs::path& dir) {
  if (!fs::exists(dir)) return 0;
  int n = 0;
  for (const auto& entry : fs::directory_iterator(dir)) {
    if (!entry.is_regular_file()) continue;
    std::ifstream in(entry.path(), std::ios::binary);
    const std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    EXPECT_EQ(vision::testing::fuzz_crop_folder(bytes.data(), bytes.size()), 0) << entry.path();
    ++n;
  }
  return n;
}

TEST(FuzzCropFolder, ReplaysCorpusAndRegressions) {
  const fs::path fuzz = fs::path(TOPSPIN_SOURCE_DIR) / "tests" / "fuzz";
  EXPECT_GE(replay(fuzz / "corpus" / "fuzz_crop_folder"), 4);
  replay(fuzz / "regressions" / "fuzz_crop_folder");
}

TEST(FuzzCropFolder, ShortAndEmptyInputsAreHarmless) {
  const std::uint8_t one[] = {0, 0, 0x89};
  EXPECT_EQ(vision::testing::fuzz_crop_folder(one, sizeof one), 0);
  EXPECT_EQ(vision::testing::fuzz_crop_folder(nullptr, 0), 0);
}

}  // namespace
}  // namespace topspin::logo::test
