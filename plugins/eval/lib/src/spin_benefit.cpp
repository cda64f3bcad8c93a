#include "topspin/eval/spin_benefit.h"

#include <cmath>
#include <iomanip>
#include <stdexcept>
#include <tuple>

namespace topspin::eval {
namespace {

std::string csv_text(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

void add(SpinBenefitStats& s, const SpinBenefitRow& r) {
  ++s.flights;
  if (r.verdict > 0) ++s.helps;
  else if (r.verdict < 0) ++s.hurts;
  else ++s.ties;
  s.with_error.values.push_back(r.with_error);
  s.without_error.values.push_back(r.without_error);
  s.delta.values.push_back(r.delta());
}

}  // namespace

SpinBenefit evaluate_spin_benefit(const EvaluationResult& result,
                                  const std::vector<std::pair<std::string, std::string>>& pairs,
                                  double tie_tolerance) {
  if (!(tie_tolerance >= 0) || !std::isfinite(tie_tolerance))
    throw std::invalid_argument("spin benefit: tie_tolerance must be finite and >= 0");
  // (source, cutoff, flight) -> row
  std::map<std::tuple<std::string, std::string, std::int64_t>, const FlightRow*> by_key;
  for (const auto& r : result.rows) by_key[{r.source, r.cutoff, r.flight}] = &r;
  SpinBenefit out;
  for (const auto& [with, without] : pairs) {
    for (const auto& r : result.rows) {
      if (r.source != with) continue;
      // Observed past its bounce: the truth's bounce and plane crossing come from the
      // post-bounce observations.
      if (!r.truth || !r.truth->has_bounce || !r.truth->has_plane) continue;
      const auto it = by_key.find({without, r.cutoff, r.flight});
      if (it == by_key.end()) continue;
      const FlightRow& o = *it->second;
      auto& s_label = out.stats[with][r.cutoff][r.label];
      auto& s_all = out.stats[with][r.cutoff]["all"];
      if (!r.has_prediction && !o.has_prediction) continue;
      if (!r.hit_error || !o.hit_error) {
        if (!r.hit_error) { ++s_label.failed_with; ++s_all.failed_with; }
        if (!o.hit_error) { ++s_label.failed_without; ++s_all.failed_without; }
        continue;
      }
      SpinBenefitRow b;
      b.flight = r.flight;
      b.label = r.label;
      b.with_source = with;
      b.without_source = without;
      b.cutoff = r.cutoff;
      b.with_error = *r.hit_error;
      b.without_error = *o.hit_error;
      b.with_bounce_error = r.bounce_error;
      b.without_bounce_error = o.bounce_error;
      b.verdict = std::abs(b.delta()) <= tie_tolerance ? 0 : (b.delta() < 0 ? 1 : -1);
      add(s_label, b);
      if (r.label != "all") add(s_all, b);
      out.rows.push_back(std::move(b));
    }
  }
  return out;
}

void write_spin_benefit_csv(std::ostream& out, const SpinBenefit& benefit) {
  out << "flight,label,cutoff,with_source,without_source,with_hit_error_m,without_hit_error_m,delta_m,"
         "with_bounce_error_m,without_bounce_error_m,verdict\n";
  const auto opt = [&](const std::optional<double>& v) {
    if (v) out << *v;
  };
  out << std::setprecision(9);
  for (const auto& r : benefit.rows) {
    out << r.flight << ',' << csv_text(r.label) << ',' << csv_text(r.cutoff) << ',' << csv_text(r.with_source) << ','
        << csv_text(r.without_source) << ','
        << r.with_error << ',' << r.without_error << ',' << r.delta() << ',';
    opt(r.with_bounce_error);
    out << ',';
    opt(r.without_bounce_error);
    out << ',' << (r.verdict > 0 ? "helps" : r.verdict < 0 ? "hurts" : "tie") << '\n';
  }
}

}  // namespace topspin::eval
