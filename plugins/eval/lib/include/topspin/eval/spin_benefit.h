// SpinBenefit: per flight, does the spin estimate help the prediction?
//
// Consumes: an EvaluationResult (its FlightRow list: one row per flight x source x cutoff with
//           the hitting-point and bounce errors against the flight's own later part) and the
//           'with_spin_source = without_spin_source' pairs of the evaluator (spin_pairs): two
//           chains that differ only in the spin they are given (the Magnus fit vs zero).
// Produces: one SpinBenefitRow per pair, cutoff and flight observed past its bounce (the truth
//           has the first bounce and the hitting-plane crossing after it, both measured from
//           the post-bounce observations) where both chains predicted a hitting point: the
//           post-bounce prediction error with the fitted spin and with zero spin (the distance
//           at the hitting plane, and the bounce-point distance where both have one), their
//           difference, and whether the spin helps (smaller error by more than tie_tolerance)
//           or hurts; and per pair, cutoff and label (and "all") the counts and error means.
// A flight where one chain has no hitting point is counted in failed_with / failed_without
// instead (it says nothing about the spin's size, but is a failure of that chain).
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <ostream>
#include <string>
#include <utility>
#include <vector>

#include "topspin/eval/prediction_evaluation.h"

namespace topspin::eval {

struct SpinBenefitRow {
  std::int64_t flight = -1;
  std::string label, with_source, without_source, cutoff;
  double with_error = 0, without_error = 0;  // m, hitting point (3D at the plane)
  std::optional<double> with_bounce_error, without_bounce_error;  // m, bounce point (x-y)
  double delta() const { return with_error - without_error; }  // m, < 0: the spin helps
  int verdict = 0;  // +1 helps, -1 hurts, 0 tie (|delta| <= tie_tolerance)
};

struct SpinBenefitStats {
  int flights = 0;  // observed past the bounce, both chains with a hitting point
  int helps = 0, hurts = 0, ties = 0;
  int failed_with = 0, failed_without = 0;  // one chain without a hitting point
  Stat with_error, without_error, delta;    // m
};

struct SpinBenefit {
  std::vector<SpinBenefitRow> rows;
  // [with_spin_source][cutoff][label or "all"]
  std::map<std::string, std::map<std::string, std::map<std::string, SpinBenefitStats>>> stats;
};

// tie_tolerance [m] >= 0: a smaller difference counts as a tie. Pairs naming a source without
// rows give no rows (the evaluator validates the names).
SpinBenefit evaluate_spin_benefit(const EvaluationResult& result,
                                  const std::vector<std::pair<std::string, std::string>>& pairs,
                                  double tie_tolerance = 1e-4);

// CSV: flight,label,cutoff,with_source,without_source,with_hit_error_m,without_hit_error_m,
// delta_m,with_bounce_error_m,without_bounce_error_m,verdict (helps / hurts / tie).
void write_spin_benefit_csv(std::ostream& out, const SpinBenefit& benefit);

}  // namespace topspin::eval
