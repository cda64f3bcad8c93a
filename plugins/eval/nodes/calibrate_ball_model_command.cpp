// `topspin calibrate-ball-model FOLDER [source options] [fit options] [--graph G --out model.yaml]`
// (docs/estimation.md, "Calibrating the ball model to your lab").
//
// Runs a graph of two nodes: eval/CsvFlightSource reads the folder (every source option is that
// node's parameter, validated by its NodeSpec: `--index index.csv --rotation [-1,0,0,0,-1,0,0,0,1]`
// is `nodes.flights.params.index=...`), eval/ModelCalibrator fits the ball model to the observed
// positions (ball_model_fit.h). Prints the before/after table (the dissertation's defaults against
// the fitted model: bounce point error, hitting-plane time and position errors after the bounce;
// mean and median) and the fitted values, lists the skipped flights with their reasons, and with
// --graph G --out F writes F: a graph fragment that sets the fitted k_d, k_m once, as
// settings.ball (the ball physics group every node that models the ball's flight declares,
// domain_params/ball_physics_params.h), and for every node of G the other parameters it declares
// (the estimation nodes bounce_*; eval/CsvFlightSource the translation corrected by the fitted
// table height). G then takes it with one line at its top: `extends: F`.
// Exit status: 0 fitted, 1 no fit (or a file error), 2 usage error.
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <topspin/command_line.h>
#include <topspin/plugin_loader.h>
#include <topspin/runtime.h>

#include "calibrate_ball_model_command.h"
#include "topspin/domain_params/ball_physics_params.h"

namespace topspin::eval {
namespace {

namespace fs = std::filesystem;

std::string yaml_quote(const std::string& s) {
  std::string o = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') o += '\\';
    o += c;
  }
  return o + "\"";
}

std::string num(double v) {
  std::ostringstream s;
  s.precision(6);
  s << v;
  return s.str();
}

std::string row(const char* name, const Json& s) {
  char buf[256];
  std::snprintf(buf, sizeof(buf), "%-22s %4d %9.1f %8.1f %10.1f %8.1f %10.1f %8.1f\n", name, s.value("scored", 0),
                1e3 * s.value("bounce_error_mean_m", 0.0), 1e3 * s.value("bounce_error_median_m", 0.0),
                1e3 * s.value("plane_time_error_mean_s", 0.0), 1e3 * s.value("plane_time_error_median_s", 0.0),
                1e3 * s.value("plane_position_error_mean_m", 0.0), 1e3 * s.value("plane_position_error_median_m", 0.0));
  return buf;
}

// Whether a node declares the ball physics group (its k_d, k_m come from settings.ball).
bool models_the_ball(const NodeDef& def) {
  return def.spec.shared_group_of(std::string(domain_params::kBallGroup) + ".k_d") == domain_params::kBallGroup;
}

// The parameter lines of one node beyond the ball group: what its spec declares, under its names.
std::vector<std::pair<std::string, std::string>> node_lines(const NodeDef& def, const Json& m, std::string* note) {
  std::vector<std::pair<std::string, std::string>> out;
  const NodeSpec& spec = def.spec;
  auto has = [&](const char* n) { return spec.find_param(n) != nullptr; };
  const bool friction = m.at("bounce_model") == "friction";
  if (has("bounce_restitution")) {
    if (!friction) {
      out.emplace_back("bounce_restitution", num(m.at("restitution")));
      if (has("bounce_tangential")) out.emplace_back("bounce_tangential", num(m.at("tangential")));
      if (has("bounce_spin_to_v")) out.emplace_back("bounce_spin_to_v", num(m.at("spin_to_v")));
      if (has("bounce_model")) out.emplace_back("bounce_model", "linear");
    } else if (has("bounce_model")) {
      out.emplace_back("bounce_model", "friction");
      out.emplace_back("bounce_restitution", num(m.at("friction_restitution")));
      if (has("bounce_friction")) out.emplace_back("bounce_friction", num(m.at("friction")));
      if (has("bounce_restitution_slope")) out.emplace_back("bounce_restitution_slope", num(m.at("restitution_slope")));
    } else {
      *note = "has only the linear bounce rows; the friction fit does not apply";
    }
  }
  if (def.type == "eval/CsvFlightSource" && def.params.has("translation")) {
    auto t = def.params.reals("translation");
    t[2] -= m.at("table_z").get<double>();
    out.emplace_back("translation", "[" + num(t[0]) + ", " + num(t[1]) + ", " + num(t[2]) + "]");
  }
  return out;
}

}  // namespace

int calibrate_ball_model_command(const std::vector<std::string>& args, std::ostream& out, std::ostream& err) {
  // The source options are eval/CsvFlightSource's parameters, read from its spec, so the command
  // takes every one of them under the same name (dashes or underscores).
  PluginSet plugins;
  for (const auto& e : plugins.load_search_path()) err << "warning: " << e << "\n";
  CLI::App app{"Fits the ball model (drag and Magnus factors k_D, k_M, the table height, the bounce: the linear rows "
               "e, alpha, beta or the friction model) to the recorded flights of FOLDER and prints the before/after "
               "table.",
               "topspin calibrate-ball-model"};
  app.footer("exit status: 0 fitted, 1 no fit or a file error, 2 usage error");
  std::string folder, graph_file, out_file, log_level = "warn", fit_list;
  std::map<std::string, std::string> fit_values;  // calibrator parameter -> value
  app.add_option("folder,--folder", folder, "the folder of the recorded flights")->type_name("FOLDER")->required();
  std::vector<std::pair<std::string, std::string>> source_values;  // as given, in order
  if (const NodeFactory* source = plugins.find("eval/CsvFlightSource")) {
    for (const ParamSpec& p : source->spec().params()) {
      if (p.name() == "folder") continue;
      std::string dashed = p.name();
      std::replace(dashed.begin(), dashed.end(), '_', '-');
      const std::string names = "--" + dashed + (dashed == p.name() ? "" : ",--" + p.name());
      app.add_option_function<std::string>(
             names, [&source_values, name = p.name()](const std::string& v) { source_values.emplace_back(name, v); },
             p.doc_text())
          ->type_name("VALUE")
          ->group("Source options (eval/CsvFlightSource, topspin describe eval/CsvFlightSource)");
    }
  }
  const std::string fit_group = "Fit options";
  app.add_option("--bounce-model,--bounce_model", fit_values["bounce_model"], "the bounce model (default linear)")
      ->check(CLI::IsMember({"linear", "friction"}))
      ->group(fit_group);
  app.add_option("--fit", fit_list, "what to fit, of drag,magnus,bounce,table (default all four)")
      ->type_name("LIST")
      ->group(fit_group);
  app.add_option("--position-sigma,--position_sigma", fit_values["position_sigma"],
                 "observation noise (default 0.002 m)")
      ->type_name("M")
      ->group(fit_group);
  app.add_option("--spin-prior,--spin_prior", fit_values["spin_prior"],
                 "stddev of each flight's zero-mean spin prior (default 30; 0 none)")
      ->type_name("RAD_S")
      ->group(fit_group);
  app.add_option("--cutoff-x,--cutoff_x", fit_values["cutoff_x"],
                 "the before/after table: observations up to x >= this (default 1.37 m)")
      ->type_name("M")
      ->group(fit_group);
  app.add_option("--plane-x,--plane_x", fit_values["plane_x"], "the before/after table: plane at this x (default 0.1 m)")
      ->type_name("M")
      ->group(fit_group);
  app.add_option("--log-level,--log_level", log_level, "trace|debug|info|warn|error|off")
      ->capture_default_str()
      ->group(fit_group);
  app.add_option("--graph", graph_file, "with --out: the graph whose ball-model nodes get the fitted parameters")
      ->type_name("GRAPH")
      ->group("Output");
  app.add_option("--out", out_file,
                 "with --graph: write the fitted parameters for every node of GRAPH that models the ball here; add "
                 "`extends: FILE` to GRAPH to use them")
      ->type_name("FILE")
      ->group("Output");
  std::vector<std::string> overrides;
  std::map<std::string, std::string> fit;
  try {
    if (auto done = parse_command(app, args, out, err)) return *done;
    for (const auto& [k, v] : fit_values)
      if (app.count("--" + k)) fit[k] = v;
    if (app.count("--fit")) {
      for (const char* k : {"drag", "magnus", "bounce", "table"}) fit[std::string("fit_") + k] = "false";
      std::stringstream ss(fit_list);
      std::string item;
      while (std::getline(ss, item, ',')) {
        if (item != "drag" && item != "magnus" && item != "bounce" && item != "table")
          throw std::invalid_argument("--fit: '" + item + "' is not one of drag, magnus, bounce, table");
        fit["fit_" + item] = "true";
      }
    }
    for (const auto& [k, v] : source_values) overrides.push_back("nodes.flights.params." + k + "=" + v);
    if (out_file.empty() != graph_file.empty()) throw std::invalid_argument("--out and --graph go together");
  } catch (const std::invalid_argument& e) {
    err << "error: calibrate-ball-model: " << e.what() << "\n";
    return 2;
  }
  for (const auto& [k, v] : fit) overrides.push_back("nodes.calibrator.params." + k + "=" + v);
  overrides.push_back("settings.log_level=" + log_level);
  route_library_logging(log_level);

  const std::string text =
      "settings: {clock: virtual}\n"
      "nodes:\n"
      "  flights: {type: eval/CsvFlightSource, params: {folder: " +
      yaml_quote(fs::absolute(folder).lexically_normal().string()) +
      "}}\n"
      "  calibrator: {type: eval/ModelCalibrator, params: {print: false}}\n"
      "edges:\n"
      "  - {from: flights.observations, to: calibrator.observations}\n"
      "  - {from: flights.labels, to: calibrator.source_labels}\n";
  RunResult r;
  try {
    const ResolvedGraph g =
        validate_graph(parse_graph_text(text, (fs::current_path() / "calibrate-ball-model.yaml").string(), overrides),
                       plugins);
    r = run_graph(g);
  } catch (const std::exception& e) {
    err << "error: calibrate-ball-model: " << e.what() << "\n";
    return 2;
  }
  if (!r.ok) {
    err << "error: calibrate-ball-model: " << r.failed_node << ": " << r.error << "\n";
    return 1;
  }
  const Json& c = r.summary.at("calibrator");
  const Json& m = c.at("observed_model");
  out << "calibrate-ball-model: " << c.at("observed_flights_used") << " of " << c.at("observed_flights")
      << " flights used; " << c.at("observed_fit_message").get<std::string>() << "\n";
  for (const auto& s : c.at("skipped_flights"))
    out << "  skipped " << s.at("flight").get<std::string>() << ": " << s.at("reason").get<std::string>() << "\n";
  if (!c.at("observed_fit_ok").get<bool>()) {
    err << "error: calibrate-ball-model: no fit\n";
    return 1;
  }
  const Json& m0 = c.at("observed_model_start");
  char buf[512];
  std::snprintf(buf, sizeof(buf),
                "position rms over the used flights: %.2f mm (defaults) -> %.2f mm (fitted)\n"
                "%-22s %-10s %-10s\n%-22s %-10.4g %-10.4g\n%-22s %-10.4g %-10.4g\n%-22s %-10.4g %-10.4g\n",
                1e3 * c.at("observed_rms_before_m").get<double>(), 1e3 * c.at("observed_rms_after_m").get<double>(),
                "parameter", "default", "fitted", "k_d [1/m]", m0.at("k_d").get<double>(), m.at("k_d").get<double>(),
                "k_m", m0.at("k_m").get<double>(), m.at("k_m").get<double>(), "table height [m]",
                m0.at("table_z").get<double>(), m.at("table_z").get<double>());
  out << buf;
  if (m.at("bounce_model") == "friction") {
    std::snprintf(buf, sizeof(buf), "%-22s %-10.4g %-10.4g\n%-22s %-10.4g %-10.4g\n", "bounce e0",
                  m0.at("friction_restitution").get<double>(), m.at("friction_restitution").get<double>(),
                  "bounce friction mu", m0.at("friction").get<double>(), m.at("friction").get<double>());
  } else {
    std::snprintf(buf, sizeof(buf), "%-22s %-10.4g %-10.4g\n%-22s %-10.4g %-10.4g\n%-22s %-10.4g %-10.4g\n",
                  "bounce_restitution", m0.at("restitution").get<double>(), m.at("restitution").get<double>(),
                  "bounce_tangential", m0.at("tangential").get<double>(), m.at("tangential").get<double>(),
                  "bounce_spin_to_v", m0.at("spin_to_v").get<double>(), m.at("spin_to_v").get<double>());
  }
  out << buf;
  out << "\nprediction from the observations up to the cutoff (errors in mm and ms):\n"
      << "                     flights  bounce point     hitting-plane time   hitting-plane position\n"
      << "                                mean   median      mean   median        mean   median\n"
      << row("before (defaults)", c.at("observed_before")) << row("after (fitted)", c.at("observed_after"));

  if (out_file.empty()) return 0;
  try {
    const ResolvedGraph g = validate_graph(parse_graph_file(graph_file), plugins);
    std::ostringstream y;
    y << "# Ball model fitted by topspin calibrate-ball-model to " << folder << " (" << c.at("observed_flights_used")
      << " flights, bounce model " << m.at("bounce_model").get<std::string>() << ") for the nodes of " << graph_file
      << ".\n# Use: add `extends: " << fs::path(out_file).filename().string()
      << "` (relative to that graph) as its first line.\n"
         "# settings.ball sets k_d and k_m (0 would mean derived from C_D / C_M) once for every node that models the\n"
         "# ball's flight (the estimation nodes, the stroke policies); each node gets the other parameters it declares:\n"
         "# the estimation nodes bounce_*, eval/CsvFlightSource the translation with the fitted table height. A value\n"
         "# the graph sets itself wins over this file (extends:), so delete such a line there (e.g. the translation, or\n"
         "# a node's own ball.k_d).\n";
    if (std::any_of(g.nodes.begin(), g.nodes.end(), models_the_ball))
      y << "settings:\n  " << domain_params::kBallGroup << ": {k_d: " << num(m.at("k_d")) << ", k_m: " << num(m.at("k_m"))
        << "}\n";
    y << "nodes:\n";
    int written = 0, affected = 0;  // node blocks written; nodes the fragment sets anything for
    for (const NodeDef& def : g.nodes) {
      std::string note;
      const auto lines = node_lines(def, m, &note);
      if (!note.empty()) y << "  # " << def.name << " (" << def.type << ") " << note << "\n";
      if (models_the_ball(def) || !lines.empty()) ++affected;
      if (lines.empty()) continue;
      y << "  " << def.name << ":  # " << def.type << "\n    params:\n";
      for (const auto& [k, v] : lines) y << "      " << k << ": " << v << "\n";
      ++written;
    }
    if (written == 0) y << "  {}\n";
    std::ofstream f(out_file, std::ios::trunc);
    f << y.str();
    if (!f) throw std::runtime_error("cannot write " + out_file);
    out << "\nwrote " << out_file << " (" << affected << " nodes of " << graph_file << ")\n";
  } catch (const std::exception& e) {
    err << "error: calibrate-ball-model: " << e.what() << "\n";
    return 1;
  }
  return 0;
}

}  // namespace topspin::eval
