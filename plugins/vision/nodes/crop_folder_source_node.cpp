// vision/CropFolderSource — a source that plays a crop folder (vision/CropWriter's, or real crops
// named by stamp) as ball crops, for the logo methods on recorded or real data.
//
//   produces  crops : topspin.BallCrop  one per readable file, in stamp order, published at its
//                     stamp + time_offset (virtual time); metadata from index.csv where the
//                     folder has one, else camera `camera`, frame_sequence = the file's rank,
//                     ball centre = the crop's centre, radius 0 (unknown: the logo methods fit
//                     it), no table_from_view
//   params    folder, time_offset, camera, frames
//
// Folder format (file names `<stamp_ns>.png`, index.csv): crop_folder_format.h. A file that is
// not named <stamp_ns>.png, is not a PNG, cannot be decoded, is not 8-bit, has another size than
// the first crop, or whose stamp + time_offset is negative is skipped with a warning naming the
// file (the first 20, then every 100th) and counted; so is a bad index line (its crop is played
// without metadata). A run never stops for a bad file. Summary: crops, skipped, index_lines,
// index_problems. The node reads and decodes each file when its time comes.
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <topspin/messages.h>
#include <topspin/plugin.h>

#include "crop_folder_format.h"
#include "vision_node_util.h"

namespace topspin::vision::nodes {
namespace {

namespace fs = std::filesystem;

constexpr Output<msg::BallCrop> kCrops{"crops", "The folder's crops in stamp order."};

class CropFolderSourceNode final : public Node {
 public:
  static NodeSpec spec() {
    return NodeSpec("vision/CropFolderSource", "Source: a folder of <stamp_ns>.png ball crops (with index.csv) as ball crops.")
        .output(kCrops)
        .param(ParamSpec::path("folder").required().must_exist().doc("The crop folder."))
        .param(ParamSpec::real("time_offset", 0.0)
                   .unit("s")
                   .range(-1e9, 1e9)
                   .doc("Added to every file's stamp: the run time a crop is published at."))
        .param(ParamSpec::text("camera", "crops").doc("Camera id of crops without an index line."))
        .param(ParamSpec::integer("frames", 0).min(0).doc("Publish at most this many crops; 0 = all."))
        .doc("Folder format: plugins/vision/nodes/crop_folder_format.h. See docs/spin.md.");
  }

  void configure(NodeContext& ctx) override {
    const Params& p = ctx.params();
    folder_ = p.text("folder");
    if (!fs::is_directory(folder_)) throw std::runtime_error(folder_.string() + " is not a folder");
    offset_ = Duration::seconds(p.real("time_offset"));
    camera_ = p.text("camera");
    max_frames_ = p.integer("frames");
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(folder_, ec)) {
      const std::string name = e.path().filename().string();
      if (name == kCropIndexFile) continue;
      if (!e.is_regular_file(ec)) continue;
      const auto stamp = stamp_of_crop_file(name);
      if (!stamp) {
        warn(ctx, name, "not a crop file (expected <stamp_ns>.png)");
        continue;
      }
      files_.push_back({*stamp, name});
    }
    if (ec) throw std::runtime_error("cannot list " + folder_.string() + ": " + ec.message());
    std::sort(files_.begin(), files_.end());
    const fs::path index = folder_ / std::string(kCropIndexFile);
    if (fs::exists(index)) {
      std::ifstream in(index, std::ios::binary);
      const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
      std::vector<std::string> problems;
      index_ = parse_crop_index(text, index.string(), problems);
      index_problems_ = static_cast<std::int64_t>(problems.size());
      for (std::size_t i = 0; i < problems.size() && i < 20; ++i) ctx.log().warn("{} (line ignored)", problems[i]);
      has_index_ = true;
    }
  }

  void start(NodeContext& ctx) override { schedule_next(ctx); }

  void stop(NodeContext& ctx) override {
    ctx.report("crops", published_);
    ctx.report("skipped", skipped_);
    ctx.report("index_lines", static_cast<std::int64_t>(index_.size()));
    ctx.report("index_problems", index_problems_);
  }

 private:
  struct File {
    std::int64_t stamp_ns;
    std::string name;
    bool operator<(const File& o) const { return stamp_ns != o.stamp_ns ? stamp_ns < o.stamp_ns : name < o.name; }
  };

  void warn(NodeContext& ctx, const std::string& file, const std::string& why) {
    ++skipped_;
    if (skipped_ <= 20 || skipped_ % 100 == 0)
      ctx.log().warn("{}: skipped: {} ({} skipped so far)", (folder_ / file).string(), why, skipped_);
  }

  // Decodes files until one is good, schedules its publication; finishes at the end.
  void schedule_next(NodeContext& ctx) {
    while (next_ < files_.size()) {
      if (max_frames_ > 0 && published_ >= max_frames_) break;
      const File& f = files_[next_++];
      if (have_last_ && f.stamp_ns == last_file_stamp_) {
        warn(ctx, f.name, "same stamp as an earlier file");
        continue;
      }
      const Time stamp = Time::from_nanoseconds(f.stamp_ns) + offset_;
      if (stamp.ns < 0) {
        warn(ctx, f.name, "stamp + time_offset is negative");
        continue;
      }
      std::ifstream in(folder_ / f.name, std::ios::binary);
      if (!in) {
        warn(ctx, f.name, "cannot be read");
        continue;
      }
      const std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
      DecodedCrop d = decode_crop_png(bytes);
      if (!d.problem.empty()) {
        warn(ctx, f.name, d.problem);
        continue;
      }
      if (size_ && *size_ != d.image.size()) {
        warn(ctx, f.name, "size " + std::to_string(d.image.cols) + "x" + std::to_string(d.image.rows) +
                              " differs from the first crop's " + std::to_string(size_->width) + "x" +
                              std::to_string(size_->height));
        continue;
      }
      size_ = d.image.size();
      have_last_ = true;
      last_file_stamp_ = f.stamp_ns;
      msg::BallCrop c = make_crop(ctx, f, d.image);
      ctx.call_at(std::max(ctx.now(), stamp), [this, &ctx, stamp, c = std::move(c)]() mutable {
        ctx.publish(kCrops, stamp, std::move(c));
        ++published_;
        schedule_next(ctx);
      });
      return;
    }
    ctx.finish();
  }

  msg::BallCrop make_crop(NodeContext& ctx, const File& f, const cv::Mat& img) {
    msg::BallCrop c;
    c.width = img.cols;
    c.height = img.rows;
    c.encoding = img.channels() == 3 ? "bgr8" : "mono8";
    c.step = c.width * img.channels();
    auto it = index_.find(f.name);
    if (it != index_.end()) {
      const CropRecord& r = it->second;
      c.camera_id = r.camera_id;
      c.frame_sequence = r.frame_sequence;
      c.flight = r.flight;
      c.exposure = Duration::nanoseconds(r.exposure_ns);
      c.origin_px = r.origin_px;
      c.ball_center_px = r.ball_center_px;
      c.ball_radius_px = r.ball_radius_px;
      c.table_from_view = r.table_from_view;
      if (r.encoding != c.encoding && mismatch_warnings_++ < 20)
        ctx.log().warn("{}: index says {}, the PNG holds {}: played as {}", (folder_ / f.name).string(), r.encoding,
                       c.encoding, c.encoding);
    } else {
      if (has_index_ && missing_warnings_++ < 20)
        ctx.log().warn("{}: no line in {}: ball centre = crop centre, radius unknown", (folder_ / f.name).string(),
                       kCropIndexFile);
      c.camera_id = camera_;
      c.frame_sequence = static_cast<std::int64_t>(published_);
      c.ball_center_px = Eigen::Vector2d((c.width - 1) / 2.0, (c.height - 1) / 2.0);
      c.ball_radius_px = 0;
    }
    auto bytes = std::make_shared<std::vector<std::uint8_t>>(static_cast<std::size_t>(c.step) * c.height);
    for (int y = 0; y < c.height; ++y)
      std::memcpy(bytes->data() + static_cast<std::size_t>(y) * c.step, img.ptr(y), static_cast<std::size_t>(c.step));
    c.data = std::move(bytes);
    return c;
  }

  fs::path folder_;
  Duration offset_{};
  std::string camera_;
  std::int64_t max_frames_ = 0;
  std::vector<File> files_;
  std::size_t next_ = 0;
  std::map<std::string, CropRecord> index_;
  bool has_index_ = false;
  std::int64_t index_problems_ = 0, published_ = 0, skipped_ = 0;
  int mismatch_warnings_ = 0, missing_warnings_ = 0;
  std::optional<cv::Size> size_;
  bool have_last_ = false;
  std::int64_t last_file_stamp_ = 0;
};

}  // namespace

TOPSPIN_REGISTER_NODE(CropFolderSourceNode);

}  // namespace topspin::vision::nodes
