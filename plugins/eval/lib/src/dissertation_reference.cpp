#include "topspin/eval/dissertation_reference.h"

#include <algorithm>
#include <array>
#include <map>

namespace topspin::eval {

double Table46Row::best_pos() const { return std::min({poly_pos, lm_pos, ekf_pos}); }

std::optional<Table46Row> dissertation_table_4_6(const std::string& s) {
  static const std::map<std::string, Table46Row> kRows = {
      {"topspin_low", {46.2, 21.3, 39.4, 25.0, 15.0, 30.8}},
      {"topspin_medium", {33.7, 13.7, 23.2, 15.7, 31.1, 22.7}},
      {"topspin_high", {46.2, 7.2, 22.6, 10.0, 39.0, 17.6}},
      {"backspin_low", {72.6, 30.8, 61.2, 25.7, 91.6, 15.2}},
      {"backspin_medium", {42.3, 18.4, 29.0, 11.3, 19.8, 21.1}},
      {"backspin_high", {95.9, 11.1, 85.5, 13.4, 98.8, 21.9}},
      {"sidespin_low", {32.5, 18.6, 23.7, 18.2, 103.0, 24.2}},
      {"sidespin_medium", {30.5, 19.4, 29.2, 21.7, 170.1, 34.2}},
      {"sidespin_high", {38.5, 25.4, 36.5, 24.4, 176.0, 35.5}},
  };
  auto it = kRows.find(s);
  if (it == kRows.end()) return std::nullopt;
  return it->second;
}

std::optional<Table3Row> dissertation_table_iii(const std::string& s) {
  static const std::map<std::string, Table3Row> kRows = {
      {"backspin_low", {10.28, 5.09, 36.78, 6.57}},   {"backspin_medium", {27.02, 11.22, 125.76, 17.08}},
      {"backspin_high", {43.37, 32.14, 170.75, 25.15}}, {"sidespin_low", {9.68, 5.56, 43.15, 7.99}},
      {"sidespin_medium", {16.35, 10.47, 82.74, 13.82}}, {"sidespin_high", {27.99, 9.80, 108.24, 11.23}},
      {"topspin_low", {19.01, 5.62, 90.10, 16.96}},    {"topspin_medium", {23.36, 11.24, 167.17, 14.76}},
      {"topspin_high", {86.84, 52.70, 338.28, 31.00}},
  };
  auto it = kRows.find(s);
  if (it == kRows.end()) return std::nullopt;
  return it->second;
}

std::optional<double> dissertation_table_4_4_trajectory(const std::string& s) {
  static const std::map<std::string, double> kRows = {
      {"backspin_low", 100.0}, {"backspin_medium", 58.0}, {"backspin_high", 60.0},
      {"sidespin_low", 100.0}, {"sidespin_medium", 94.0}, {"sidespin_high", 100.0},
      {"topspin_low", 86.0},   {"topspin_medium", 96.0},  {"topspin_high", 100.0},
  };
  auto it = kRows.find(s);
  if (it == kRows.end()) return std::nullopt;
  return it->second;
}

std::optional<double> dissertation_table_4_4(SpinMethod method, const std::string& s) {
  // Columns: background subtraction, + segment fit, CNN, trajectory fitting.
  static const std::map<std::string, std::array<double, 4>> kRows = {
      {"backspin_low", {88.0, 94.0, 96.0, 100.0}},   {"backspin_medium", {84.0, 92.0, 94.0, 58.0}},
      {"backspin_high", {70.0, 86.0, 80.0, 60.0}},   {"sidespin_low", {94.0, 98.0, 98.0, 100.0}},
      {"sidespin_medium", {68.0, 58.0, 74.0, 94.0}}, {"sidespin_high", {60.0, 68.0, 66.0, 100.0}},
      {"topspin_low", {84.0, 90.0, 88.0, 86.0}},     {"topspin_medium", {78.0, 86.0, 88.0, 96.0}},
      {"topspin_high", {90.0, 96.0, 96.0, 100.0}},   {"all", {79.6, 85.3, 86.7, 88.2}},
  };
  auto it = kRows.find(s);
  if (it == kRows.end()) return std::nullopt;
  return it->second[static_cast<std::size_t>(method)];
}

Table43Row dissertation_table_4_3(SpinMethod method) {
  switch (method) {
    case SpinMethod::kBackgroundSubtraction: return {std::nullopt, 5.77, 0.3, "CPU"};
    case SpinMethod::kSegmentFit: return {std::nullopt, 5.06, 0.3, "CPU"};
    case SpinMethod::kCnn: return {20.14, 4.23, 3.7, "GPU"};
    case SpinMethod::kTrajectory: break;
  }
  return {std::nullopt, 0.0, 0.0, ""};
}

}  // namespace topspin::eval
