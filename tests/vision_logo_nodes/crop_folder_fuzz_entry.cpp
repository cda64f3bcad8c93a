// Fuzz entry point of the crop folder format (see crop_folder_fuzz_entry.h).
#include "crop_folder_fuzz_entry.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <string_view>
#include <vector>

#include "crop_folder_format.h"

namespace topspin::vision::testing {
namespace {

[[noreturn]] void finding(const char* what, const std::string& detail) {
  std::fprintf(stderr, "fuzz_crop_folder: %s: %s\n", what, detail.c_str());
  std::abort();
}

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

void check_record(const nodes::CropRecord& r) {
  const auto stamp = nodes::stamp_of_crop_file(r.file);
  if (!stamp || *stamp != r.stamp_ns) finding("record whose file name is not its stamp", r.file);
  if (!r.origin_px.allFinite() || !r.ball_center_px.allFinite() || !std::isfinite(r.ball_radius_px) ||
      r.ball_radius_px < 0)
    finding("non-finite or negative record field", r.file);
  if (r.table_from_view && !r.table_from_view->coeffs().allFinite()) finding("non-finite quaternion", r.file);
  // Write + parse reproduces the record (the index stays exact through CropWriter).
  if (r.camera_id.find_first_of(",\n\r") != std::string::npos) return;
  std::vector<std::string> w;
  const auto again = nodes::parse_crop_index(nodes::crop_index_line(r), "again", w);
  const auto it = again.find(r.file);
  if (it == again.end()) finding("record lost in a write + parse round trip", r.file + (w.empty() ? "" : ": " + w[0]));
  const nodes::CropRecord& b = it->second;
  bool same = b.stamp_ns == r.stamp_ns && b.camera_id == r.camera_id && b.frame_sequence == r.frame_sequence &&
              b.flight == r.flight && b.encoding == r.encoding && b.exposure_ns == r.exposure_ns &&
              same_bits(b.origin_px.x(), r.origin_px.x()) && same_bits(b.origin_px.y(), r.origin_px.y()) &&
              same_bits(b.ball_center_px.x(), r.ball_center_px.x()) &&
              same_bits(b.ball_center_px.y(), r.ball_center_px.y()) && same_bits(b.ball_radius_px, r.ball_radius_px) &&
              b.table_from_view.has_value() == r.table_from_view.has_value();
  if (same && r.table_from_view)
    for (int k = 0; k < 4; ++k) same = same && same_bits(b.table_from_view->coeffs()[k], r.table_from_view->coeffs()[k]);
  if (!same) finding("record changed in a write + parse round trip", r.file);
}

}  // namespace

int fuzz_crop_folder(const std::uint8_t* data, std::size_t size) {
  const std::string_view all(reinterpret_cast<const char*>(data), data ? size : 0);
  const std::size_t a = all.find('\0');
  const std::string_view index = all.substr(0, a);
  std::string_view name, png;
  if (a != std::string_view::npos) {
    const std::size_t b = all.find('\0', a + 1);
    name = all.substr(a + 1, b == std::string_view::npos ? std::string_view::npos : b - a - 1);
    if (b != std::string_view::npos) png = all.substr(b + 1);
  }
  std::vector<std::string> warnings;
  const auto records = nodes::parse_crop_index(index, "index.csv", warnings);
  for (const auto& [file, r] : records) {
    if (file != r.file) finding("record under another file name", file);
    check_record(r);
  }
  for (const auto& w : warnings)
    if (w.rfind("index.csv:", 0) != 0) finding("warning without file and line", w);
  if (const auto stamp = nodes::stamp_of_crop_file(name)) {
    if (*stamp < 0 || nodes::crop_file_name(*stamp).size() > name.size()) finding("bad stamp", std::string(name));
  }
  const std::vector<std::uint8_t> bytes(png.begin(), png.end());
  const nodes::DecodedCrop d = nodes::decode_crop_png(bytes);
  if (d.problem.empty()) {
    if (d.image.empty() || d.image.depth() != CV_8U || (d.image.channels() != 1 && d.image.channels() != 3))
      finding("decoded crop of an unusable type", std::to_string(d.image.type()));
    if (d.image.cols > static_cast<int>(nodes::kMaxCropSide) || d.image.rows > static_cast<int>(nodes::kMaxCropSide))
      finding("decoded crop beyond the size limit", std::to_string(d.image.cols));
  } else if (!d.image.empty()) {
    finding("image with a problem", d.problem);
  }
  return 0;
}

}  // namespace topspin::vision::testing
