// Learning curves and the Table I analogue of a drill, from the referee's per-stroke outcomes
// (docs/learning.md "Drills").
//
// Consumes: the CSV that core/CsvSink writes from sim/BallWorld.outcomes (topspin.StrokeOutcome:
//           columns `hit`, `returned`, `error_to_target` [m] and, optional, `result`: the
//           referee's verdict as topspin.StrokeOutcome::Result's number, 0 returned, 1 missed,
//           2 own_half, 3 out, 4 net, 5 volley, 6 double_hit).
// Produces: per stroke the running hit rate, return rate and mean error to the goal of the
//           returned balls over the last 30 and 50 strokes (a CSV), a plot of them (PNG), and the
//           last-50 / warm-up (first 30) summary the Table I analogue is made of.
// Errors: std::runtime_error naming the file and line (missing column, malformed number).
#pragma once

#include <iosfwd>
#include <string>
#include <vector>

namespace topspin::policy {

struct DrillStroke {
  bool hit = false;
  bool returned = false;
  double error_to_goal = 0;  // m; meaningful when returned
  std::string result;        // the referee's verdict's name ("" without a `result` column)
};

struct DrillWindow {
  int strokes = 0;
  double hit_rate = 0;      // [0, 1]
  double return_rate = 0;   // [0, 1]
  double error_mm = 0;      // mean error to the goal of the returned balls; NaN when none returned
};

// The name of a `result` number (topspin.StrokeOutcome::Result: "returned", "own_half", ...);
// throws std::runtime_error for a number that names no result.
std::string stroke_result_name(long long code);

// Reads an outcomes CSV (see above). Throws std::runtime_error("<path>:<line>: ...").
std::vector<DrillStroke> read_drill_outcomes(const std::string& path);

// The statistics of strokes [begin, end) (clamped to the sequence).
DrillWindow drill_window(const std::vector<DrillStroke>& strokes, int begin, int end);

// Writes <stem>_curve.csv and <stem>_curve.png (running averages over 30 and 50 strokes).
void write_drill_curves(const std::vector<DrillStroke>& strokes, const std::string& stem, const std::string& title);

// topspin learn-curves OUTCOMES.csv... [--out DIR]: the curves of each file (next to it, or in DIR)
// and the Table I analogue as a markdown table on `out`. Exit codes 0 ok, 1 unreadable file, 2 usage.
int learn_curves_command(const std::vector<std::string>& args, std::ostream& out, std::ostream& err);

}  // namespace topspin::policy
