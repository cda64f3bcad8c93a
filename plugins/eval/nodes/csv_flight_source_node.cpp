// eval/CsvFlightSource — plays a folder of recorded ball flights (one CSV file per flight) as a
// stream of observations, configurable for other datasets.
//   produces  observations : topspin.BallObservation (table frame, flight = the file's flight id)
//             labels       : eval.FlightLabel (one per flight, at its first stamp)
//   params    folder, index (+ index_file_column, label, label_column), extension, recursive;
//             the CSV format: delimiter, header, time_column, x_column, y_column, z_column,
//             time_unit, position_unit, rotation (3x3 row-major), translation, comment_prefix,
//             min_samples, z_offset; the timeline: timeline (sequential | recorded), start_time,
//             flight_gap, time_offset, time_offset_column, first_flight_id, max_flights; on_error
//             (fail | skip); ball_radius (for the table-height check)
// Files: the index file's `index_file_column` (paths relative to the folder) in index order, or
// without an index every file ending in `extension` under the folder (sorted by path). Labels:
// the index's `label_column`, or the file's parent folder name, or none.
// Timeline `sequential`: each flight keeps its own sample spacing; flight k starts at start_time
// (k = 0) or flight_gap after the end of flight k - 1, so flights never overlap and the segmenters
// of the estimation nodes see a gap (also stamped with its flight id). Timeline `recorded`: the
// file's own times plus time_offset plus the flight's offset from the index column
// time_offset_column (files recorded against one clock, or aligned to another stream); flights
// are played in time order and must neither overlap nor start before 0. Stamps are published at their
// time (ctx.call_at), so a virtual-time run is deterministic and a real-time run plays the
// flights at their recorded pace.
// Bad input: every file is read and checked in configure(), before the run starts. An empty or
// malformed file (a missing column, too few fields, a field that is not a number, too few
// usable rows) stops the graph with an error naming the file and the line (on_error: fail), or
// is skipped with that warning (on_error: skip). Rows with a non-finite value and rows whose
// time does not increase are skipped with a warning naming the line and counted in the summary.
// Table-height check: the bounce of every flight is measured (eval/flight_truth.h) and the
// surface it implies (contact height - ball_radius) is logged and reported as
// surface_from_bounces; a surface off z = 0 by more than 5 mm is a warning that says which
// z_offset moves it there (a dataset whose origin is not on the surface).
// Reader: plugins/eval/lib/include/topspin/eval/csv_flight_reader.h.
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>

#include <fmt/format.h>

#include <topspin/messages.h>
#include <topspin/plugin.h>

#include "topspin/eval/csv_flight_reader.h"
#include "topspin/eval/flight_truth.h"

namespace topspin::eval::nodes {
namespace {

namespace fs = std::filesystem;

class CsvFlightSourceNode final : public Node {
 public:
  static constexpr Output<msg::BallObservation> kObservations{"observations", "Recorded ball positions, table frame."};
  static constexpr Output<msg::RecordedFlightLabel> kLabels{"labels", "One label per flight (file, class label, time span)."};

  static NodeSpec spec() {
    NodeSpec s("eval/CsvFlightSource", "Plays a folder of recorded flight CSV files as ball observations.");
    s.output(kObservations).output(kLabels);
    s.param(ParamSpec::path("folder").required().must_exist().doc("Folder of the flight files."))
        .param(ParamSpec::text("index", "")
                   .doc("Index file inside the folder (CSV with a header) listing the flights; empty: every file "
                        "ending in `extension`."))
        .param(ParamSpec::text("index_file_column", "file").doc("Index column with each flight file's path (relative to the folder)."))
        .param(ParamSpec::choice("label", "none", {"none", "index_column", "parent_folder"})
                   .doc("Where each flight's class label comes from."))
        .param(ParamSpec::text("label_column", "set").doc("Index column of the label (label: index_column)."))
        .param(ParamSpec::text("extension", ".csv").doc("File name ending of flight files (without an index)."))
        .param(ParamSpec::boolean("recursive", true).doc("Without an index: also search sub-folders."))
        .param(ParamSpec::text("delimiter", ",").doc("Field delimiter: one character, or 'tab', 'space', 'semicolon'."))
        .param(ParamSpec::boolean("header", true).doc("The first row names the columns."))
        .param(ParamSpec::text("time_column", "t").doc("Time column: a header name, or a 0-based index without a header."))
        .param(ParamSpec::text("x_column", "x").doc("x column (name or 0-based index)."))
        .param(ParamSpec::text("y_column", "y").doc("y column (name or 0-based index)."))
        .param(ParamSpec::text("z_column", "z").doc("z column (name or 0-based index)."))
        .param(ParamSpec::choice("time_unit", "s", {"s", "ms", "us", "ns"}).doc("Unit of the time column."))
        .param(ParamSpec::choice("position_unit", "m", {"m", "cm", "mm"}).doc("Unit of the position columns."))
        .param(ParamSpec::reals("rotation", {1, 0, 0, 0, 1, 0, 0, 0, 1}).size(9).range(-1, 1)
                   .doc("Rotation R (row-major 3x3, orthonormal, det +1) of p_table = R p_file + translation."))
        .param(ParamSpec::reals("translation", {0, 0, 0}).size(3).unit("m").range(-100, 100)
                   .doc("Translation of p_table = R p_file + translation (after unit conversion)."))
        .param(ParamSpec::real("z_offset", 0).unit("m").range(-10, 10)
                   .doc("Added to z after the transform: moves a dataset's surface to z = 0 (see the table-height "
                        "check)."))
        .param(ParamSpec::text("comment_prefix", "#").doc("Lines starting with this are skipped; empty: none."))
        .param(ParamSpec::integer("min_samples", 2).range(1, 1000000).doc("Fewest usable rows of a flight file."))
        .param(ParamSpec::choice("timeline", "sequential", {"sequential", "recorded"})
                   .doc("sequential: flights one after another (start_time, flight_gap); recorded: the files' own "
                        "times + time_offset (+ the index's time_offset_column)."))
        .param(ParamSpec::real("start_time", 0.5).unit("s").range(0, 1e6)
                   .doc("sequential: stamp of the first sample of the first flight."))
        .param(ParamSpec::real("flight_gap", 0.5).unit("s").range(0.001, 1e4)
                   .doc("sequential: time between the last sample of a flight and the first of the next."))
        .param(ParamSpec::real("time_offset", 0).unit("s").range(-1e9, 1e9)
                   .doc("recorded: added to every file time (in s, after time_unit)."))
        .param(ParamSpec::text("time_offset_column", "")
                   .doc("recorded: index column with each flight's own offset in s, added too; empty: none."))
        .param(ParamSpec::real("ball_radius", 0.02).unit("m").range(0.005, 0.1)
                   .doc("Ball radius, for the table height the bounces imply."))
        .param(ParamSpec::integer("first_flight_id", 1).range(0, 1000000000).doc("Flight id of the first flight."))
        .param(ParamSpec::integer("max_flights", 0).min(0).doc("Play at most this many flights; 0 = all."))
        .param(ParamSpec::choice("on_error", "fail", {"fail", "skip"})
                   .doc("A malformed or empty file stops the graph (fail) or is skipped with a warning (skip)."));
    s.rule([](const Params& p) {
      if (p.text("timeline") == "sequential" && (p.real("time_offset") != 0 || !p.text("time_offset_column").empty()))
        throw std::invalid_argument("time_offset and time_offset_column need timeline: recorded");
      if (!p.text("time_offset_column").empty() && p.text("index").empty())
        throw std::invalid_argument("time_offset_column needs an index file (index)");
      if (p.text("label") == "index_column" && p.text("index").empty())
        throw std::invalid_argument("label: index_column needs an index file (index)");
      (void)format_from(p);
    });
    return s;
  }

  // The file format for validated parameters, checked (CsvFlightFormat::validate).
  static CsvFlightFormat format_from(const Params& p) {
    CsvFlightFormat f;
    f.delimiter = delimiter_of(p.text("delimiter"));
    f.header = p.boolean("header");
    f.time_column = p.text("time_column");
    f.x_column = p.text("x_column");
    f.y_column = p.text("y_column");
    f.z_column = p.text("z_column");
    const std::string& tu = p.text("time_unit");
    f.time_scale = tu == "s" ? 1.0 : tu == "ms" ? 1e-3 : tu == "us" ? 1e-6 : 1e-9;
    const std::string& pu = p.text("position_unit");
    f.position_scale = pu == "m" ? 1.0 : pu == "cm" ? 1e-2 : 1e-3;
    const auto& r = p.reals("rotation");
    f.rotation << r[0], r[1], r[2], r[3], r[4], r[5], r[6], r[7], r[8];
    const auto& t = p.reals("translation");
    f.translation = Eigen::Vector3d(t[0], t[1], t[2]) + Eigen::Vector3d(0, 0, p.real("z_offset"));
    f.comment_prefix = p.text("comment_prefix");
    f.min_samples = static_cast<int>(p.integer("min_samples"));
    f.validate();
    return f;
  }

  void configure(NodeContext& ctx) override {
    const Params& p = ctx.params();
    const fs::path folder = p.text("folder");
    const CsvFlightFormat f = format_from(p);  // valid: a rule of the spec
    const bool skip = p.text("on_error") == "skip";
    const std::string label_mode = p.text("label");

    // The list of flights.
    struct FlightFile {
      fs::path path;
      std::string label;
      double offset = 0;  // s, the index's time_offset_column
    };
    std::vector<FlightFile> files;
    const std::string index = p.text("index");
    if (!index.empty()) {
      const fs::path index_path = fs::path(index).is_absolute() ? fs::path(index) : folder / index;
      const std::string name = index_path.string();
      std::vector<domain::CsvRow> rows;
      try {
        rows = domain::parse_csv(domain::read_text_file(name), name, ',', "#");
      } catch (const domain::CsvError& e) {
        throw std::runtime_error(std::string("index file: ") + e.what());
      }
      if (rows.size() < 2) throw std::runtime_error("index file " + name + ":1: no flights listed");
      auto col = [&](const std::string& c) {
        for (std::size_t i = 0; i < rows[0].fields.size(); ++i)
          if (rows[0].fields[i] == c) return i;
        throw std::runtime_error("index file " + name + ":" + std::to_string(rows[0].line) +
                                 ": no column '" + c + "'");
      };
      const std::size_t fc = col(p.text("index_file_column"));
      const std::size_t lc = label_mode == "index_column" ? col(p.text("label_column")) : 0;
      const std::string& offset_column = p.text("time_offset_column");
      const std::size_t oc = offset_column.empty() ? 0 : col(offset_column);
      for (std::size_t i = 1; i < rows.size(); ++i) {
        const auto& row = rows[i];
        if (row.fields.size() <= std::max({fc, lc, oc}) || row.fields[fc].empty())
          throw std::runtime_error("index file " + name + ":" + std::to_string(row.line) +
                                   ": missing file, label or time offset field");
        const fs::path path = folder / row.fields[fc];
        std::string label;
        if (label_mode == "index_column") label = row.fields[lc];
        if (label_mode == "parent_folder") label = path.parent_path().filename().string();
        double offset = 0;
        if (!offset_column.empty()) {
          const std::string& text = row.fields[oc];
          char* end = nullptr;
          offset = std::strtod(text.c_str(), &end);
          if (text.empty() || end != text.c_str() + text.size() || !std::isfinite(offset) || std::abs(offset) > 1e9)
            throw std::runtime_error("index file " + name + ":" + std::to_string(row.line) + ": " +
                                     offset_column + " '" + text + "' is not a time offset in seconds");
        }
        files.push_back({path, label, offset});
      }
    } else {
      const std::string ext = p.text("extension");
      std::vector<fs::path> found;
      auto consider = [&](const fs::directory_entry& e) {
        const std::string n = e.path().filename().string();
        if (e.is_regular_file() && n.size() >= ext.size() && n.compare(n.size() - ext.size(), ext.size(), ext) == 0)
          found.push_back(e.path());
      };
      std::error_code ec;
      if (p.boolean("recursive")) {
        for (const auto& e : fs::recursive_directory_iterator(folder, ec)) consider(e);
      } else {
        for (const auto& e : fs::directory_iterator(folder, ec)) consider(e);
      }
      if (ec) throw std::runtime_error("cannot list " + folder.string() + ": " + ec.message());
      std::sort(found.begin(), found.end());
      for (const auto& path : found)
        files.push_back({path, label_mode == "parent_folder" ? path.parent_path().filename().string() : "", 0.0});
    }
    const std::int64_t max_flights = p.integer("max_flights");
    if (max_flights > 0 && static_cast<std::int64_t>(files.size()) > max_flights)
      files.resize(static_cast<std::size_t>(max_flights));
    if (files.empty()) throw std::runtime_error("no flight files in " + folder.string());

    // Read every file now, so a bad one stops the graph before anything runs.
    const bool recorded = p.text("timeline") == "recorded";
    const double time_offset = p.real("time_offset");
    double start = p.real("start_time");
    const double gap = p.real("flight_gap");
    std::int64_t id = p.integer("first_flight_id");
    std::vector<double> surfaces;  // the surface z each measured bounce implies
    for (const auto& [path, label, file_offset] : files) {
      CsvFlight flight;
      try {
        flight = read_flight_csv(path.string(), f);
      } catch (const domain::CsvError& e) {
        if (!skip) throw;  // the error names the file and line
        ctx.log().warn("skipping flight file: {}", e.what());
        ++skipped_files_;
        continue;
      }
      for (const auto& w : flight.warnings) ctx.log().warn("{}", w);
      skipped_rows_non_finite_ += flight.skipped_non_finite;
      skipped_rows_time_ += flight.skipped_time;
      Flight fl;
      fl.id = id++;
      fl.file = fs::relative(path, folder).string();
      fl.label = label;
      const double t0 = flight.samples.front().t;
      const double shift = recorded ? time_offset + file_offset : start - t0;
      if (recorded && !(t0 + shift >= 0))
        throw std::runtime_error(fmt::format("{}: {}: the flight starts at {} s after the time offsets; stamps start "
                                             "at 0 (raise time_offset)",
                                             ctx.name(), path.string(), t0 + shift));
      for (const auto& s : flight.samples) fl.samples.emplace_back(Time::from_seconds(s.t + shift), s.position);
      if (!recorded) start += (flight.samples.back().t - t0) + gap;
      std::vector<TrackSample> track;
      track.reserve(flight.samples.size());
      for (const auto& s : flight.samples) track.push_back({s.t, s.position});
      if (const MeasuredBounce b = measure_bounce(track); b.valid) surfaces.push_back(b.point.z() - p.real("ball_radius"));
      flights_.push_back(std::move(fl));
    }
    if (flights_.empty()) throw std::runtime_error("every flight file was skipped");
    if (recorded) {
      std::stable_sort(flights_.begin(), flights_.end(),
                       [](const Flight& a, const Flight& b) { return a.samples.front().first < b.samples.front().first; });
      for (std::size_t i = 1; i < flights_.size(); ++i)
        if (!(flights_[i].samples.front().first > flights_[i - 1].samples.back().first))
          throw std::runtime_error(fmt::format("{}: flights {} and {} overlap in time (timeline: recorded); give each "
                                               "file its own offset (time_offset_column) or use timeline: sequential",
                                               ctx.name(), flights_[i - 1].file, flights_[i].file));
    }
    report_surface(ctx, std::move(surfaces));
  }

  // The table-height check: where the measured bounces put the surface.
  void report_surface(NodeContext& ctx, std::vector<double> z) {
    surface_ = Json::object();
    surface_["flights_with_bounce"] = static_cast<std::int64_t>(z.size());
    if (z.empty()) {
      ctx.log().info("no flight has a measurable bounce: the table height cannot be checked");
      return;
    }
    std::sort(z.begin(), z.end());
    auto q = [&](double f) { return z[static_cast<std::size_t>(f * static_cast<double>(z.size() - 1) + 0.5)]; };
    surface_["median_m"] = q(0.5);
    surface_["p10_m"] = q(0.1);
    surface_["p90_m"] = q(0.9);
    if (std::abs(q(0.5)) > 0.005)
      ctx.log().warn("the bounces of {} flights put the table surface at z = {:.4f} m (10-90 %: {:.4f} .. {:.4f}), "
                     "not 0: set z_offset: {:.4f} (or settings.table.surface_z where every node supports it)",
                     z.size(), q(0.5), q(0.1), q(0.9), -q(0.5));
    else
      ctx.log().info("the bounces of {} flights put the table surface at z = {:.4f} m (10-90 %: {:.4f} .. {:.4f})",
                     z.size(), q(0.5), q(0.1), q(0.9));
  }

  void start(NodeContext& ctx) override {
    ctx.call_at(flights_.front().samples.front().first, [this, &ctx] { play(ctx); });
  }

  void stop(NodeContext& ctx) override {
    ctx.report("flights", static_cast<std::int64_t>(flights_.size()));
    ctx.report("flights_played", flights_played_);
    ctx.report("observations", observations_);
    ctx.report("skipped_files", skipped_files_);
    ctx.report("skipped_rows_non_finite", skipped_rows_non_finite_);
    ctx.report("skipped_rows_time", skipped_rows_time_);
    ctx.report("surface_from_bounces", surface_);
  }

 private:
  struct Flight {
    std::int64_t id = 0;
    std::string file, label;
    std::vector<std::pair<Time, Eigen::Vector3d>> samples;
  };

  static char delimiter_of(const std::string& d) {
    if (d == "tab" || d == "\\t") return '\t';
    if (d == "space") return ' ';
    if (d == "semicolon") return ';';
    if (d.size() == 1 && d[0] != '"' && d[0] != '\n' && d[0] != '\r') return d[0];
    throw std::invalid_argument("parameter 'delimiter' must be one character (not a quote or line break), or tab, "
                                "space, semicolon; not '" + d + "'");
  }

  // Publishes everything stamped now, then schedules the next sample.
  void play(NodeContext& ctx) {
    while (fi_ < flights_.size()) {
      const Flight& fl = flights_[fi_];
      const auto& [stamp, position] = fl.samples[si_];
      if (stamp > ctx.now()) break;
      if (si_ == 0) {
        msg::RecordedFlightLabel label;
        label.flight = fl.id;
        label.file = fl.file;
        label.label = fl.label;
        label.samples = static_cast<std::int64_t>(fl.samples.size());
        label.start_time = fl.samples.front().first;
        label.end_time = fl.samples.back().first;
        ctx.publish(kLabels, stamp, std::move(label));
        ++flights_played_;
      }
      msg::BallObservation o;
      o.position = position;
      o.flight = fl.id;
      ctx.publish(kObservations, stamp, std::move(o));
      ++observations_;
      if (++si_ == fl.samples.size()) {
        si_ = 0;
        ++fi_;
      }
    }
    if (fi_ >= flights_.size()) {
      ctx.finish();
      return;
    }
    ctx.call_at(flights_[fi_].samples[si_].first, [this, &ctx] { play(ctx); });
  }

  std::vector<Flight> flights_;
  std::size_t fi_ = 0, si_ = 0;
  std::int64_t flights_played_ = 0, observations_ = 0, skipped_files_ = 0;
  std::int64_t skipped_rows_non_finite_ = 0, skipped_rows_time_ = 0;
  Json surface_ = Json::object();
};

TOPSPIN_REGISTER_NODE(CsvFlightSourceNode);

}  // namespace
}  // namespace topspin::eval::nodes
