#include "topspin/eval/report_tables.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "topspin/eval/dissertation_reference.h"

namespace topspin::eval {
namespace {

constexpr double kTwoPi = 6.283185307179586;

std::string fmt(const char* f, double v) {
  if (!std::isfinite(v)) return "–";
  char buf[64];
  std::snprintf(buf, sizeof(buf), f, v);
  return buf;
}
std::string mm(const Stat& s) { return s.n() ? fmt("%.1f", 1000 * s.mean()) : "–"; }
std::string ms(const Stat& s) { return s.n() ? fmt("%.1f", 1000 * s.mean()) : "–"; }
std::string mm_pm(const Stat& s) {
  if (!s.n()) return "–";
  return fmt("%.1f", 1000 * s.mean()) + " ± " + fmt("%.1f", 1000 * s.stddev());
}

std::string shown(const ReportOptions& o, const std::string& source) {
  auto it = o.display_names.find(source);
  return it == o.display_names.end() ? source : it->second;
}

bool settings_labels(const EvaluationResult& r) {
  if (r.labels.empty()) return false;
  for (const auto& l : r.labels)
    if (setting_rank(l) < 0) return false;
  return true;
}

std::string failures(const ErrorStats& e, bool hit) {
  const int f = (hit ? e.hit_failed : e.bounce_failed) + e.no_prediction;
  return f > 0 ? " (" + std::to_string(f) + " failed)" : "";
}

std::string csv_num(double v, double scale = 1.0) {
  if (!std::isfinite(v)) return "";
  char buf[40];
  std::snprintf(buf, sizeof(buf), "%.9g", v * scale);
  return buf;
}
std::string csv_opt(const std::optional<double>& v, double scale = 1.0) { return v ? csv_num(*v, scale) : ""; }
std::string csv_text(const std::string& s) {
  if (s.find_first_of(",\"\r\n") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) {
    if (c == '"') out += '"';
    out += c;
  }
  return out + "\"";
}

}  // namespace

std::string format_markdown(const EvaluationResult& r, const ReportOptions& o) {
  std::ostringstream md;
  const bool settings = o.dissertation_reference && settings_labels(r);
  std::vector<std::string> rows = r.labels;
  rows.push_back("all");
  md << "# " << o.title << "\n\n";
  if (!o.preamble.empty()) md << o.preamble << "\n\n";
  md << r.flights << " flights; " << r.flights_with_bounce << " with a true bounce on the robot's half, "
     << r.flights_with_plane << " crossing the hitting plane x = " << fmt("%.2f", o.plane_x) << " m after it.\n\n";

  // 1. Table 4.6 analogue.
  if (!r.sources.empty()) {
    md << "## Hitting point, observations up to the cutoff '" << o.main_cutoff << "' (Table 4.6 analogue)\n\n"
       << "Mean position error [mm] / mean time error [ms] at the hitting plane"
       << (o.goal_sources.empty() ? std::string(".") : std::string("; the goal (beat the dissertation's best figure) is checked "
                                                                   "for the sources the evaluator was given as goal_sources."))
       << "\n\n| label |";
    for (const auto& s : r.sources) md << " " << shown(o, s) << " |";
    if (settings) md << " dissertation best [mm] | goal met |";
    md << "\n|---|";
    for (std::size_t i = 0; i < r.sources.size(); ++i) md << "---|";
    if (settings) md << "---|---|";
    md << "\n";
    for (const auto& label : rows) {
      md << "| " << label << " |";
      std::vector<std::string> missed;
      const auto ref = dissertation_table_4_6(label);
      for (const auto& s : r.sources) {
        const ErrorStats* e = r.find(s, o.main_cutoff, label);
        const bool goal = o.goal_sources.empty() ||
                          std::find(o.goal_sources.begin(), o.goal_sources.end(), s) != o.goal_sources.end();
        if (!e) {
          md << " – |";
          if (goal) missed.push_back(shown(o, s));
          continue;
        }
        md << " " << mm(e->hit_pos) << " / " << ms(e->hit_time) << failures(*e, true) << " |";
        if (goal && ref &&
            !(e->hit_pos.n() && 1000 * e->hit_pos.mean() < ref->best_pos() && e->hit_failed + e->no_prediction == 0))
          missed.push_back(shown(o, s));
      }
      if (settings) {
        if (ref) {
          std::string verdict = "yes";
          if (!missed.empty()) {
            verdict = "**no**:";
            for (std::size_t i = 0; i < missed.size(); ++i) verdict += (i ? ", " : " ") + missed[i];
          }
          md << " " << fmt("%.1f", ref->best_pos()) << " | " << verdict << " |";
        } else {
          md << " | |";
        }
      }
      md << "\n";
    }
    md << "\n";

    // 2. By cutoff (Appendix A Tables 1-2).
    md << "## Bounce and hitting point by cutoff (Appendix A Tables 1–2 analogue)\n\n"
       << "Mean ± standard deviation; bounce point error on the table plane (x, y), hitting point error at x = "
       << fmt("%.2f", o.plane_x) << " m.\n\n"
       << "| source | cutoff | bounce [mm] | bounce t [ms] | hitting point [mm] | hitting t [ms] | flights | no "
          "prediction | no bounce / no hit |\n|---|---|---|---|---|---|---|---|---|\n";
    for (const auto& s : r.sources)
      for (const auto& c : r.cutoffs) {
        const ErrorStats* e = r.find(s, c);
        if (!e) continue;
        md << "| " << shown(o, s) << " | " << c << " | " << mm_pm(e->bounce_pos) << " | " << mm_pm(e->bounce_time)
           << " | " << mm_pm(e->hit_pos) << " | " << mm_pm(e->hit_time) << " | " << e->flights << " | "
           << e->no_prediction << " | " << e->bounce_failed << " / " << e->hit_failed << " |\n";
      }
    md << "\n";

    // 3. Table III analogue.
    md << "## Bounce point by label, cutoff '" << o.main_cutoff << "' (Table III analogue)\n\n"
       << "Mean ± standard deviation [mm] of the predicted bounce point.\n\n| label |";
    for (const auto& s : r.sources) md << " " << shown(o, s) << " |";
    for (const auto& [with, without] : o.spin_pairs) md << " " << shown(o, without) << " / " << shown(o, with) << " |";
    if (settings) md << " dissertation with / without spin [mm] |";
    md << "\n|---|";
    for (std::size_t i = 0; i < r.sources.size() + o.spin_pairs.size(); ++i) md << "---|";
    if (settings) md << "---|";
    md << "\n";
    for (const auto& label : rows) {
      md << "| " << label << " |";
      for (const auto& s : r.sources) {
        const ErrorStats* e = r.find(s, o.main_cutoff, label);
        md << " " << (e ? mm_pm(e->bounce_pos) + failures(*e, false) : "–") << " |";
      }
      for (const auto& [with, without] : o.spin_pairs) {
        const ErrorStats* a = r.find(with, o.main_cutoff, label);
        const ErrorStats* b = r.find(without, o.main_cutoff, label);
        if (a && b && a->bounce_pos.n() && b->bounce_pos.n() && a->bounce_pos.mean() > 0)
          md << " " << fmt("%.2f×", b->bounce_pos.mean() / a->bounce_pos.mean()) << " |";
        else
          md << " – |";
      }
      if (settings) {
        const auto ref = dissertation_table_iii(label);
        md << " " << (ref ? fmt("%.1f", ref->with_spin) + " / " + fmt("%.1f", ref->without_spin) : "") << " |";
      }
      md << "\n";
    }
    md << "\n";
  }

  // 4. Spin classification.
  if (!r.spin_sources.empty()) {
    md << "## Spin classification by the nearest label median (Table 4.4 analogue)\n\n| label |";
    for (const auto& s : r.spin_sources) md << " " << shown(o, s) << " |";
    if (settings) md << " dissertation: bg. subtraction | + segment fit | CNN | trajectory fitting |";
    md << "\n|---|";
    for (std::size_t i = 0; i < r.spin_sources.size(); ++i) md << "---|";
    if (settings) md << "---|---|---|---|";
    md << "\n";
    for (const auto& label : rows) {
      md << "| " << label << " |";
      for (const auto& s : r.spin_sources) {
        auto it = r.spin.find(s);
        const SpinLabelStats* st = nullptr;
        if (it != r.spin.end()) {
          auto jt = it->second.find(label);
          if (jt != it->second.end()) st = &jt->second;
        }
        if (!st || st->flights == 0) {
          md << " – |";
          continue;
        }
        md << " " << fmt("%.1f %%", 100 * st->accuracy()) << " (" << st->correct << "/" << st->flights;
        if (st->missing) md << ", " << st->missing << " without spin";
        md << ") |";
      }
      if (settings) {
        for (SpinMethod m : {SpinMethod::kBackgroundSubtraction, SpinMethod::kSegmentFit, SpinMethod::kCnn,
                             SpinMethod::kTrajectory}) {
          const auto ref = dissertation_table_4_4(m, label);
          md << " " << (ref ? fmt("%.1f %%", *ref) : "") << " |";
        }
      }
      md << "\n";
    }
    // The spin against the truth (the simulator knows it; the dissertation's machine did not).
    bool any_error = false;
    for (const auto& [src, by_label] : r.spin)
      for (const auto& [label, st] : by_label) any_error |= st.spin_error.n() > 0;
    if (any_error) {
      md << "\n## Spin error against the truth [rad/s]\n\nMedian (mean) of |w - w_true|, w_true the true spin just "
            "before the bounce, the estimate taken at the evaluator's spin_error_at (default: as for the classification).\n\n| label |";
      for (const auto& src : r.spin_sources) md << " " << shown(o, src) << " |";
      md << "\n|---|";
      for (std::size_t i = 0; i < r.spin_sources.size(); ++i) md << "---|";
      md << "\n";
      for (const auto& label : rows) {
        md << "| " << label << " |";
        for (const auto& src : r.spin_sources) {
          auto it = r.spin.find(src);
          const SpinLabelStats* st = nullptr;
          if (it != r.spin.end() && it->second.count(label)) st = &it->second.at(label);
          if (!st || st->spin_error.n() == 0) {
            md << " – |";
            continue;
          }
          md << " " << fmt("%.1f", st->spin_error.median()) << " (" << fmt("%.1f", st->spin_error.mean()) << ") |";
        }
        md << "\n";
      }
    }
    md << "\n## Spin medians per label [rev/s] (Table 4.5 analogue)\n\n| label |";
    for (const auto& s : r.spin_sources) md << " " << shown(o, s) << " (x, y, z) |";
    md << "\n|---|";
    for (std::size_t i = 0; i < r.spin_sources.size(); ++i) md << "---|";
    md << "\n";
    for (const auto& label : r.labels) {
      md << "| " << label << " |";
      for (const auto& s : r.spin_sources) {
        auto it = r.spin.find(s);
        if (it == r.spin.end() || !it->second.count(label) || it->second.at(label).flights == 0) {
          md << " – |";
          continue;
        }
        const Eigen::Vector3d m = it->second.at(label).median / kTwoPi;
        md << " " << fmt("%.1f", m.x()) << ", " << fmt("%.1f", m.y()) << ", " << fmt("%.1f", m.z()) << " |";
      }
      md << "\n";
    }
    md << "\n";
  }

  // 5. Compute time.
  if (!r.timing.empty()) {
    md << "## Compute time per update\n\nWall-clock time of each node's work per update (steady clock, this machine).\n\n| node | updates | mean [µs] | p50 [µs] | p99 [µs] | max [µs] |\n"
          "|---|---|---|---|---|---|\n";
    for (const auto& [s, t] : r.timing)
      md << "| " << s << " | " << t.count << " | " << fmt("%.1f", t.mean_us) << " | " << fmt("%.1f", t.p50_us)
         << " | " << fmt("%.1f", t.p99_us) << " | " << fmt("%.1f", t.max_us) << " |\n";
    md << "\n";
  }
  return md.str();
}

void write_flight_rows_csv(std::ostream& out, const EvaluationResult& r) {
  out << "flight,label,source,cutoff,cutoff_time_s,prediction_stamp_s,status,pred_bounce_x,pred_bounce_y,"
         "pred_bounce_t_s,true_bounce_x,true_bounce_y,true_bounce_t_s,bounce_error_mm,bounce_time_error_ms,"
         "pred_hit_x,pred_hit_y,pred_hit_z,pred_hit_t_s,true_hit_x,true_hit_y,true_hit_z,true_hit_t_s,"
         "hit_error_mm,hit_time_error_ms\n";
  for (const auto& row : r.rows) {
    const FlightTruth& t = *row.truth;
    const PredictionRecord& p = row.prediction;
    const bool pb = row.has_prediction && p.has_bounce;
    const bool ph = row.has_prediction && p.status == 0;
    out << row.flight << ',' << csv_text(row.label) << ',' << csv_text(row.source) << ',' << csv_text(row.cutoff) << ','
        << csv_opt(row.cutoff_time) << ',' << (row.has_prediction ? csv_num(p.stamp) : "") << ','
        << (row.has_prediction ? std::to_string(p.status) : "") << ',' << (pb ? csv_num(p.bounce_point.x()) : "") << ','
        << (pb ? csv_num(p.bounce_point.y()) : "") << ',' << (pb ? csv_num(p.bounce_time) : "") << ','
        << (t.has_bounce ? csv_num(t.bounce_point.x()) : "") << ',' << (t.has_bounce ? csv_num(t.bounce_point.y()) : "")
        << ',' << (t.has_bounce ? csv_num(t.bounce_time) : "") << ',' << csv_opt(row.bounce_error, 1000) << ','
        << csv_opt(row.bounce_time_error, 1000) << ',' << (ph ? csv_num(p.hit_point.x()) : "") << ','
        << (ph ? csv_num(p.hit_point.y()) : "") << ',' << (ph ? csv_num(p.hit_point.z()) : "") << ','
        << (ph ? csv_num(p.hit_time) : "") << ',' << (t.has_plane ? csv_num(t.plane_point.x()) : "") << ','
        << (t.has_plane ? csv_num(t.plane_point.y()) : "") << ',' << (t.has_plane ? csv_num(t.plane_point.z()) : "")
        << ',' << (t.has_plane ? csv_num(t.plane_time) : "") << ',' << csv_opt(row.hit_error, 1000) << ','
        << csv_opt(row.hit_time_error, 1000) << '\n';
  }
}

void write_spin_rows_csv(std::ostream& out, const EvaluationResult& r) {
  out << "flight,label,source,spin_x,spin_y,spin_z,confidence,nearest_median_label,correct,true_spin_x,true_spin_y,"
         "true_spin_z\n";
  for (const auto& row : r.spin_rows) {
    const bool t = row.truth && row.truth->spin;
    out << row.flight << ',' << csv_text(row.label) << ',' << csv_text(row.source) << ',' << csv_num(row.spin.x())
        << ',' << csv_num(row.spin.y()) << ',' << csv_num(row.spin.z()) << ',' << csv_num(row.confidence) << ','
        << csv_text(row.predicted) << ',' << (row.correct ? 1 : 0) << ',' << (t ? csv_num(row.truth->spin->x()) : "")
        << ',' << (t ? csv_num(row.truth->spin->y()) : "") << ',' << (t ? csv_num(row.truth->spin->z()) : "") << '\n';
  }
}

std::string format_logo_markdown(const std::map<std::string, LogoSourceStats>& logo,
                                 const std::map<std::string, TimingStats>& timing, const ReportOptions& o) {
  std::ostringstream md;
  if (logo.empty()) return "";
  md << "## Logo per crop (Table 4.3 analogue)\n\nVector angle: between the found and the true logo centre, over crops "
        "where both say the logo faces the camera; geodesic: SO(3) distance of the estimated and the true pose (methods "
        "that estimate it); visibility: the method's verdict against the truth's (logo centre on the camera's half). "
        "Time per crop: the node's compute time (this machine's CPU).\n\n"
        "| method | crops | truth visible | both visible | visibility correct | vector angle mean [deg] | median [deg] | "
        "geodesic mean [deg] | time per crop [ms] |\n|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& [src, st] : logo) {
    md << "| " << shown(o, src) << " | " << st.scored << " | " << st.truth_visible << " | " << st.both_visible << " | "
       << fmt("%.1f %%", 100 * st.visibility_accuracy()) << " | "
       << (st.vector_angle_deg.n() ? fmt("%.2f", st.vector_angle_deg.mean()) : std::string("–")) << " | "
       << (st.vector_angle_deg.n() ? fmt("%.2f", st.vector_angle_deg.median()) : std::string("–")) << " | "
       << (st.geodesic_deg.n() ? fmt("%.2f", st.geodesic_deg.mean()) : std::string("–")) << " | ";
    auto t = timing.find(src);
    md << (t != timing.end() ? fmt("%.3f", t->second.mean_us / 1000) : std::string("–")) << " |\n";
  }
  md << "| dissertation: image processing (+ segment fit) | | | | | 5.77 (5.06) | | – | 0.3 (CPU) |\n"
        "| dissertation: CNN | | | | 96 % | 4.23 | | 20.14 | 3.7 (GPU) |\n\n";
  return md.str();
}

}  // namespace topspin::eval
