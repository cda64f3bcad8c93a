// Report tables of a PredictionEvaluation: markdown for docs/results/ and the per-flight CSV
// files.
//
// Consumes: an EvaluationResult and ReportOptions (title, the cutoff of the Table 4.6 / III
//           analogues, display names, which sources are the "with spin" / "without spin" pairs).
// Produces (format_markdown):
//   1. hitting point at the plane by label, observations up to the main cutoff (Table 4.6
//      analogue): mean position error [mm] / mean time error [ms] per source, with the
//      dissertation's best position figure and whether every source beats it;
//   2. by cutoff (Appendix A Tables 1-2 analogue): bounce and hitting point/time errors, mean
//      and standard deviation, flights, predictions missing or failing;
//   3. bounce point by label (Table III analogue): mean +- std per source; with spin_pairs, the
//      ratio without/with spin and the dissertation's figures;
//   4. spin classification by the nearest label median (Table 4.4 analogue) and the medians in
//      rev/s (Table 4.5 analogue);
//   5. compute time per update of every timing source (mean, p50, p99, max in microseconds);
//   with the truth's spin, the spin error against it per label (median and mean, rad/s).
// format_logo_markdown: the logo methods per crop (Table 4.3 analogue).
// write_flight_rows_csv / write_spin_rows_csv: one row per flight x source x cutoff (errors,
// predicted and true bounce and hitting point), one row per flight x spin source.
#pragma once

#include <map>
#include <ostream>
#include <string>
#include <utility>
#include <vector>

#include "topspin/eval/logo_evaluation.h"
#include "topspin/eval/prediction_evaluation.h"

namespace topspin::eval {

struct ReportOptions {
  std::string title = "Prediction evaluation";
  // Cutoff of the Table 4.6 and Table III analogues. Default "net".
  std::string main_cutoff = "net";
  // Hitting plane x [m] (for the headings). Default 0.1.
  double plane_x = 0.1;
  // Shown names of sources ("est_lm.trajectory" -> "LM"); unlisted sources show as given.
  std::map<std::string, std::string> display_names;
  // (with spin, without spin) source pairs for the Table III ratio.
  std::vector<std::pair<std::string, std::string>> spin_pairs;
  // Compare with the dissertation's figures where the labels are the nine machine settings.
  bool dissertation_reference = true;
  // Sources that must beat the dissertation's best figure of a setting for its "goal met"
  // column; empty: every source.
  std::vector<std::string> goal_sources;
  // Free text put under the title (how the numbers were produced).
  std::string preamble;
};

std::string format_markdown(const EvaluationResult& result, const ReportOptions& options);
void write_flight_rows_csv(std::ostream& out, const EvaluationResult& result);
void write_spin_rows_csv(std::ostream& out, const EvaluationResult& result);
// The Table 4.3 analogue of the logo sources (empty without any), with their time per crop from
// the timing sources of the same names.
std::string format_logo_markdown(const std::map<std::string, LogoSourceStats>& logo,
                                 const std::map<std::string, TimingStats>& timing, const ReportOptions& options);

}  // namespace topspin::eval
