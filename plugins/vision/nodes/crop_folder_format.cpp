// The crop folder format (crop_folder_format.h).
#include "crop_folder_format.h"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace topspin::vision::nodes {

namespace {

constexpr int kFields = 16;

std::string real(double v) {
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}

bool parse_int(std::string_view s, std::int64_t& out) {
  if (s.empty()) return false;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), out);
  return r.ec == std::errc() && r.ptr == s.data() + s.size();
}

bool parse_real(std::string_view s, double& out) {
  if (s.empty() || s.size() > 64) return false;
  const std::string copy(s);
  char* end = nullptr;
  out = std::strtod(copy.c_str(), &end);
  return end == copy.c_str() + copy.size() && std::isfinite(out);
}

}  // namespace

std::optional<std::int64_t> stamp_of_crop_file(std::string_view name) {
  constexpr std::string_view kExt = ".png";
  if (name.size() <= kExt.size() || name.substr(name.size() - kExt.size()) != kExt) return std::nullopt;
  const std::string_view digits = name.substr(0, name.size() - kExt.size());
  if (digits.empty() || digits.size() > 18) return std::nullopt;
  for (const char c : digits)
    if (c < '0' || c > '9') return std::nullopt;
  std::int64_t v = 0;
  if (!parse_int(digits, v)) return std::nullopt;
  return v;
}

std::string crop_file_name(std::int64_t stamp_ns) { return std::to_string(stamp_ns) + ".png"; }

std::string crop_index_header() {
  return "file,stamp_ns,camera_id,frame_sequence,flight,encoding,exposure_ns,origin_x,origin_y,ball_center_x,"
         "ball_center_y,ball_radius_px,q_w,q_x,q_y,q_z\n";
}

std::string crop_index_line(const CropRecord& r) {
  // Appended field by field (a chain of operator+ trips GCC 12's -Wrestrict false positive).
  std::string s;
  s.reserve(256);
  bool first = true;
  auto field = [&s, &first](const std::string& v) {
    if (!first) s += ',';
    first = false;
    s += v;
  };
  field(r.file);
  field(std::to_string(r.stamp_ns));
  field(r.camera_id);
  field(std::to_string(r.frame_sequence));
  field(std::to_string(r.flight));
  field(r.encoding);
  field(std::to_string(r.exposure_ns));
  for (const double v : {r.origin_px.x(), r.origin_px.y(), r.ball_center_px.x(), r.ball_center_px.y(), r.ball_radius_px})
    field(real(v));
  if (r.table_from_view) {
    const Eigen::Quaterniond& q = *r.table_from_view;
    for (const double v : {q.w(), q.x(), q.y(), q.z()}) field(real(v));
  } else {
    s += ",,,,";
  }
  s += '\n';
  return s;
}

std::map<std::string, CropRecord> parse_crop_index(std::string_view text, const std::string& path,
                                                   std::vector<std::string>& warnings) {
  std::map<std::string, CropRecord> out;
  std::size_t line_no = 0, pos = 0;
  while (pos < text.size()) {
    std::size_t end = text.find('\n', pos);
    if (end == std::string_view::npos) end = text.size();
    std::string_view line = text.substr(pos, end - pos);
    pos = end + 1;
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    if (line.empty() || line.rfind("file,", 0) == 0) continue;
    auto bad = [&](const std::string& why) {
      if (warnings.size() < 1000) warnings.push_back(path + ":" + std::to_string(line_no) + ": " + why);
    };
    std::vector<std::string_view> f;
    std::size_t a = 0;
    for (;;) {
      const std::size_t b = line.find(',', a);
      f.push_back(line.substr(a, b == std::string_view::npos ? std::string_view::npos : b - a));
      if (b == std::string_view::npos || f.size() > kFields) break;
      a = b + 1;
    }
    if (f.size() != kFields) {
      bad("expected " + std::to_string(kFields) + " comma-separated fields");
      continue;
    }
    CropRecord r;
    r.file = std::string(f[0]);
    const auto stamp = stamp_of_crop_file(r.file);
    if (!stamp) {
      bad("file: '" + r.file.substr(0, 64) + "' is not named <stamp_ns>.png");
      continue;
    }
    double ox, oy, cx, cy, rad;
    if (!parse_int(f[1], r.stamp_ns) || r.stamp_ns != *stamp) {
      bad("stamp_ns: not the stamp of the file name");
      continue;
    }
    r.camera_id = std::string(f[2]);
    if (!parse_int(f[3], r.frame_sequence)) {
      bad("frame_sequence: not an integer");
      continue;
    }
    if (!parse_int(f[4], r.flight)) {
      bad("flight: not an integer");
      continue;
    }
    r.encoding = std::string(f[5]);
    if (r.encoding != "bgr8" && r.encoding != "mono8") {
      bad("encoding: '" + r.encoding.substr(0, 32) + "' (expected bgr8 or mono8)");
      continue;
    }
    if (!parse_int(f[6], r.exposure_ns) || r.exposure_ns < 0) {
      bad("exposure_ns: not an integer >= 0");
      continue;
    }
    if (!parse_real(f[7], ox) || !parse_real(f[8], oy)) {
      bad("origin: not finite numbers");
      continue;
    }
    if (!parse_real(f[9], cx) || !parse_real(f[10], cy)) {
      bad("ball_center: not finite numbers");
      continue;
    }
    if (!parse_real(f[11], rad) || rad < 0) {
      bad("ball_radius_px: not a finite number >= 0");
      continue;
    }
    r.origin_px = Eigen::Vector2d(ox, oy);
    r.ball_center_px = Eigen::Vector2d(cx, cy);
    r.ball_radius_px = rad;
    if (!(f[12].empty() && f[13].empty() && f[14].empty() && f[15].empty())) {
      double q[4];
      bool ok = true;
      for (int k = 0; k < 4; ++k) ok = ok && parse_real(f[static_cast<std::size_t>(12 + k)], q[k]);
      const double n = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
      if (!ok || !(std::abs(n - 1) < 1e-6)) {
        bad("table_from_view: q_w..q_z must be a unit quaternion or all empty");
        continue;
      }
      r.table_from_view = Eigen::Quaterniond(q[0], q[1], q[2], q[3]);
    }
    if (out.count(r.file)) {
      bad("file " + r.file + " is listed twice (the first line is used)");
      continue;
    }
    out.emplace(r.file, std::move(r));
  }
  return out;
}

DecodedCrop decode_crop_png(const std::vector<std::uint8_t>& bytes) {
  DecodedCrop d;
  static constexpr std::uint8_t kSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  if (bytes.size() < 8 || !std::equal(kSignature, kSignature + 8, bytes.begin())) {
    d.problem = "not a PNG file (no PNG signature)";
    return d;
  }
  // The header's size first: a crop is small, and a forged header must not make the decoder
  // allocate gigabytes. IHDR is the first chunk: length, "IHDR", width, height (big-endian).
  if (bytes.size() < 24 || std::memcmp(bytes.data() + 12, "IHDR", 4) != 0) {
    d.problem = "PNG without an IHDR header";
    return d;
  }
  auto be32 = [&](std::size_t at) {
    return (static_cast<std::uint32_t>(bytes[at]) << 24) | (static_cast<std::uint32_t>(bytes[at + 1]) << 16) |
           (static_cast<std::uint32_t>(bytes[at + 2]) << 8) | static_cast<std::uint32_t>(bytes[at + 3]);
  };
  const std::uint32_t w = be32(16), h = be32(20);
  if (w == 0 || h == 0 || w > kMaxCropSide || h > kMaxCropSide) {
    d.problem = "PNG of " + std::to_string(w) + "x" + std::to_string(h) + " px (a crop is at most " +
                std::to_string(kMaxCropSide) + " px wide and high)";
    return d;
  }
  cv::Mat img;
  try {
    img = cv::imdecode(cv::Mat(1, static_cast<int>(bytes.size()), CV_8U, const_cast<std::uint8_t*>(bytes.data())),
                       cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception& e) {
    d.problem = std::string("PNG cannot be decoded: ") + e.what();
    return d;
  }
  if (img.empty()) {
    d.problem = "PNG cannot be decoded";
    return d;
  }
  if (img.depth() != CV_8U) {
    d.problem = "PNG is not 8-bit (" + std::to_string(img.elemSize1() * 8) + "-bit samples)";
    return d;
  }
  if (img.channels() == 4) {
    cv::cvtColor(img, d.image, cv::COLOR_BGRA2BGR);
  } else if (img.channels() == 3 || img.channels() == 1) {
    d.image = img;
  } else {
    d.problem = "PNG has " + std::to_string(img.channels()) + " channels (expected grey, BGR or BGRA)";
  }
  return d;
}

}  // namespace topspin::vision::nodes
