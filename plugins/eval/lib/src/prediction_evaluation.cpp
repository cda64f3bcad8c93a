#include "topspin/eval/prediction_evaluation.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>
#include <stdexcept>

namespace topspin::eval {
namespace {

const char* const kSettings[] = {"backspin_low", "backspin_medium", "backspin_high", "sidespin_low", "sidespin_medium",
                                 "sidespin_high", "topspin_low",    "topspin_medium", "topspin_high"};

// Last record with stamp <= t (records in stamp order) that passes `keep`.
template <class R, class Keep>
const R* last_before(const std::vector<R>& records, double t, Keep keep) {
  auto it = std::upper_bound(records.begin(), records.end(), t,
                             [](double v, const R& r) { return v < r.stamp; });
  while (it != records.begin()) {
    --it;
    if (keep(*it)) return &*it;
  }
  return nullptr;
}

}  // namespace

int setting_rank(const std::string& label) {
  for (int i = 0; i < 9; ++i)
    if (label == kSettings[i]) return i;
  return -1;
}

void EvaluationOptions::validate() const {
  std::set<std::string> names;
  for (const auto& c : cutoffs) {
    if (c.name.empty() || c.name == "bounce" || c.name == "all")
      throw std::invalid_argument("EvaluationOptions: cutoff names must be non-empty and not 'bounce' or 'all'");
    if (!std::isfinite(c.x)) throw std::invalid_argument("EvaluationOptions: cutoff '" + c.name + "' x is not finite");
    if (!names.insert(c.name).second) throw std::invalid_argument("EvaluationOptions: cutoff '" + c.name + "' twice");
  }
  if (spin_at != "bounce" && !names.count(spin_at))
    throw std::invalid_argument("EvaluationOptions: spin_at must be 'bounce' or a cutoff name, not '" + spin_at + "'");
  if (!spin_error_at.empty() && spin_error_at != "bounce" && !names.count(spin_error_at))
    throw std::invalid_argument("EvaluationOptions: spin_error_at must be empty, 'bounce' or a cutoff name, not '" +
                                spin_error_at + "'");
  if (!(min_spin_confidence >= 0 && min_spin_confidence <= 1))
    throw std::invalid_argument("EvaluationOptions: min_spin_confidence must be in [0, 1]");
}

double Stat::mean() const {
  if (values.empty()) return std::numeric_limits<double>::quiet_NaN();
  double s = 0;
  for (double v : values) s += v;
  return s / static_cast<double>(values.size());
}
double Stat::median() const { return quantile(0.5); }
double Stat::quantile(double q) const {
  if (values.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::vector<double> c = values;
  std::sort(c.begin(), c.end());
  const double pos = q * static_cast<double>(c.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(pos));
  const auto hi = std::min(lo + 1, c.size() - 1);
  return c[lo] + (pos - static_cast<double>(lo)) * (c[hi] - c[lo]);
}
double Stat::stddev() const {
  if (values.size() < 2) return 0;
  const double m = mean();
  double s = 0;
  for (double v : values) s += (v - m) * (v - m);
  return std::sqrt(s / static_cast<double>(values.size() - 1));
}

const ErrorStats* EvaluationResult::find(const std::string& source, const std::string& cutoff,
                                         const std::string& label) const {
  auto a = errors.find(source);
  if (a == errors.end()) return nullptr;
  auto b = a->second.find(cutoff);
  if (b == a->second.end()) return nullptr;
  auto c = b->second.find(label);
  return c == b->second.end() ? nullptr : &c->second;
}

PredictionEvaluation::PredictionEvaluation(EvaluationOptions options) : options_(std::move(options)) {
  options_.validate();
}

// Records are kept in stamp order (a stream delivers them so; a late one is inserted in place).
template <class R>
void insert_in_order(std::vector<R>& v, const R& r) {
  if (v.empty() || !(r.stamp < v.back().stamp)) {
    v.push_back(r);
    return;
  }
  v.insert(std::upper_bound(v.begin(), v.end(), r.stamp, [](double t, const R& x) { return t < x.stamp; }), r);
}

void PredictionEvaluation::add_prediction(const std::string& source, std::int64_t flight, const PredictionRecord& p) {
  insert_in_order(predictions_[source][flight], p);
}

void PredictionEvaluation::add_spin(const std::string& source, std::int64_t flight, const SpinRecord& s) {
  insert_in_order(spins_[source][flight], s);
}

void PredictionEvaluation::add_timing(const std::string& source, double seconds) {
  if (std::isfinite(seconds) && seconds >= 0) timings_[source].push_back(seconds);
}

FlightTruth& PredictionEvaluation::truth(std::int64_t flight) {
  FlightTruth& t = truths_[flight];
  t.cutoff_times.resize(options_.cutoffs.size());
  return t;
}

std::int64_t PredictionEvaluation::flight_at(double t) const {
  for (const auto& [id, truth] : truths_)
    if (truth.start_time && truth.end_time && t >= *truth.start_time && t <= *truth.end_time) return id;
  return -1;
}

EvaluationResult PredictionEvaluation::evaluate() const {
  EvaluationResult r;
  for (const auto& c : options_.cutoffs) r.cutoffs.push_back(c.name);
  // Sources: the given order first, then the rest alphabetically.
  for (const auto& s : order_)
    if (predictions_.count(s)) r.sources.push_back(s);
  for (const auto& [s, m] : predictions_)
    if (std::find(r.sources.begin(), r.sources.end(), s) == r.sources.end()) r.sources.push_back(s);
  for (const auto& s : order_)
    if (spins_.count(s)) r.spin_sources.push_back(s);
  for (const auto& [s, m] : spins_)
    if (std::find(r.spin_sources.begin(), r.spin_sources.end(), s) == r.spin_sources.end()) r.spin_sources.push_back(s);
  // Labels in table order.
  std::set<std::string> label_set;
  for (const auto& [id, t] : truths_)
    if (!t.label.empty()) label_set.insert(t.label);
  r.labels.assign(label_set.begin(), label_set.end());
  std::stable_sort(r.labels.begin(), r.labels.end(), [](const std::string& a, const std::string& b) {
    const int ra = setting_rank(a), rb = setting_rank(b);
    if (ra >= 0 && rb >= 0) return ra < rb;
    if ((ra >= 0) != (rb >= 0)) return ra >= 0;
    return a < b;
  });
  for (const auto& [id, t] : truths_) {
    ++r.flights;
    r.flights_with_bounce += t.has_bounce;
    r.flights_with_plane += t.has_plane;
  }

  static const std::vector<PredictionRecord> kNone;
  for (const auto& source : r.sources) {
    const auto& by_flight = predictions_.at(source);
    for (std::size_t ci = 0; ci < options_.cutoffs.size(); ++ci) {
      const std::string& cname = options_.cutoffs[ci].name;
      auto& per_label = r.errors[source][cname];
      for (const auto& [id, truth] : truths_) {
        if (!truth.has_bounce && !truth.has_plane) continue;
        const auto& tc = truth.cutoff_times[ci];
        if (!tc) continue;
        auto it = by_flight.find(id);
        const auto& records = it == by_flight.end() ? kNone : it->second;
        FlightRow row;
        row.flight = id;
        row.label = truth.label;
        row.source = source;
        row.cutoff = cname;
        row.cutoff_time = tc;
        row.truth = &truth;
        const PredictionRecord* p = last_before(records, *tc, [](const PredictionRecord& x) { return x.status != 1; });
        std::vector<ErrorStats*> targets = {&per_label["all"]};
        if (!truth.label.empty()) targets.push_back(&per_label[truth.label]);
        for (auto* e : targets) ++e->flights;
        if (!p) {
          for (auto* e : targets) ++e->no_prediction;
          r.rows.push_back(row);
          continue;
        }
        row.has_prediction = true;
        row.prediction = *p;
        if (truth.has_plane) {
          if (p->status == 0) {
            row.hit_error = (p->hit_point - truth.plane_point).norm();
            row.hit_time_error = std::abs(p->hit_time - truth.plane_time);
            for (auto* e : targets) {
              e->hit_pos.values.push_back(*row.hit_error);
              e->hit_time.values.push_back(*row.hit_time_error);
            }
          } else {
            for (auto* e : targets) ++e->hit_failed;
          }
        }
        if (truth.has_bounce) {
          if (p->has_bounce) {
            row.bounce_error = (p->bounce_point.head<2>() - truth.bounce_point.head<2>()).norm();
            row.bounce_time_error = std::abs(p->bounce_time - truth.bounce_time);
            for (auto* e : targets) {
              e->bounce_pos.values.push_back(*row.bounce_error);
              e->bounce_time.values.push_back(*row.bounce_time_error);
            }
          } else {
            for (auto* e : targets) ++e->bounce_failed;
          }
        }
        r.rows.push_back(row);
      }
    }
  }

  // Spin classification by the nearest label median (Table 4.4), and the spin error.
  auto cut_index = [this](const std::string& name) {
    for (std::size_t i = 0; i < options_.cutoffs.size(); ++i)
      if (options_.cutoffs[i].name == name) return static_cast<int>(i);
    return -1;
  };
  const int spin_cut = cut_index(options_.spin_at);
  const int error_cut = cut_index(options_.spin_error_at.empty() ? options_.spin_at : options_.spin_error_at);
  const bool error_at_bounce = (options_.spin_error_at.empty() ? options_.spin_at : options_.spin_error_at) == "bounce";
  // The last usable estimate of a flight at the cutoff (or its bounce, or its end).
  auto pick = [this](const std::map<std::int64_t, std::vector<SpinRecord>>& by_flight, std::int64_t id,
                     const FlightTruth& truth, int cut, bool at_bounce) -> const SpinRecord* {
    std::optional<double> t_pick;
    if (!at_bounce && cut >= 0) {
      t_pick = truth.cutoff_times[static_cast<std::size_t>(cut)];
    } else if (truth.has_bounce) {
      t_pick = truth.bounce_time;
    } else {
      t_pick = truth.end_time;
    }
    auto it = by_flight.find(id);
    if (!t_pick || it == by_flight.end()) return nullptr;
    const double min_conf = options_.min_spin_confidence;
    return last_before(it->second, *t_pick, [min_conf](const SpinRecord& x) { return x.confidence >= min_conf; });
  };
  for (const auto& source : r.spin_sources) {
    const auto& by_flight = spins_.at(source);
    std::map<std::string, std::vector<std::pair<std::int64_t, const SpinRecord*>>> picked;
    std::map<std::int64_t, const FlightTruth*> truth_of;
    std::map<std::int64_t, const SpinRecord*> for_error;
    auto& stats = r.spin[source];
    for (const auto& [id, truth] : truths_) {
      if (truth.label.empty()) continue;
      const SpinRecord* s = pick(by_flight, id, truth, spin_cut, options_.spin_at == "bounce");
      if (const SpinRecord* e = pick(by_flight, id, truth, error_cut, error_at_bounce)) for_error[id] = e;
      if (!s) {
        ++stats[truth.label].missing;
        ++stats["all"].missing;
        continue;
      }
      picked[truth.label].emplace_back(id, s);
      truth_of[id] = &truth;
    }
    for (auto& [label, list] : picked) {
      Eigen::Vector3d med;
      for (int a = 0; a < 3; ++a) {
        Stat st;
        for (const auto& [id, s] : list) st.values.push_back(s->spin(a));
        med(a) = st.median();
      }
      stats[label].median = med;
    }
    for (const auto& [label, list] : picked) {
      for (const auto& [id, s] : list) {
        std::string best;
        double best_d = std::numeric_limits<double>::infinity();
        for (const auto& [other, l2] : picked) {
          const double d = (s->spin - stats[other].median).norm();
          if (d < best_d) {
            best_d = d;
            best = other;
          }
        }
        SpinClassRow row;
        row.truth = truth_of.at(id);
        row.flight = id;
        row.label = label;
        row.source = source;
        row.predicted = best;
        row.spin = s->spin;
        row.confidence = s->confidence;
        row.correct = best == label;
        r.spin_rows.push_back(row);
        for (const char* key : {label.c_str(), "all"}) {
          auto& st = stats[key];
          ++st.flights;
          st.correct += row.correct;
          const auto e = for_error.find(id);
          if (row.truth && row.truth->spin && e != for_error.end())
            st.spin_error.values.push_back((e->second->spin - *row.truth->spin).norm());
        }
      }
    }
  }

  for (const auto& [source, v] : timings_) {
    Stat s;
    s.values = v;
    TimingStats t;
    t.count = v.size();
    t.mean_us = s.mean() * 1e6;
    t.p50_us = s.quantile(0.5) * 1e6;
    t.p99_us = s.quantile(0.99) * 1e6;
    t.max_us = s.quantile(1.0) * 1e6;
    r.timing[source] = t;
  }
  return r;
}

}  // namespace topspin::eval
