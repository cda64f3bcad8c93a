// Calibration boards: spec strings, geometry and detection (calibration_target.h).
#include "topspin/vision/calibration_target.h"

#include <algorithm>
#include <charconv>
#include <cstdio>
#include <cmath>
#include <opencv2/aruco/charuco.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <utility>

namespace topspin::vision {
namespace {

struct DictionaryName {
  const char* name;
  cv::aruco::PREDEFINED_DICTIONARY_NAME id;
};

constexpr DictionaryName kDictionaries[] = {
    {"DICT_4X4_50", cv::aruco::DICT_4X4_50},         {"DICT_4X4_100", cv::aruco::DICT_4X4_100},
    {"DICT_4X4_250", cv::aruco::DICT_4X4_250},       {"DICT_4X4_1000", cv::aruco::DICT_4X4_1000},
    {"DICT_5X5_50", cv::aruco::DICT_5X5_50},         {"DICT_5X5_100", cv::aruco::DICT_5X5_100},
    {"DICT_5X5_250", cv::aruco::DICT_5X5_250},       {"DICT_5X5_1000", cv::aruco::DICT_5X5_1000},
    {"DICT_6X6_50", cv::aruco::DICT_6X6_50},         {"DICT_6X6_100", cv::aruco::DICT_6X6_100},
    {"DICT_6X6_250", cv::aruco::DICT_6X6_250},       {"DICT_6X6_1000", cv::aruco::DICT_6X6_1000},
    {"DICT_7X7_50", cv::aruco::DICT_7X7_50},         {"DICT_7X7_100", cv::aruco::DICT_7X7_100},
    {"DICT_7X7_250", cv::aruco::DICT_7X7_250},       {"DICT_7X7_1000", cv::aruco::DICT_7X7_1000},
    {"DICT_ARUCO_ORIGINAL", cv::aruco::DICT_ARUCO_ORIGINAL},
    {"DICT_APRILTAG_16h5", cv::aruco::DICT_APRILTAG_16h5},
    {"DICT_APRILTAG_25h9", cv::aruco::DICT_APRILTAG_25h9},
    {"DICT_APRILTAG_36h10", cv::aruco::DICT_APRILTAG_36h10},
    {"DICT_APRILTAG_36h11", cv::aruco::DICT_APRILTAG_36h11},
};

const DictionaryName* find_dictionary(const std::string& name) {
  for (const auto& d : kDictionaries) {
    if (name == d.name) return &d;
  }
  return nullptr;
}

// Markers a ChArUco board of cols x rows squares carries (one per white square).
int charuco_markers(int cols, int rows) { return (cols * rows) / 2; }

// Corner grid of the board: gcols x grows points, id = i * gcols + j at (x0 + j s, y0 + i s).
struct CornerGrid {
  int gcols = 0, grows = 0;
  double origin = 0, step = 0;
};

CornerGrid corner_grid(const BoardSpec& s) {
  if (s.type == BoardType::chessboard) return {s.cols, s.rows, 0.0, s.square_m};
  return {s.cols - 1, s.rows - 1, s.square_m, s.square_m};  // ChArUco: inner corners only
}

cv::Ptr<cv::aruco::CharucoBoard> make_charuco(const BoardSpec& s) {
  const auto* d = find_dictionary(s.dictionary);
  const cv::Ptr<cv::aruco::Dictionary> dict = cv::aruco::getPredefinedDictionary(d->id);
  return cv::aruco::CharucoBoard::create(s.cols, s.rows, static_cast<float>(s.square_m), static_cast<float>(s.marker_m),
                                         dict);
}

[[noreturn]] void spec_fail(const std::string& text, int field, const char* what, const std::string& problem) {
  throw std::invalid_argument("board spec '" + text + "': field " + std::to_string(field) + " (" + what + "): " + problem);
}

std::vector<std::string> split(const std::string& text, char sep) {
  std::vector<std::string> out;
  std::size_t start = 0;
  while (true) {
    const std::size_t p = text.find(sep, start);
    out.push_back(text.substr(start, p == std::string::npos ? std::string::npos : p - start));
    if (p == std::string::npos) break;
    start = p + 1;
  }
  return out;
}

bool parse_int(const std::string& s, int* v) {
  const auto res = std::from_chars(s.data(), s.data() + s.size(), *v);
  return !s.empty() && res.ec == std::errc() && res.ptr == s.data() + s.size();
}

double parse_length(const std::string& text, int field, const char* what, const std::string& s) {
  double v = 0;
  const auto res = std::from_chars(s.data(), s.data() + s.size(), v);
  if (s.empty() || res.ec != std::errc() || res.ptr != s.data() + s.size() || !std::isfinite(v)) {
    spec_fail(text, field, what, "expected a length in metres such as 0.025, got '" + s + "'");
  }
  if (!(v > 0) || v > 10) spec_fail(text, field, what, "must be in (0, 10] m, got " + s);
  return v;
}

// Mean grey level in a small disc around p (clipped to the image); -1 if outside.
double patch_mean(const cv::Mat& grey, const cv::Point2f& p, double radius) {
  const int r = std::max(1, static_cast<int>(std::lround(radius)));
  const cv::Rect box = cv::Rect(static_cast<int>(std::lround(p.x)) - r, static_cast<int>(std::lround(p.y)) - r, 2 * r + 1,
                                2 * r + 1) &
                       cv::Rect(0, 0, grey.cols, grey.rows);
  if (box.area() <= 0) return -1;
  return cv::mean(grey(box))[0];
}

// Makes a full chessboard's labelling unique (see the header): right-handed in the image, and
// for boards that a half turn does not map onto themselves, corner 0 next to the dark outer
// square. The detectors may start at any corner.
void normalise_chessboard(std::vector<cv::Point2f>& c, const cv::Mat& grey, int cols, int rows) {
  const auto at = [&](int i, int j) -> cv::Point2f& { return c[static_cast<std::size_t>(i * cols + j)]; };
  const cv::Point2f ex = at(0, cols - 1) - at(0, 0);
  const cv::Point2f ey = at(rows - 1, 0) - at(0, 0);
  if (ex.x * ey.y - ex.y * ey.x < 0) {
    std::vector<cv::Point2f> flipped(c.size());
    for (int i = 0; i < rows; ++i) {
      for (int j = 0; j < cols; ++j) flipped[static_cast<std::size_t>(i * cols + j)] = at(rows - 1 - i, j);
    }
    c = std::move(flipped);
  }
  if ((cols + rows) % 2 == 0) return;  // validate() rejects these for chessboards
  // The squares inside the grid at its first and last corner have opposite colours. (The outer
  // squares would do as well on a complete print, but many boards cut them off or frame them.)
  std::vector<cv::Point2f> board, img;
  for (int i = 0; i < rows; ++i) {
    for (int j = 0; j < cols; ++j) {
      board.emplace_back(static_cast<float>(j), static_cast<float>(i));
      img.push_back(at(i, j));
    }
  }
  const cv::Mat h = cv::findHomography(board, img, 0);
  if (h.empty()) return;
  const std::vector<cv::Point2f> probe = {{0.5f, 0.5f}, {cols - 1.5f, rows - 1.5f}, {0.0f, 0.0f}, {0.5f, 0.0f}};
  std::vector<cv::Point2f> probe_img;
  cv::perspectiveTransform(probe, probe_img, h);
  const double half_square = cv::norm(probe_img[3] - probe_img[2]);
  const double first = patch_mean(grey, probe_img[0], 0.4 * half_square);
  const double last = patch_mean(grey, probe_img[1], 0.4 * half_square);
  if (first < 0 || last < 0 || first <= last) return;
  std::reverse(c.begin(), c.end());  // the half turn: (i, j) -> (rows-1-i, cols-1-j)
}

}  // namespace

const char* to_string(BoardType type) {
  switch (type) {
    case BoardType::circles: return "circles";
    case BoardType::chessboard: return "chessboard";
    case BoardType::charuco: return "charuco";
  }
  return "?";
}

int BoardSpec::point_count() const {
  if (type == BoardType::circles) return circles.count();
  const CornerGrid g = corner_grid(*this);
  return g.gcols * g.grows;
}

std::vector<Eigen::Vector3d> BoardSpec::object_points() const {
  if (type == BoardType::circles) return circles.object_points();
  const CornerGrid g = corner_grid(*this);
  std::vector<Eigen::Vector3d> pts;
  pts.reserve(static_cast<std::size_t>(g.gcols * g.grows));
  for (int i = 0; i < g.grows; ++i) {
    for (int j = 0; j < g.gcols; ++j) pts.emplace_back(g.origin + j * g.step, g.origin + i * g.step, 0.0);
  }
  return pts;
}

std::vector<CircleGridSpec::Neighbour> BoardSpec::neighbours() const {
  if (type == BoardType::circles) return circles.neighbours();
  const CornerGrid g = corner_grid(*this);
  std::vector<CircleGridSpec::Neighbour> out;
  const double diag = g.step * std::sqrt(2.0);
  const auto id = [&](int i, int j) { return i * g.gcols + j; };
  for (int i = 0; i < g.grows; ++i) {
    for (int j = 0; j < g.gcols; ++j) {
      if (j + 1 < g.gcols) out.push_back({id(i, j), id(i, j + 1), g.step});
      if (i + 1 < g.grows) out.push_back({id(i, j), id(i + 1, j), g.step});
      if (i + 1 < g.grows && j + 1 < g.gcols) out.push_back({id(i, j), id(i + 1, j + 1), diag});
      if (i + 1 < g.grows && j > 0) out.push_back({id(i, j), id(i + 1, j - 1), diag});
    }
  }
  return out;
}

std::string BoardSpec::to_spec_string() const {
  const auto num = [](double v) {
    char buf[64];
    const auto res = std::to_chars(buf, buf + sizeof buf, v);
    return std::string(buf, res.ptr);
  };
  switch (type) {
    case BoardType::circles:
      return "circles:" + std::to_string(circles.cols) + "x" + std::to_string(circles.rows) + ":" + num(circles.spacing_m);
    case BoardType::chessboard:
      return "chessboard:" + std::to_string(cols) + "x" + std::to_string(rows) + ":" + num(square_m);
    case BoardType::charuco:
      return "charuco:" + std::to_string(cols) + "x" + std::to_string(rows) + ":" + num(square_m) + ":" + num(marker_m) +
             ":" + dictionary;
  }
  return {};
}

void BoardSpec::validate() const {
  switch (type) {
    case BoardType::circles:
      circles.validate();
      return;
    case BoardType::chessboard:
      if (cols < 3 || rows < 3 || cols > 100 || rows > 100) {
        throw std::invalid_argument("chessboard: inner corners per row and column must be in 3..100");
      }
      if ((cols + rows) % 2 == 0) {
        throw std::invalid_argument("chessboard " + std::to_string(cols) + "x" + std::to_string(rows) +
                                    ": a half turn maps this board onto itself, so cameras could label it differently;"
                                    " use one odd and one even count of inner corners (such as 9x6)");
      }
      if (!(square_m > 0) || !std::isfinite(square_m)) throw std::invalid_argument("chessboard: square must be > 0 m");
      return;
    case BoardType::charuco: {
      if (cols < 3 || rows < 3 || cols > 100 || rows > 100) {
        throw std::invalid_argument("charuco: squares per row and column must be in 3..100");
      }
      if (!(square_m > 0) || !std::isfinite(square_m)) throw std::invalid_argument("charuco: square must be > 0 m");
      if (!(marker_m > 0) || !(marker_m < square_m)) {
        throw std::invalid_argument("charuco: marker must be > 0 m and smaller than the square");
      }
      const auto* d = find_dictionary(dictionary);
      if (!d) throw std::invalid_argument("charuco: unknown dictionary '" + dictionary + "'");
      const int have = cv::aruco::getPredefinedDictionary(d->id)->bytesList.rows;
      if (charuco_markers(cols, rows) > have) {
        throw std::invalid_argument("charuco: a " + std::to_string(cols) + "x" + std::to_string(rows) + " board needs " +
                                    std::to_string(charuco_markers(cols, rows)) + " markers, " + dictionary + " has " +
                                    std::to_string(have));
      }
      return;
    }
  }
}

BoardSpec parse_board_spec(const std::string& text) {
  const auto f = split(text, ':');
  BoardSpec s;
  const std::string& kind = f[0];
  std::size_t expected = 0;
  const char* layout = "";
  if (kind == "circles") {
    s.type = BoardType::circles;
    expected = 3;
    layout = "circles:COLSxROWS:SPACING_M";
  } else if (kind == "chessboard") {
    s.type = BoardType::chessboard;
    expected = 3;
    layout = "chessboard:COLSxROWS:SQUARE_M";
  } else if (kind == "charuco") {
    s.type = BoardType::charuco;
    expected = 5;
    layout = "charuco:COLSxROWS:SQUARE_M:MARKER_M:DICTIONARY";
  } else {
    spec_fail(text, 1, "type", "expected circles, chessboard or charuco, got '" + kind + "'");
  }
  if (f.size() != expected) {
    throw std::invalid_argument("board spec '" + text + "': expected " + std::to_string(expected) + " fields " + layout +
                                ", got " + std::to_string(f.size()));
  }
  const auto dims = split(f[1], 'x');
  int cols = 0, rows = 0;
  if (dims.size() != 2 || !parse_int(dims[0], &cols) || !parse_int(dims[1], &rows)) {
    spec_fail(text, 2, "COLSxROWS", "expected two integers such as 9x6, got '" + f[1] + "'");
  }
  const int lo = s.type == BoardType::circles ? 2 : 3;
  if (cols < lo || rows < lo || cols > 100 || rows > 100) {
    spec_fail(text, 2, "COLSxROWS", "each count must be in " + std::to_string(lo) + "..100, got '" + f[1] + "'");
  }
  if (s.type == BoardType::circles) {
    s.circles.cols = cols;
    s.circles.rows = rows;
    s.circles.spacing_m = parse_length(text, 3, "SPACING_M", f[2]);
    // Diameter and margin matter only for rendering; keep them consistent with the spacing.
    s.circles.circle_diameter_m = 0.75 * s.circles.spacing_m;
    s.circles.margin_m = std::max(s.circles.margin_m, s.circles.circle_diameter_m);
  } else {
    s.cols = cols;
    s.rows = rows;
    s.square_m = parse_length(text, 3, "SQUARE_M", f[2]);
    if (s.type == BoardType::chessboard && (cols + rows) % 2 == 0) {
      spec_fail(text, 2, "COLSxROWS",
                "a half turn maps a " + f[1] + " board onto itself (cameras could label it differently); use one odd "
                "and one even count such as 9x6");
    }
  }
  if (s.type == BoardType::charuco) {
    s.marker_m = parse_length(text, 4, "MARKER_M", f[3]);
    if (!(s.marker_m < s.square_m)) spec_fail(text, 4, "MARKER_M", "the marker must be smaller than the square");
    s.dictionary = f[4];
    if (!find_dictionary(s.dictionary)) {
      spec_fail(text, 5, "DICTIONARY", "unknown dictionary '" + f[4] + "' (DICT_4X4_50 ... DICT_7X7_1000, "
                "DICT_ARUCO_ORIGINAL, DICT_APRILTAG_16h5/25h9/36h10/36h11)");
    }
    try {
      s.validate();
    } catch (const std::invalid_argument& e) {
      spec_fail(text, 5, "DICTIONARY", e.what());
    }
  }
  return s;
}

BoardDetection detect_board(const cv::Mat& image, const BoardSpec& spec, const BoardDetectOptions& options) {
  spec.validate();
  BoardDetection out;
  const cv::Mat grey = image.empty() ? cv::Mat() : to_grey_8bit(image);
  if (grey.empty()) {
    out.reason = "empty or unsupported image";
    return out;
  }
  try {
    if (spec.type == BoardType::circles) {
      const auto c = detect_circle_grid(grey, spec.circles);
      if (!c) {
        out.reason = "circle grid not found";
        return out;
      }
      out.points = *c;
    } else if (spec.type == BoardType::chessboard) {
      const cv::Size pattern(spec.cols, spec.rows);
      std::vector<cv::Point2f> corners;
      bool found = cv::findChessboardCornersSB(grey, pattern, corners, cv::CALIB_CB_NORMALIZE_IMAGE | cv::CALIB_CB_ACCURACY);
      if (!found) {
        // The classic detector, at 1x and 2x like OpenCV's stereo_calib sample, with sub-pixel
        // refinement on the original image.
        for (int scale = 1; scale <= 2 && !found; ++scale) {
          cv::Mat timg = grey;
          if (scale > 1) cv::resize(grey, timg, cv::Size(), scale, scale, cv::INTER_LINEAR_EXACT);
          found = cv::findChessboardCorners(timg, pattern, corners, cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE);
          if (found && scale > 1) {
            for (auto& p : corners) p *= 1.0f / static_cast<float>(scale);
          }
        }
        if (found) {
          cv::cornerSubPix(grey, corners, cv::Size(11, 11), cv::Size(-1, -1),
                           cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 30, 0.01));
        }
      }
      if (!found || static_cast<int>(corners.size()) != spec.point_count()) {
        out.reason = "chessboard not found";
        return out;
      }
      normalise_chessboard(corners, grey, spec.cols, spec.rows);
      if (options.max_edge_width_px > 0) {
        const cv::Scalar sharp = cv::estimateChessboardSharpness(grey, pattern, corners);
        out.edge_width_px = sharp[0];
        if (!(sharp[0] <= options.max_edge_width_px)) {
          char text[128];
          std::snprintf(text, sizeof text, "blurred: chessboard edges %.1f px wide, limit %.1f px", sharp[0],
                        options.max_edge_width_px);
          out.reason = text;
          return out;
        }
      }
      for (const auto& p : corners) out.points.emplace_back(p.x, p.y);
    } else {
      const cv::Ptr<cv::aruco::CharucoBoard> board = make_charuco(spec);
      std::vector<std::vector<cv::Point2f>> marker_corners, rejected;
      std::vector<int> marker_ids;
      const cv::Ptr<cv::aruco::DetectorParameters> params = cv::aruco::DetectorParameters::create();
      cv::aruco::detectMarkers(grey, board->dictionary, marker_corners, marker_ids, params, rejected);
      if (marker_ids.empty()) {
        out.reason = "no " + spec.dictionary + " marker found";
        return out;
      }
      cv::aruco::refineDetectedMarkers(grey, board, marker_corners, marker_ids, rejected);
      std::vector<cv::Point2f> corners;
      std::vector<int> ids;
      const int n = marker_ids.empty() ? 0
                                       : cv::aruco::interpolateCornersCharuco(marker_corners, marker_ids, grey, board,
                                                                               corners, ids);
      if (n < options.min_charuco_corners) {
        out.reason = "too few ChArUco corners: " + std::to_string(n) + " (from " + std::to_string(marker_ids.size()) +
                     " markers), need " + std::to_string(options.min_charuco_corners);
        return out;
      }
      if (cv::aruco::testCharucoCornersCollinear(board, ids)) {
        out.reason = "ChArUco corners all on one line";
        return out;
      }
      // OpenCV 4.6's interpolation shifts its cornerSubPix result by +0.5 px in x and y (fixed
      // upstream later). Refining again from there on the image converges to the saddle point
      // itself; the window stays inside the square, clear of the nearest marker corner.
      for (std::size_t i = 0; i < corners.size(); ++i) {
        double nearest = 1e18;
        for (const auto& m : marker_corners) {
          for (const auto& q : m) nearest = std::min(nearest, static_cast<double>(cv::norm(q - corners[i])));
        }
        const int half = std::clamp(static_cast<int>(0.45 * nearest), 2, 12);
        std::vector<cv::Point2f> one = {corners[i]};
        cv::cornerSubPix(grey, one, cv::Size(half, half), cv::Size(-1, -1),
                         cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 50, 0.001));
        if (cv::norm(one[0] - corners[i]) < 2.0) corners[i] = one[0];
      }
      std::vector<std::pair<int, cv::Point2f>> sorted;
      for (std::size_t i = 0; i < ids.size(); ++i) sorted.emplace_back(ids[i], corners[i]);
      std::sort(sorted.begin(), sorted.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
      for (const auto& [id, p] : sorted) {
        if (!out.ids.empty() && out.ids.back() == id) continue;
        out.ids.push_back(id);
        out.points.emplace_back(p.x, p.y);
      }
      out.found = true;
      return out;
    }
  } catch (const cv::Exception& e) {
    out.points.clear();
    out.reason = std::string("OpenCV error during detection: ") + e.what();
    return out;
  }
  out.ids.resize(out.points.size());
  for (std::size_t i = 0; i < out.ids.size(); ++i) out.ids[i] = static_cast<int>(i);
  out.found = true;
  return out;
}

cv::Mat draw_charuco_board(const BoardSpec& spec, int square_px, int margin_px) {
  if (spec.type != BoardType::charuco) throw std::invalid_argument("draw_charuco_board: not a ChArUco board");
  spec.validate();
  if (square_px < 8 || margin_px < 0) throw std::invalid_argument("draw_charuco_board: square_px >= 8, margin_px >= 0");
  cv::Mat img;
  make_charuco(spec)->draw(cv::Size(spec.cols * square_px + 2 * margin_px, spec.rows * square_px + 2 * margin_px), img,
                           margin_px, 1);
  return img;
}

}  // namespace topspin::vision
