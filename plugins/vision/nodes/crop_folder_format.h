// The crop folder format of vision/CropWriter and vision/CropFolderSource (plain C++ + OpenCV, no
// framework, so the libFuzzer target tests/fuzz/fuzz_crop_folder.cpp compiles it alone).
//
// A crop folder holds one PNG per crop, named by the crop's stamp in nanoseconds,
// `<stamp_ns>.png` (the naming of public high-speed ball datasets), 8-bit BGR or grey, all of one
// size; and optionally `index.csv`, one line per file with the crop's metadata:
//   file,stamp_ns,camera_id,frame_sequence,flight,encoding,exposure_ns,origin_x,origin_y,
//   ball_center_x,ball_center_y,ball_radius_px,q_w,q_x,q_y,q_z
// (pixels; q = table_from_view, all four empty where the camera's pose is unknown). Reals are
// written with 17 significant digits, so a round trip reproduces every bit. Without an index a
// crop's ball centre is the image centre and its radius 0 (unknown: the logo methods fit it).
// Parsing never throws: a bad line or file is reported with its name (and line) and skipped.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <opencv2/core.hpp>

namespace topspin::vision::nodes {

inline constexpr std::string_view kCropIndexFile = "index.csv";

// One crop's metadata: an index line.
struct CropRecord {
  std::string file;                 // "<stamp_ns>.png"
  std::int64_t stamp_ns = 0;
  std::string camera_id;
  std::int64_t frame_sequence = 0;
  std::int64_t flight = -1;
  std::string encoding = "bgr8";
  std::int64_t exposure_ns = 0;
  Eigen::Vector2d origin_px = Eigen::Vector2d::Zero();
  Eigen::Vector2d ball_center_px = Eigen::Vector2d::Zero();
  double ball_radius_px = 0;
  std::optional<Eigen::Quaterniond> table_from_view;
};

// The stamp of a crop file name "<digits>.png" (at most 18 digits, so it fits int64), else empty.
std::optional<std::int64_t> stamp_of_crop_file(std::string_view name);
std::string crop_file_name(std::int64_t stamp_ns);

std::string crop_index_header();             // with '\n'
std::string crop_index_line(const CropRecord& r);  // with '\n'; the camera id must not hold ',' or '\n'

// Records by file name. Problems ("index.csv:7: ball_radius_px: not a finite number >= 0") are
// appended to `warnings`; such lines are skipped.
std::map<std::string, CropRecord> parse_crop_index(std::string_view text, const std::string& path,
                                                   std::vector<std::string>& warnings);

// A PNG file's bytes as an 8-bit BGR (CV_8UC3) or grey (CV_8UC1) image; BGRA loses its alpha.
// `problem` is set (and `image` empty) for anything else: not a PNG, undecodable, 16-bit, empty,
// or wider or higher than kMaxCropSide (checked in the header before decoding).
inline constexpr std::uint32_t kMaxCropSide = 4096;
struct DecodedCrop {
  cv::Mat image;
  std::string problem;
};
DecodedCrop decode_crop_png(const std::vector<std::uint8_t>& bytes);

}  // namespace topspin::vision::nodes
