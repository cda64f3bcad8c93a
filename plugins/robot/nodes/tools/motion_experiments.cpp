// topspin-motion-experiments — the robot-control experiments of dissertation chapter 4.5 in the simulator.
//
// Runs graphs/ch45_{move,velocity,corrections}[_cartesian|_eki].yaml (robot/MotionExperiment
// driving the motion planner and RSI, or EKI, against the KR C4 simulator; virtual time,
// deterministic) for every case, and prints the analogues of
//   Table 4.8  execution time to Target 1, 2, 3 (zero end velocity; to 3 mm and 1 deg)
//   Table 4.9  x velocity reached at Target 2 for a wanted 0.2 .. 1 m/s
//   Fig. 4.9   execution time against the number of corrections (100 mm over 350 ms; to 3 mm)
// for EKI, Cartesian RSI and joint RSI, with the dissertation's numbers beside ours. With --out
// DIR it also writes DIR/ch45_results.md, DIR/ch45_results.json and DIR/ch45_corrections.png (the
// Fig. 4.9 plot, rendered with OpenCV). Exit status 0 when every run finished with all its trials
// and no controller violation, 1 otherwise, 2 on bad arguments.
//
//   topspin-motion-experiments [--graphs DIR] [--out DIR] [--trials N] [--max-corrections N] [--quick]
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "topspin/graph.h"
#include "topspin/plugin_loader.h"
#include "topspin/runtime.h"

namespace {

using topspin::Json;

struct Method {
  std::string name;    // as in the dissertation's tables
  std::string suffix;  // graph file suffix
  bool eki;
};
const std::vector<Method> kMethods = {{"EKI", "_eki", true}, {"Cartesian RSI", "_cartesian", false}, {"Joint RSI", "", false}};

struct Target {
  std::string name;
  double x, y, z;
};
const std::vector<Target> kTargets = {{"Target 1", 0.10, 0.25, 0.35}, {"Target 2", 0.10, -0.40, 0.30}, {"Target 3", 0.20, 0.60, 0.15}};

// Dissertation, Table 4.8 (ms, mean and standard deviation over 5 trials) and Table 4.9 (m/s).
const std::map<std::string, std::vector<std::pair<double, double>>> kTable48 = {
    {"EKI", {{319.9, 0.3}, {342.4, 4.7}, {405.6, 3.1}}},
    {"Cartesian RSI", {{460.6, 1.3}, {471.9, 0.1}, {484.0, 0.1}}},
    {"Joint RSI", {{412.7, 1.3}, {423.9, 0.1}, {531.0, 0.1}}}};
const std::vector<double> kVelocities = {1.0, 0.8, 0.6, 0.4, 0.2};
const std::map<std::string, std::vector<double>> kTable49 = {
    {"EKI", {0.58, 0.42, 0.27, 0.14, 0.01}}, {"Cartesian RSI", {0.75, 0.75, 0.61, 0.43, 0.25}}, {"Joint RSI", {0.96, 0.69, 0.52, 0.33, 0.13}}};

struct Runner {
  std::string graphs;
  int trials = 5;
  topspin::PluginSet plugins;
  bool all_ok = true;
  std::vector<std::string> problems;

  Json run(const std::string& base, const Method& m, std::vector<std::string> overrides) {
    const std::string file = graphs + "/" + base + m.suffix + ".yaml";
    overrides.push_back(m.eki ? "nodes.robot.params.robot_port=0" : "nodes.robot.params.listen_port=0");
    overrides.push_back("nodes.experiment.params.trials=" + std::to_string(trials));
    topspin::RunResult r;
    try {
      const topspin::ResolvedGraph g = topspin::validate_graph(topspin::parse_graph_file(file, overrides), plugins);
      topspin::RunOptions o;
      o.collect_stats = false;
      r = topspin::run_graph(g, o);
    } catch (const std::exception& e) {
      fail(file + ": " + e.what());
      return Json::object();
    }
    std::string what = file;
    for (const auto& s : overrides) what += " --set " + s;
    if (!r.ok) fail(what + ": node " + r.failed_node + " failed: " + r.error);
    const Json& e = r.summary["experiment"];
    if (e.value("failures", 0) != 0 || e.value("completed", 0) != trials) fail(what + ": " + e.dump());
    if (r.summary["controller"].value("violations", 0) != 0) fail(what + ": violations " + r.summary["controller"].dump());
    return r.summary;
  }

  void fail(const std::string& why) {
    all_ok = false;
    problems.push_back(why);
    std::cerr << "topspin-motion-experiments: " << why << "\n";
  }
};

std::string format_num(const char* f, double a, double b = 0) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, a, b);
  return buf;
}

std::string vec(double x, double y, double z) { return "[" + format_num("%.3f, %.3f", x, y) + format_num(", %.3f]", z); }

// The Fig. 4.9 analogue: execution time against the number of corrections, one line per method.
void plot_corrections(const std::string& file, const std::vector<int>& ns, const std::map<std::string, std::vector<double>>& ms) {
  const int W = 900, H = 580, L = 90, R = 30, T = 75, B = 80;
  cv::Mat img(H, W, CV_8UC3, cv::Scalar(255, 255, 255));
  double lo = 1e9, hi = -1e9;
  for (const auto& [name, v] : ms)
    for (double t : v) {
      lo = std::min(lo, t);
      hi = std::max(hi, t);
    }
  lo = std::floor((lo - 20) / 50) * 50;
  hi = std::ceil((hi + 20) / 50) * 50;
  const double n0 = ns.front(), n1 = std::max<double>(ns.back(), n0 + 1);
  auto px = [&](double n) { return L + static_cast<int>((n - n0) / (n1 - n0) * (W - L - R)); };
  auto py = [&](double t) { return H - B - static_cast<int>((t - lo) / (hi - lo) * (H - T - B)); };
  const cv::Scalar black(0, 0, 0), grey(210, 210, 210);
  for (double t = lo; t <= hi + 1e-9; t += 50) {
    cv::line(img, {L, py(t)}, {W - R, py(t)}, grey, 1);
    cv::putText(img, format_num("%.0f", t), {L - 55, py(t) + 5}, cv::FONT_HERSHEY_SIMPLEX, 0.5, black, 1, cv::LINE_AA);
  }
  for (int n : ns) {
    cv::line(img, {px(n), H - B}, {px(n), H - B + 6}, black, 1);
    cv::putText(img, std::to_string(n), {px(n) - 5, H - B + 24}, cv::FONT_HERSHEY_SIMPLEX, 0.5, black, 1, cv::LINE_AA);
  }
  cv::rectangle(img, {L, T}, {W - R, H - B}, black, 1);
  cv::putText(img, "number of corrections", {W / 2 - 110, H - 25}, cv::FONT_HERSHEY_SIMPLEX, 0.6, black, 1, cv::LINE_AA);
  cv::putText(img, "execution time to 3 mm (ms)", {10, 25}, cv::FONT_HERSHEY_SIMPLEX, 0.6, black, 1, cv::LINE_AA);
  const std::map<std::string, cv::Scalar> colours = {
      {"EKI", cv::Scalar(40, 40, 220)}, {"Cartesian RSI", cv::Scalar(200, 120, 20)}, {"Joint RSI", cv::Scalar(40, 160, 40)}};
  int legend = 0;
  for (const auto& [name, v] : ms) {
    const cv::Scalar c = colours.count(name) ? colours.at(name) : black;
    for (std::size_t i = 0; i < v.size(); ++i) {
      cv::circle(img, {px(ns[i]), py(v[i])}, 4, c, cv::FILLED, cv::LINE_AA);
      if (i > 0) cv::line(img, {px(ns[i - 1]), py(v[i - 1])}, {px(ns[i]), py(v[i])}, c, 2, cv::LINE_AA);
    }
    cv::line(img, {W - R - 200, T + 22 + 22 * legend}, {W - R - 170, T + 22 + 22 * legend}, c, 2, cv::LINE_AA);
    cv::putText(img, name, {W - R - 160, T + 27 + 22 * legend}, cv::FONT_HERSHEY_SIMPLEX, 0.5, black, 1, cv::LINE_AA);
    ++legend;
  }
  cv::putText(img, "simulated KR C4 (topspin), 100 mm over 350 ms, cf. dissertation Fig. 4.9", {L, T - 12}, cv::FONT_HERSHEY_SIMPLEX,
              0.5, black, 1, cv::LINE_AA);
  if (!cv::imwrite(file, img)) throw std::runtime_error("cannot write " + file);
}

int usage(std::ostream& o, int code) {
  o << "usage: topspin-motion-experiments [--graphs DIR] [--out DIR] [--trials N] [--max-corrections N] [--quick]\n"
       "  Runs the chapter 4.5 experiments (graphs/ch45_*.yaml) in the simulator and prints the\n"
       "  Table 4.8, Table 4.9 and Fig. 4.9 analogues beside the dissertation's numbers.\n"
       "  --graphs DIR          folder of the ch45_*.yaml graphs (default: the source tree's graphs/)\n"
       "  --out DIR             also write ch45_results.md, ch45_results.json, ch45_corrections.png\n"
       "  --trials N            trials per case (default 5, as the dissertation)\n"
       "  --max-corrections N   Fig. 4.9 from 1 to N corrections (default 8)\n"
       "  --quick               1 trial, Target 2, velocities 1.0 and 0.4, corrections 1 and 4\n";
  return code;
}

}  // namespace

int main(int argc, char** argv) {
  Runner run;
  run.graphs = TOPSPIN_CH45_GRAPHS;
  std::string out;
  int max_corrections = 8;
  bool quick = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) throw std::invalid_argument(a + " needs a value");
      return argv[++i];
    };
    try {
      if (a == "--graphs") run.graphs = value();
      else if (a == "--out") out = value();
      else if (a == "--trials") run.trials = std::stoi(value());
      else if (a == "--max-corrections") max_corrections = std::stoi(value());
      else if (a == "--quick") quick = true;
      else if (a == "-h" || a == "--help") return usage(std::cout, 0);
      else return usage(std::cerr, 2);
    } catch (const std::exception& e) {
      std::cerr << "topspin-motion-experiments: " << e.what() << "\n";
      return usage(std::cerr, 2);
    }
  }
  if (quick) {
    run.trials = 1;
    max_corrections = 4;
  }
  if (run.trials < 1 || run.trials > 1000 || max_corrections < 1 || max_corrections > 50) return usage(std::cerr, 2);
  for (const std::string& e : run.plugins.load_search_path()) std::cerr << "topspin-motion-experiments: plugin: " << e << "\n";

  const std::vector<Target> targets = quick ? std::vector<Target>{kTargets[1]} : kTargets;
  const std::vector<double> velocities = quick ? std::vector<double>{1.0, 0.4} : kVelocities;
  std::vector<int> ns;
  for (int n = 1; n <= max_corrections; ++n)
    if (!quick || n == 1 || n == 4) ns.push_back(n);

  Json results;
  std::ostringstream md;
  md << "Simulated KR C4 (robot/KukaSimulator: 2-cycle drive delay, 15 Hz second-order lag), virtual time, " << run.trials
     << " trial(s) per case; dissertation values (real robot) in parentheses or the second column.\n\n";

  // Table 4.8.
  md << "### Execution time to 3 mm / 1 deg, zero end velocity (Table 4.8)\n\n| Control method |";
  for (const Target& t : targets) md << " " << t.name << " ours, ms | " << t.name << " dissertation, ms |";
  md << "\n|---|";
  for (std::size_t i = 0; i < targets.size(); ++i) md << "---|---|";
  md << "\n";
  for (const Method& m : kMethods) {
    md << "| " << m.name << " |";
    for (const Target& t : targets) {
      const Json s = run.run("ch45_move", m, {"nodes.experiment.params.target=" + vec(t.x, t.y, t.z)});
      const Json& e = s.value("experiment", Json::object());
      const double mean = e.value("exec_time_ms_mean", std::nan("")), sd = e.value("exec_time_ms_std", std::nan(""));
      results["table_4_8"][m.name][t.name] = {{"mean_ms", mean}, {"std_ms", sd}, {"trials", e.value("exec_time_ms", Json::array())}};
      const std::size_t k = static_cast<std::size_t>(&t - &targets[0]) + (quick ? 1 : 0);
      md << " " << format_num("%.1f (%.1f)", mean, sd) << " | " << format_num("%.1f (%.1f)", kTable48.at(m.name)[k].first, kTable48.at(m.name)[k].second)
         << " |";
    }
    md << "\n";
  }

  // Table 4.9.
  md << "\n### x velocity at Target 2 (Table 4.9), m/s: ours (dissertation); closest approach in mm\n\n| Target velocity |";
  for (const Method& m : kMethods) md << " " << m.name << " |";
  md << "\n|---|";
  for (std::size_t i = 0; i < kMethods.size(); ++i) md << "---|";
  md << "\n";
  for (double v : velocities) {
    md << "| " << format_num("%.1f", v) << " |";
    for (const Method& m : kMethods) {
      const Json s = run.run("ch45_velocity", m, {"nodes.experiment.params.velocity=" + vec(v, 0, 0)});
      const Json& e = s.value("experiment", Json::object());
      const double vx = e.value("velocity_x_mean", std::nan("")), d = e.value("min_distance_mm_mean", std::nan(""));
      const std::size_t k = static_cast<std::size_t>(std::find(kVelocities.begin(), kVelocities.end(), v) - kVelocities.begin());
      results["table_4_9"][m.name][format_num("%.1f", v)] = {{"velocity_x", vx}, {"min_distance_mm", d}, {"speed", e.value("speed_mean", std::nan(""))}};
      md << " " << format_num("%.2f", vx) << " (" << format_num("%.2f", kTable49.at(m.name)[k]) << "); " << format_num("%.0f mm", d) << " |";
    }
    md << "\n";
  }

  // Fig. 4.9.
  md << "\n### Execution time (ms) against the number of corrections (Fig. 4.9; the dissertation gives a plot only)\n\n| Corrections |";
  for (const Method& m : kMethods) md << " " << m.name << " |";
  md << "\n|---|";
  for (std::size_t i = 0; i < kMethods.size(); ++i) md << "---|";
  md << "\n";
  std::map<std::string, std::vector<double>> series;
  for (int n : ns) {
    md << "| " << n << " |";
    for (const Method& m : kMethods) {
      const Json s = run.run("ch45_corrections", m, {"nodes.experiment.params.corrections=" + std::to_string(n)});
      const Json& e = s.value("experiment", Json::object());
      const double mean = e.value("exec_time_ms_mean", std::nan(""));
      series[m.name].push_back(mean);
      Json& cell = results["fig_4_9"][m.name][std::to_string(n)];
      cell = {{"mean_ms", mean}, {"std_ms", e.value("exec_time_ms_std", std::nan(""))}};
      if (m.eki) {
        // Per trial: approximated motions the controller blended (one per correction it took).
        const Json& c = s.value("controller", Json::object());
        cell["blends_per_trial"] = c.value("eki_blends", 0.0) / run.trials;
        cell["skipped_per_trial"] = c.value("eki_skipped_messages", 0.0) / run.trials;
      }
      md << " " << format_num("%.1f", mean) << " |";
    }
    md << "\n";
  }
  results["trials"] = run.trials;
  results["ok"] = run.all_ok;
  results["problems"] = run.problems;

  std::cout << md.str();
  if (!out.empty()) {
    std::filesystem::create_directories(out);
    std::ofstream(out + "/ch45_results.md") << "<!-- written by build/bin/topspin-motion-experiments --out " << out << " -->\n" << md.str();
    std::ofstream(out + "/ch45_results.json") << results.dump(2) << "\n";
    try {
      plot_corrections(out + "/ch45_corrections.png", ns, series);
    } catch (const std::exception& e) {
      run.fail(e.what());
    }
  }
  return run.all_ok ? 0 : 1;
}
