// The `topspin` command line tool.
//
//   topspin run GRAPH [options]          run a graph (exit 0 finished, 1 stopped or failed, 2 invalid
//                                        input, 130/143 interrupted by SIGINT/SIGTERM); --help
//   topspin validate GRAPH [--set K=V]   check a graph without running it
//   topspin graph GRAPH --format dot|mermaid
//   topspin plugins [--json]             every node type with its ports and parameters
//   topspin describe TYPE [--json]       one node type
//   topspin mcap info|cat FILE ...       quick looks into MCAP recordings (mcap_command.cpp)
//   topspin <command> ...                commands contributed by plugins (otg, calibrate, ...)
#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <mutex>
#include <thread>

#include <unistd.h>

#include <csignal>
#include <cstring>
#include <fstream>
#include <iostream>
#include <optional>
#include <string>
#include <vector>

#include "mcap_command.h"
#include "topspin/graph.h"
#include "topspin/plugin_loader.h"
#include "topspin/runtime.h"
#include "topspin/version.h"

namespace {

using topspin::Json;

constexpr int kOk = 0, kRunFailure = 1, kInvalidInput = 2;

std::atomic<bool> g_interrupted{false};

const char* kUsage = R"(usage: topspin <command> [arguments]

commands:
  run GRAPH [options]        run a graph (`topspin run --help`: every option)
      --set KEY=VALUE          override a graph value (repeatable), e.g.
                               --set nodes.est.type=estimation/Ekf --set nodes.est.params.window=12
      --clock virtual|realtime --duration SECONDS --seed N
      --stats                  print per-edge and per-node statistics at the end
      --quiet                  no progress on stderr (every second on a terminal, else every minute)
      --stats-json FILE        write those statistics as JSON
      --summary FILE.json      write the metrics nodes report, keyed by node name, and
                               run: {status, reason, exit_code}
      --record FILE.mcap       record outputs into an MCAP file
      --record-outputs A,B     only these outputs ("node.port"); default: all
      --record-compression C   zstd (default), lz4 or none
      --log-level LEVEL        trace|debug|info|warn|error|off
      --workers N              real-time worker threads (default: all cores, at least 2)
  validate GRAPH [--set KEY=VALUE]...   check a graph; prints every problem, exit 2 if any
  graph GRAPH --format dot|mermaid [--set KEY=VALUE]...
  plugins [--json]           list plugins and every node type with ports and parameters
  describe TYPE [--json]     describe one node type
  mcap info FILE             summary of an MCAP file: status, time range, chunks and their
                             compression, messages per channel
  mcap cat FILE [--topic T]...   its messages as JSON lines (default: every topic)
  help                       this text; `topspin --version` prints the version

exit codes: 0 success, 1 run-time failure, 2 invalid input
  run: 0 finished, 1 stopped by a node's safety stop or failed, 130 interrupted by SIGINT, 143 by SIGTERM
)";

struct Args {
  std::vector<std::string> items;
  std::size_t i = 0;
  bool done() const { return i >= items.size(); }
  const std::string& peek() const { return items[i]; }
  std::string next(const std::string& what) {
    if (done()) throw std::invalid_argument("missing " + what);
    return items[i++];
  }
};

// Loads the build's/installation's plugins, TOPSPIN_PLUGIN_PATH and `extra`; prints refusals.
void load_plugins(topspin::PluginSet& plugins, const std::vector<std::string>& extra, bool* any_refused = nullptr) {
  const auto errors = plugins.load_search_path(extra);
  for (const auto& e : errors) std::cerr << "warning: " << e << "\n";
  if (any_refused) *any_refused = !errors.empty();
}

// Parse, load the plugins the graph names, validate. Throws GraphError.
topspin::ResolvedGraph load_graph(const std::string& file, const std::vector<std::string>& overrides,
                                  topspin::PluginSet& plugins, const std::string& record_file = {},
                                  const std::vector<std::string>& record_outputs = {},
                                  const std::string& record_compression = {}) {
  topspin::ParsedGraph parsed = topspin::parse_graph_file(file, overrides);
  std::vector<std::string> extra;
  for (const auto& [path, where] : parsed.plugin_path) extra.push_back(path);
  load_plugins(plugins, extra);
  topspin::ResolvedGraph graph = topspin::validate_graph(parsed, plugins);
  if (record_file.empty()) return graph;

  // --record: add a core/Recorder fed by the chosen outputs, then validate again.
  std::vector<std::string> outputs = record_outputs;
  if (outputs.empty()) {
    for (const auto& n : graph.nodes)
      for (const auto& o : n.spec.outputs()) outputs.push_back(n.name + "." + o.name);
  }
  Json fragment;
  fragment["nodes"]["__recorder"] = {{"type", "core/Recorder"}, {"params", {{"file", record_file}}}};
  if (!record_compression.empty()) fragment["nodes"]["__recorder"]["params"]["compression"] = record_compression;
  fragment["edges"] = Json::array();
  for (const auto& o : outputs) fragment["edges"].push_back({{"from", o}, {"to", "__recorder.in"}, {"queue", 4096}});
  return topspin::validate_graph(topspin::with_fragment(parsed, fragment, "<--record>"), plugins);
}

void print_type_text(const topspin::NodeSpec& spec, const std::string& plugin, std::ostream& out) {
  out << spec.type() << "  —  " << spec.summary() << "\n";
  if (!plugin.empty()) out << "  plugin: " << plugin << "\n";
  if (!spec.doc_text().empty()) out << "  " << spec.doc_text() << "\n";
  out << "  inputs:" << (spec.inputs().empty() ? " none" : "") << "\n";
  for (const auto& p : spec.inputs())
    out << "    " << p.name << " : " << p.type << (p.optional ? " (optional)" : "") << (p.fan_in ? " (fan-in)" : "")
        << "  " << p.doc << "\n";
  out << "  outputs:" << (spec.outputs().empty() ? " none" : "") << "\n";
  for (const auto& p : spec.outputs()) out << "    " << p.name << " : " << p.type << "  " << p.doc << "\n";
  if (spec.has_dynamic_ports()) out << "  (more ports depend on the parameters)\n";
  out << "  parameters:" << (spec.params().empty() ? " none" : "") << "\n";
  for (const auto& p : spec.params()) {
    out << "    " << p.name() << " : " << topspin::to_string(p.type());
    if (!p.unit_text().empty()) out << " [" << p.unit_text() << "]";
    if (p.is_required()) out << " (required)";
    else if (p.default_value()) out << " = " << topspin::format_param_value(*p.default_value());
    if (p.lower() || p.upper()) {
      out << "  range " << (p.lower() ? (p.lower_exclusive() ? "(" : "[") + topspin::format_double(*p.lower()) : "(-inf")
          << ", " << (p.upper() ? topspin::format_double(*p.upper()) + "]" : "inf)");
    }
    if (!p.choices().empty()) {
      out << "  one of {";
      for (std::size_t i = 0; i < p.choices().size(); ++i) out << (i ? ", " : "") << p.choices()[i];
      out << "}";
    }
    if (p.exact_size()) out << "  size " << *p.exact_size();
    out << "\n      " << p.doc_text() << "\n";
  }
}

// Edit distance, for naming the option a mistyped one was meant to be.
std::size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diag = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diag = up;
    }
  }
  return row[b.size()];
}

// Throws invalid_argument for the first argument CLI11 left over: an unknown option names itself
// and the closest option `app` knows, a stray word names itself.
void refuse_extras(const CLI::App& app, const std::vector<std::string>& extras) {
  if (extras.empty()) return;
  std::string arg = extras.front();
  for (const std::string& e : extras)
    if (!e.empty() && e[0] == '-') {
      arg = e;
      break;
    }
  if (arg.rfind("--", 0) != 0 && !(arg.size() == 2 && arg[0] == '-'))
    throw std::invalid_argument("unexpected argument '" + arg + "' (see `" + app.get_name() + " --help`)");
  const std::size_t eq = arg.find('=');
  if (eq != std::string::npos) arg.resize(eq);
  std::string best;
  std::size_t best_distance = std::string::npos;
  for (const CLI::Option* o : app.get_options()) {
    for (const std::string& name : o->get_lnames()) {
      const std::size_t d = edit_distance(arg, "--" + name);
      if (d < best_distance) best_distance = d, best = "--" + name;
    }
  }
  std::string text = "unknown option '" + arg + "'";
  // Only a near miss is a suggestion; past a third of the word it is another word.
  if (!best.empty() && best_distance <= std::max<std::size_t>(2, arg.size() / 3)) text += "; did you mean '" + best + "'?";
  throw std::invalid_argument(text + " (see `" + app.get_name() + " --help`)");
}

// Parses what is left of `args` with `app`. Returns an exit code when the command is done (its
// help printed on stdout: 0), nothing when it goes on; throws invalid_argument on bad arguments.
std::optional<int> parse_command(CLI::App& app, const Args& args) {
  app.allow_extras(true);  // refused by refuse_extras(), which names the closest option
  std::vector<std::string> argv(args.items.begin() + static_cast<long>(args.i), args.items.end());
  std::reverse(argv.begin(), argv.end());  // CLI11 takes the arguments last first
  try {
    app.parse(argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    refuse_extras(app, app.remaining());
    throw std::invalid_argument(std::string(e.what()) + " (see `" + app.get_name() + " --help`)");
  }
  refuse_extras(app, app.remaining());
  return std::nullopt;
}

int cmd_plugins(Args& args) {
  bool json = false;
  CLI::App app{"List the plugins found and every node type with its ports and parameters.", "topspin plugins"};
  app.add_flag("--json", json, "as JSON, for tools");
  if (auto done = parse_command(app, args)) return *done;
  topspin::PluginSet plugins;
  bool refused = false;
  load_plugins(plugins, {}, &refused);
  if (json) {
    Json j = Json::array();
    for (const auto& p : plugins.plugins()) {
      Json types = Json::array();
      for (const auto& t : p.node_types) types.push_back(plugins.find(t)->spec().to_json());
      j.push_back({{"name", p.name}, {"version", p.version}, {"file", p.file}, {"node_types", types},
                   {"commands", p.commands}});
    }
    std::cout << j.dump(2) << "\n";
  } else {
    for (const auto& p : plugins.plugins()) {
      std::cout << "plugin " << p.name << " " << p.version << "  (" << p.file << ")\n";
      for (const auto& c : p.commands) std::cout << "  command: topspin " << c << "\n";
      for (const auto& t : p.node_types) {
        std::cout << "\n";
        print_type_text(plugins.find(t)->spec(), "", std::cout);
      }
      std::cout << "\n";
    }
  }
  return refused ? kInvalidInput : kOk;
}

int cmd_describe(Args& args) {
  std::string type;
  bool json = false;
  CLI::App app{"Describe one node type: its ports and parameters.", "topspin describe"};
  app.add_option("type", type, "the node type, e.g. core/Synchronizer")->required();
  app.add_flag("--json", json, "as JSON, for tools");
  if (auto done = parse_command(app, args)) return *done;
  topspin::PluginSet plugins;
  load_plugins(plugins, {});
  const topspin::NodeFactory* f = plugins.find(type);
  if (!f) {
    std::cerr << "error: unknown node type '" << type << "'; `topspin plugins` lists them\n";
    return kInvalidInput;
  }
  if (json) {
    Json j = f->spec().to_json();
    j["plugin"] = plugins.plugin_of(type);
    std::cout << j.dump(2) << "\n";
  } else {
    print_type_text(f->spec(), plugins.plugin_of(type), std::cout);
  }
  return kOk;
}

int cmd_validate_or_graph(Args& args, bool render) {
  std::string file;
  std::vector<std::string> overrides;
  std::string format;
  CLI::App app{render ? "Draw a graph as Graphviz dot or Mermaid text on stdout."
                      : "Check a graph without running it: every problem with its file:line:column, exit 2 if any.",
               render ? "topspin graph" : "topspin validate"};
  app.add_option("graph", file, "the graph file (YAML)")->required();
  app.add_option("--set", overrides, "override a graph value (repeatable)")->type_name("KEY=VALUE")->allow_extra_args(false);
  if (render) app.add_option("--format", format, "dot or mermaid")->required()->check(CLI::IsMember({"dot", "mermaid"}));
  if (auto done = parse_command(app, args)) return *done;
  topspin::PluginSet plugins;
  topspin::ResolvedGraph graph = load_graph(file, overrides, plugins);
  for (const auto& w : graph.warnings) std::cerr << w.format() << "\n";
  if (render) {
    std::cout << (format == "dot" ? topspin::graph_to_dot(graph) : topspin::graph_to_mermaid(graph));
  } else {
    std::cout << file << ": ok (" << graph.nodes.size() << " nodes, " << graph.edges.size() << " edges)\n";
  }
  return kOk;
}

std::atomic<int> g_signal{0};
extern "C" void on_run_signal(int sig) {
  int none = 0;
  g_signal.compare_exchange_strong(none, sig);
  g_interrupted.store(true);
}

// Progress of a long run on stderr: rewritten in place every second on a terminal, a line a
// minute otherwise (logs, CI). Counts what the runtime delivers, through RunOptions::on_delivery.
class ProgressReporter {
 public:
  ProgressReporter(topspin::RunOptions& options, std::optional<topspin::Duration> duration)
      : duration_(duration), terminal_(isatty(STDERR_FILENO) != 0) {
    auto previous = std::move(options.on_delivery);
    options.on_delivery = [this, previous](const topspin::EdgeDef& e, const topspin::Packet& p) {
      messages_.fetch_add(1, std::memory_order_relaxed);
      if (p.stamp.ns > clock_ns_.load(std::memory_order_relaxed)) clock_ns_.store(p.stamp.ns, std::memory_order_relaxed);
      if (previous) previous(e, p);
    };
    thread_ = std::thread([this] { loop(); });
  }
  ~ProgressReporter() {
    {
      std::lock_guard lock(mutex_);
      done_ = true;
    }
    wake_.notify_all();
    thread_.join();
  }

 private:
  void loop() {
    using Clock = std::chrono::steady_clock;
    const auto interval = terminal_ ? std::chrono::seconds(1) : std::chrono::seconds(60);
    const auto t0 = Clock::now();
    auto last_t = t0;
    std::uint64_t last_messages = 0;
    bool shown = false;
    std::unique_lock lock(mutex_);
    while (!wake_.wait_for(lock, interval, [this] { return done_; })) {
      const auto now = Clock::now();
      const double wall = std::chrono::duration<double>(now - t0).count();
      const double clock = static_cast<double>(clock_ns_.load(std::memory_order_relaxed)) * 1e-9;
      const std::uint64_t messages = messages_.load(std::memory_order_relaxed);
      const double rate =
          static_cast<double>(messages - last_messages) / std::chrono::duration<double>(now - last_t).count();
      last_t = now;
      last_messages = messages;
      char total[48] = "";
      if (duration_) std::snprintf(total, sizeof total, " / %.1f", duration_->to_seconds());
      char line[160];
      std::snprintf(line, sizeof line, "run clock %.1f%s s, %.2fx real time, %.0f messages/s", clock, total,
                    wall > 0 ? clock / wall : 0.0, rate);
      if (terminal_) std::fprintf(stderr, "\r%s\033[K", line);
      else std::fprintf(stderr, "%s\n", line);
      std::fflush(stderr);
      shown = true;
    }
    if (terminal_ && shown) std::fprintf(stderr, "\r\033[K");
  }

  std::optional<topspin::Duration> duration_;
  bool terminal_;
  std::atomic<std::uint64_t> messages_{0};
  std::atomic<std::int64_t> clock_ns_{0};
  std::mutex mutex_;
  std::condition_variable wake_;
  bool done_ = false;
  std::thread thread_;
};

const char* signal_name(int sig) { return sig == SIGTERM ? "SIGTERM" : sig == SIGINT ? "SIGINT" : "a signal"; }

int cmd_run(Args& args) {
  std::string file;
  std::vector<std::string> overrides, record_outputs;
  std::string summary_file, stats_json, record_file, record_compression, log_level, clock, seed;
  double duration = 0;
  bool stats = false, quiet = false;
  topspin::RunOptions options;

  CLI::App app{"Run a graph. Exit codes: 0 finished, 1 stopped (a node's safety stop) or failed, 2 invalid input, "
               "130 interrupted by SIGINT, 143 by SIGTERM.",
               "topspin run"};
  app.add_option("graph", file, "the graph file (YAML)")->required();
  app.add_option("--set", overrides,
                 "override a graph value (repeatable), e.g. --set nodes.est.type=estimation/Ekf "
                 "--set nodes.est.params.window=12")
      ->type_name("KEY=VALUE")
      ->allow_extra_args(false);
  app.add_option("--clock", clock, "virtual or realtime (default: settings.clock)")
      ->check(CLI::IsMember({"virtual", "realtime"}));
  CLI::Option* duration_option = app.add_option("--duration", duration, "end the run at this run-clock time (default: settings.duration)")
      ->type_name("SECONDS")
      ->check(CLI::PositiveNumber);
  app.add_option("--seed", seed, "the graph seed (settings.seed)")->type_name("N");
  app.add_flag("--quiet,-q", quiet, "no progress line on stderr (shown every second on a terminal, every minute otherwise)");
  app.add_flag("--stats", stats, "print per-edge and per-node statistics at the end");
  app.add_option("--stats-json", stats_json, "write those statistics as JSON")->type_name("FILE");
  app.add_option("--summary", summary_file,
                 "write the metrics nodes report, keyed by node name, and run: {status, reason, exit_code}")
      ->type_name("FILE.json");
  app.add_option("--record", record_file, "record outputs into an MCAP file")->type_name("FILE.mcap");
  app.add_option("--record-outputs", record_outputs, "only these outputs (\"node.port\"); default: all")
      ->type_name("A,B")
      ->delimiter(',')
      ->allow_extra_args(false);
  app.add_option("--record-compression", record_compression, "zstd (default), lz4 or none")->type_name("C");
  app.add_option("--log-level", log_level, "trace|debug|info|warn|error|off")->type_name("LEVEL");
  app.add_option("--workers", options.workers, "real-time worker threads (default: all cores, at least 2)")
      ->type_name("N")
      ->check(CLI::NonNegativeNumber);

  if (auto done = parse_command(app, args)) return *done;
  if (!clock.empty()) options.clock = clock == "virtual" ? topspin::ClockMode::kVirtual : topspin::ClockMode::kRealtime;
  if (duration_option->count() > 0) options.duration = topspin::Duration::seconds(duration);
  if (!seed.empty()) overrides.push_back("settings.seed=" + seed);
  if (!log_level.empty()) {
    if (spdlog::level::from_str(log_level) == spdlog::level::off && log_level != "off")
      throw std::invalid_argument("unknown log level '" + log_level + "'");
    overrides.push_back("settings.log_level=" + log_level);
    spdlog::set_level(spdlog::level::from_str(log_level));
  }
  if (!record_outputs.empty() && record_file.empty()) throw std::invalid_argument("--record-outputs needs --record");
  if (!record_compression.empty() && record_file.empty())
    throw std::invalid_argument("--record-compression needs --record");

  topspin::PluginSet plugins;
  topspin::ResolvedGraph graph = load_graph(file, overrides, plugins, record_file, record_outputs, record_compression);
  for (const auto& w : graph.warnings) std::cerr << w.format() << "\n";
  options.plugins = plugins.manifest_entries();
  options.cancel = &g_interrupted;
  std::signal(SIGINT, on_run_signal);
  std::signal(SIGTERM, on_run_signal);

  topspin::RunResult result;
  {
    std::optional<ProgressReporter> progress;
    if (!quiet) progress.emplace(options, options.duration ? options.duration : graph.settings.duration);
    result = topspin::run_graph(graph, options);
  }
  const int sig = g_signal.load();
  const int code = topspin::run_exit_code(result, sig);
  std::string reason = result.ok ? result.stop_reason : "node '" + result.failed_node + "' failed: " + result.error;
  if (result.status == topspin::RunStatus::kInterrupted) reason = std::string("interrupted by ") + signal_name(sig);

  if (stats) std::cout << result.stats.format_table();
  if (!stats_json.empty()) {
    std::ofstream f(stats_json);
    f << result.stats.to_json().dump(2) << "\n";
    if (!f) std::cerr << "error: cannot write " << stats_json << "\n";
  }
  if (!summary_file.empty()) {
    Json summary = result.summary;
    // Nodes report under their own names; a node named "run" would be overwritten here.
    if (summary.contains("run")) std::cerr << "warning: the summary's 'run' entry replaces what node 'run' reported\n";
    summary["run"] = {{"status", topspin::to_string(result.status)}, {"reason", reason}, {"exit_code", code}};
    std::ofstream f(summary_file);
    f << summary.dump(2) << "\n";
    if (!f) {
      std::cerr << "error: cannot write " << summary_file << "\n";
      return code == kOk ? kRunFailure : code;
    }
  }
  switch (result.status) {
    case topspin::RunStatus::kFailed: std::cerr << "error: " << reason << "\n"; break;
    case topspin::RunStatus::kStopped: std::cerr << "error: run stopped: " << reason << "\n"; break;
    case topspin::RunStatus::kInterrupted:
      std::cerr << "run " << reason << " at run clock " << result.stats.end_time_seconds << " s\n";
      break;
    case topspin::RunStatus::kFinished:
      spdlog::info("run finished: {} ({:.3f} s wall, run clock {:.3f} s)", reason, result.stats.wall_seconds,
                   result.stats.end_time_seconds);
      break;
  }
  return code;
}

int cmd_plugin_command(const std::string& name, Args& args) {
  topspin::PluginSet plugins;
  load_plugins(plugins, {});
  const topspin::PluginCommand* c = plugins.find_command(name);
  if (!c) {
    std::cerr << "error: unknown command '" << name << "'\n\n" << kUsage;
    for (const auto* pc : plugins.commands()) std::cerr << "  " << pc->name << "  " << pc->summary << "\n";
    return kInvalidInput;
  }
  std::vector<std::string> rest(args.items.begin() + static_cast<long>(args.i), args.items.end());
  return c->run(rest, std::cout, std::cerr);
}

}  // namespace

int main(int argc, char** argv) {
  spdlog::set_pattern("[%H:%M:%S.%e] [%l] %v");
  // Before any plugin command solves with Ceres: its glog lines go into the project's log too
  // (a graph run then sets the graph's level).
  topspin::route_library_logging("warn");
  Args args;
  for (int i = 1; i < argc; ++i) args.items.emplace_back(argv[i]);
  if (args.done()) {
    std::cerr << kUsage;
    return kInvalidInput;
  }
  const std::string cmd = args.next("command");
  try {
    if (cmd == "help" || cmd == "--help" || cmd == "-h") {
      std::cout << kUsage;
      topspin::PluginSet plugins;
      plugins.load_search_path();
      if (!plugins.commands().empty()) std::cout << "\nplugin commands:\n";
      for (const auto* c : plugins.commands()) std::cout << "  " << c->name << "  " << c->summary << "\n";
      return kOk;
    }
    if (cmd == "--version" || cmd == "version") {
      std::cout << "topspin " << TOPSPIN_VERSION_STRING << " (" << TOPSPIN_COMPILER_ID << ")\n";
      return kOk;
    }
    if (cmd == "run") return cmd_run(args);
    if (cmd == "validate") return cmd_validate_or_graph(args, false);
    if (cmd == "graph") return cmd_validate_or_graph(args, true);
    if (cmd == "plugins") return cmd_plugins(args);
    if (cmd == "describe") return cmd_describe(args);
    if (cmd == "mcap")
      return topspin::cli::run_mcap_command({args.items.begin() + static_cast<long>(args.i), args.items.end()},
                                            std::cout, std::cerr);
    return cmd_plugin_command(cmd, args);
  } catch (const topspin::GraphError& e) {
    std::cerr << e.format();
    return kInvalidInput;
  } catch (const topspin::PluginLoadError& e) {
    std::cerr << "error: " << e.what() << "\n";
    return kInvalidInput;
  } catch (const std::invalid_argument& e) {
    std::cerr << "error: " << e.what() << "\n\n" << kUsage;
    return kInvalidInput;
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
    return kRunFailure;
  }
}
