// `topspin spin-train` and `topspin spin-eval` (spin_commands.h): the logo CNN trained and
// scored on rendered spin-camera crops. Plain C++ (libtorch stays behind logo_cnn.h).
#include "topspin/logo_cnn/spin_commands.h"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <mutex>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <thread>

#include <nlohmann/json.hpp>
#include <topspin/command_line.h>

#include "topspin/logo/rendered_logo_set.h"

namespace topspin::logo_cnn {
namespace {

using nlohmann::json;

struct UsageError : std::invalid_argument {
  using std::invalid_argument::invalid_argument;
};


std::string fixed(double v, int prec) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", prec, v);
  return buf;
}

std::string duration_text(double s) {
  if (!std::isfinite(s) || s < 0) return "--";
  const long t = std::lround(s);
  char buf[32];
  if (t >= 3600) std::snprintf(buf, sizeof buf, "%ldh%02ldm", t / 3600, (t / 60) % 60);
  else std::snprintf(buf, sizeof buf, "%ldm%02lds", t / 60, t % 60);
  return buf;
}

double now_s() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

// A bar rewritten in place with '\r' on a terminal; elsewhere (a log file, a pipe) nothing, the
// commands print whole lines instead.
class Progress {
 public:
  Progress(std::ostream& out, bool enabled) : out_(out), enabled_(enabled) {}
  bool enabled() const { return enabled_; }
  void begin(std::string label) {
    label_ = std::move(label);
    start_ = now_s();
    last_ = 0;
  }
  void update(int done, int total, const std::string& status = {}) {
    if (!enabled_) return;
    const double t = now_s();
    if (done < total && t - last_ < 0.2) return;  // a terminal need not be redrawn per batch
    last_ = t;
    total = std::max(total, 1);
    const int width = 30, filled = static_cast<int>(std::lround(static_cast<double>(width) * done / total));
    const double elapsed = t - start_, eta = done > 0 ? elapsed * (total - done) / done : -1;
    out_ << '\r' << label_ << " [" << std::string(static_cast<std::size_t>(filled), '#')
         << std::string(static_cast<std::size_t>(width - filled), '.') << "] " << done << "/" << total << "  elapsed "
         << duration_text(elapsed) << "  eta " << duration_text(eta);
    if (!status.empty()) out_ << "  " << status;
    out_ << "\x1b[K" << std::flush;
  }
  void end() {
    if (enabled_) out_ << "\r\x1b[K" << std::flush;
  }

 private:
  std::ostream& out_;
  bool enabled_;
  std::string label_;
  double start_ = 0, last_ = 0;
};

bool is_terminal(const std::ostream& out) { return &out == &std::cout && ::isatty(STDOUT_FILENO); }

std::string metrics_text(const Metrics& m) {
  return "accuracy " + fixed(m.accuracy, 3) + "  vector angle " + fixed(m.mean_vector_angle_deg, 2) + " deg (median " +
         fixed(m.median_vector_angle_deg, 2) + ")  geodesic " + fixed(m.mean_geodesic_deg, 2) + " deg (median " +
         fixed(m.median_geodesic_deg, 2) + ")  loss " + fixed(m.loss, 4) + "  [" + std::to_string(m.crops) + " crops, " +
         std::to_string(m.scored) + " scored]";
}

json metrics_json(const Metrics& m) { return json::parse(m.to_json()); }

// Refuses a path whose folder does not exist (before minutes of training, not after).
void check_writable_target(const std::string& path) {
  const std::filesystem::path p(path);
  const auto dir = p.parent_path().empty() ? std::filesystem::path(".") : p.parent_path();
  std::error_code ec;
  if (!std::filesystem::is_directory(dir, ec)) throw UsageError("--out " + path + ": folder " + dir.string() + " does not exist");
  if (std::filesystem::is_directory(p, ec)) throw UsageError("--out " + path + " is a folder; name the model file");
}

// Runs the command: 0 ok, 2 bad arguments (CLI11's or the checks after parsing), 1 a failure.
// --help prints the usage on `out`.
template <class F>
int guarded(CLI::App& app, const std::vector<std::string>& args, std::ostream& out, std::ostream& err, F&& body) {
  try {
    if (auto done = parse_command(app, args, out, err)) return *done;
  } catch (const std::invalid_argument& e) {
    err << "error: " << e.what() << "\n";
    return 2;
  }
  try {
    return body();
  } catch (const UsageError& e) {
    err << "error: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    err << "error: " << e.what() << "\n";
    return 1;
  }
}

}  // namespace

std::string record_path_for(const std::string& model_path) {
  return std::filesystem::path(model_path).replace_extension(".json").string();
}

std::vector<LabelledCrop> render_labelled_crops(int n, std::uint64_t seed, const std::function<void(int, int)>& progress,
                                                int threads) {
  constexpr int kStreams = 2;
  n = std::max(0, n);
  std::vector<std::vector<LabelledCrop>> streams(kStreams);
  std::atomic<int> done{0};
  std::mutex progress_mutex;
  std::vector<std::string> errors(kStreams);
  auto render_stream = [&](int s) {
    try {
      const int want = n / kStreams + (s < n % kStreams ? 1 : 0);
      logo::RenderedLogoSetOptions o;
      o.seed = seed * kStreams + static_cast<std::uint64_t>(s);
      logo::RenderedLogoSet set(o);
      auto& out = streams[static_cast<std::size_t>(s)];
      out.reserve(static_cast<std::size_t>(want));
      // In chunks, for the progress display; a chunk that yields nothing means the set cannot
      // make more (never with the default camera, but it must not loop forever).
      while (static_cast<int>(out.size()) < want) {
        const auto samples = set.random_samples(std::min(100, want - static_cast<int>(out.size())));
        if (samples.empty()) throw std::runtime_error("the rendered logo set produced no crops (seed " + std::to_string(o.seed) + ")");
        for (const auto& smp : samples) out.push_back(LabelledCrop{smp.crop.image, smp.truth.visible, smp.truth.view_from_ball});
        const int d = done.fetch_add(static_cast<int>(samples.size())) + static_cast<int>(samples.size());
        if (progress) {
          std::lock_guard<std::mutex> lock(progress_mutex);
          progress(d, n);
        }
      }
    } catch (const std::exception& e) {
      errors[static_cast<std::size_t>(s)] = e.what();
    }
  };
  if (threads >= 2) {
    std::vector<std::thread> pool;
    for (int s = 0; s < kStreams; ++s) pool.emplace_back(render_stream, s);
    for (auto& t : pool) t.join();
  } else {
    for (int s = 0; s < kStreams; ++s) render_stream(s);
  }
  for (const auto& e : errors)
    if (!e.empty()) throw std::runtime_error(e);
  std::vector<LabelledCrop> out;
  out.reserve(static_cast<std::size_t>(n));
  for (std::size_t i = 0; static_cast<int>(out.size()) < n; ++i)
    for (auto& st : streams)
      if (i < st.size()) out.push_back(std::move(st[i]));
  return out;
}

void write_crop_cache(const std::string& path, const std::vector<LabelledCrop>& crops, std::uint64_t seed) {
  const int size = crops.empty() ? 0 : crops.front().image.rows;
  const std::string tmp = path + ".partial";
  {
    std::ofstream f(tmp, std::ios::binary);
    if (!f) throw std::runtime_error("cannot write crop cache " + path);
    f << "topspin-logo-crops 1 " << crops.size() << " " << seed << " " << size << "\n";
    for (const auto& c : crops) {
      if (c.image.type() != CV_8UC3 || c.image.rows != size || c.image.cols != size)
        throw std::runtime_error("crop cache " + path + ": crops of different sizes");
      const char v = c.visible ? 1 : 0;
      f.write(&v, 1);
      const double q[4] = {c.view_from_ball.w(), c.view_from_ball.x(), c.view_from_ball.y(), c.view_from_ball.z()};
      f.write(reinterpret_cast<const char*>(q), sizeof q);
      for (int y = 0; y < size; ++y) f.write(reinterpret_cast<const char*>(c.image.ptr(y)), size * 3);
    }
    if (!f) throw std::runtime_error("cannot write crop cache " + path);
  }
  std::filesystem::rename(tmp, path);
}

bool read_crop_cache(const std::string& path, int n, std::uint64_t seed, int size, std::vector<LabelledCrop>& crops) {
  std::ifstream f(path, std::ios::binary);
  if (!f) return false;
  std::string header;
  std::getline(f, header);
  std::istringstream h(header);
  std::string magic;
  int version = 0, size_in = 0;
  long long n_in = -1;
  unsigned long long seed_in = 0;
  h >> magic >> version >> n_in >> seed_in >> size_in;
  if (!h || magic != "topspin-logo-crops" || version != 1)
    throw std::runtime_error("crop cache " + path + ": not a crop cache file (header '" + header.substr(0, 60) + "')");
  if (n_in != n || seed_in != seed || size_in != size)
    throw std::runtime_error("crop cache " + path + " holds " + std::to_string(n_in) + " crops of seed " +
                             std::to_string(seed_in) + " (" + std::to_string(size_in) + " px), not " + std::to_string(n) +
                             " of seed " + std::to_string(seed) + " (" + std::to_string(size) +
                             " px); name another cache file or delete it");
  crops.assign(static_cast<std::size_t>(n), LabelledCrop{});
  for (auto& c : crops) {
    char v = 0;
    double q[4];
    f.read(&v, 1);
    f.read(reinterpret_cast<char*>(q), sizeof q);
    c.visible = v != 0;
    c.view_from_ball = Eigen::Quaterniond(q[0], q[1], q[2], q[3]);
    c.image.create(size, size, CV_8UC3);
    for (int y = 0; y < size; ++y) f.read(reinterpret_cast<char*>(c.image.ptr(y)), size * 3);
    if (!f) throw std::runtime_error("crop cache " + path + " is truncated");
  }
  return true;
}

int spin_train_command(const std::vector<std::string>& args, std::ostream& out, std::ostream& err) {
  CLI::App app{"Renders --crops labelled crops of the spin camera (seed --seed), holds out --validation of them, "
               "trains the logo CNN (ResNet of --stages stages of --depth basic blocks, widths --width * 2^stage, two "
               "FC layers of --fc) with the conditional loss, and writes FILE.pt and FILE.json (configs, learning "
               "curve, metrics). Exit codes: 0 ok, 2 bad arguments, 1 a failure.",
               "topspin spin-train"};
  NetworkConfig net;
  TrainingConfig tr;
  int crops = 10000, test_crops = 0, threads = 2;
  std::int64_t test_seed = -1;
  std::string out_path, cache_path, rotation, loss, init_path;
  bool quiet = false, no_coordinates = false, no_turns = false, unit_pose = false;
  app.add_option("--out", out_path, "the model file to write (and FILE.json next to it)")
      ->type_name("FILE.pt")
      ->required();
  app.add_option("--crops", crops, "labelled crops to render")->check(CLI::Range(10, 10000000))->capture_default_str();
  app.add_option("--epochs", tr.epochs, "training epochs")->check(CLI::Range(1, 100000))->capture_default_str();
  app.add_option("--batch", tr.batch, "batch size")->check(CLI::Range(2, 65536))->capture_default_str();
  app.add_option("--lr", tr.learning_rate, "learning rate")->check(CLI::Range(1e-8, 10.0))->capture_default_str();
  app.add_option("--final-lr", tr.final_lr_fraction, "final learning rate, as a fraction of --lr")
      ->check(CLI::Range(1e-6, 1.0))
      ->capture_default_str();
  app.add_option("--weight-decay", tr.weight_decay, "weight decay")->check(CLI::Range(0.0, 0.999))->capture_default_str();
  app.add_option("--optimizer", tr.optimizer, "adam or sgd")->check(CLI::IsMember({"adam", "sgd"}))->capture_default_str();
  app.add_option("--seed", tr.seed, "seed of the rendered crops and of the training")
      ->check(CLI::Range(std::uint64_t{0}, std::uint64_t{1} << 62))
      ->capture_default_str();
  app.add_option("--width", net.base_width, "channels of the first stage")->check(CLI::Range(1, 256))->capture_default_str();
  app.add_option("--depth", net.blocks_per_stage, "basic blocks per stage")->check(CLI::Range(1, 8))->capture_default_str();
  app.add_option("--stages", net.stages, "ResNet stages")->check(CLI::Range(1, 6))->capture_default_str();
  app.add_option("--fc", net.fc_width, "width of the two FC layers")->check(CLI::Range(1, 4096))->capture_default_str();
  app.add_option("--stem-stride", net.stem_stride, "stride of the stem convolution")
      ->check(CLI::Range(1, 2))
      ->capture_default_str();
  app.add_flag("--no-coordinates", no_coordinates, "no pixel-coordinate input channels (the plain ResNet input)");
  app.add_option("--dropout", net.dropout, "dropout before the FC layers")->check(CLI::Range(0.0, 0.95))->capture_default_str();
  app.add_option("--rotation", rotation, "rotation output: quaternion or axis_angle");
  app.add_option("--loss", loss, "pose loss: squared or absolute");
  app.add_option("--validation", tr.validation_fraction, "fraction of the crops held out for validation")
      ->check(CLI::Range(0.0, 0.9))
      ->capture_default_str();
  app.add_option("--noise", tr.noise_fraction, "fraction of noise crops")->check(CLI::Range(0.0, 1.0))->capture_default_str();
  app.add_flag("--no-turns", no_turns, "no quarter-turn augmentation");
  app.add_flag("--unit-pose", unit_pose,
               "the loss compares the pose output scaled to unit length (not the raw one, the paper's)");
  app.add_option("--init", init_path,
                 "continue training this model file (a spin-train --out of the same architecture options) instead "
                 "of a new network; the record names it and how it was made")
      ->type_name("MODEL.pt");
  app.add_option("--crop-cache", cache_path,
                 "keep the rendered training crops in FILE for the next run of the same --crops and --seed")
      ->type_name("FILE");
  app.add_option("--test-crops", test_crops, "also score the result on this many crops of --test-seed")
      ->check(CLI::Range(0, 10000000))
      ->capture_default_str();
  app.add_option("--test-seed", test_seed, "seed of the test crops (default: --seed + 1000)")
      ->check(CLI::Range(std::int64_t{0}, std::int64_t{1} << 62));
  app.add_option("--threads", threads, "libtorch and rendering threads")->check(CLI::Range(1, 256))->capture_default_str();
  app.add_flag("--quiet", quiet, "no progress output");
  return guarded(app, args, out, err, [&] {
    if (no_coordinates) net.coordinate_channels = false;
    if (no_turns) tr.quarter_turns = false;
    if (unit_pose) tr.normalize_pose = true;
    if (app.count("--rotation")) {
      try {
        net.rotation = rotation_output_from_string(rotation);
      } catch (const std::invalid_argument& e) {
        throw UsageError(std::string("--rotation: ") + e.what());
      }
    }
    if (app.count("--loss")) {
      try {
        tr.loss = loss_norm_from_string(loss);
      } catch (const std::invalid_argument& e) {
        throw UsageError(std::string("--loss: ") + e.what());
      }
    }
    if (const std::string bad = net.validate(); !bad.empty()) throw UsageError(bad);
    if (const std::string bad = tr.validate(); !bad.empty()) throw UsageError(bad);
    check_writable_target(out_path);
    // Loaded before minutes of rendering; the architecture options (defaults or given) must be
    // the model's, so that the record's network is the one trained.
    std::optional<LogoCnn> initial;
    if (!init_path.empty()) {
      try {
        initial.emplace(LogoCnn::load(init_path, &net));
      } catch (const ModelFileError& e) {
        throw UsageError(std::string("--init: ") + e.what() +
                         " (spin-train needs the model's architecture options, e.g. --width, --fc)");
      }
    }
    if (test_seed < 0) test_seed = static_cast<std::int64_t>(tr.seed) + 1000;
    set_torch_threads(threads);

    Progress bar(out, !quiet && is_terminal(out));
    const double t_start = now_s();
    if (!quiet)
      out << "network: " << net.to_json() << "  (" << fixed(net.multiply_adds() / 1e6, 1) << " M multiply-adds per crop)\n"
          << "training: " << tr.to_json() << "\nrendering " << crops << " crops (seed " << tr.seed << ") ...\n"
          << std::flush;
    std::vector<LabelledCrop> data;
    if (cache_path.empty() || !read_crop_cache(cache_path, crops, tr.seed, net.input_size, data)) {
      bar.begin("render");
      data = render_labelled_crops(crops, tr.seed, [&](int d, int n) { bar.update(d, n); }, threads);
      bar.end();
      if (!cache_path.empty()) write_crop_cache(cache_path, data, tr.seed);
    } else if (!quiet) {
      out << "crops read from " << cache_path << "\n";
    }
    const double render_s = now_s() - t_start;
    int visible = 0;
    for (const auto& c : data) visible += c.visible;
    if (!quiet)
      out << "rendered " << data.size() << " crops in " << duration_text(render_s) << " (" << visible
          << " with the logo facing the camera)\n"
          << std::flush;

    json curve = json::array();
    bar.begin("train");
    double last_loss = 0;
    int current_epoch = 1;
    const auto on_epoch = [&](const EpochReport& e) {
      json row = {{"epoch", e.epoch}, {"learning_rate", e.learning_rate}, {"train_loss", e.train_loss},
                  {"seconds", e.seconds}};
      if (e.validated) row["validation"] = metrics_json(e.validation);
      curve.push_back(row);
      last_loss = e.train_loss;
      current_epoch = e.epoch + 1;
      if (quiet) return;
      bar.end();
      out << "epoch " << e.epoch << "/" << e.epochs << "  lr " << fixed(e.learning_rate * 1e3, 3) << "e-3  train loss "
          << fixed(e.train_loss, 4);
      if (e.validated) out << "  | validation " << metrics_text(e.validation);
      out << "  " << duration_text(e.seconds) << "\n" << std::flush;
    };
    const auto on_batch = [&](int done, int total) {
      bar.update(done, total, "epoch " + std::to_string(std::min(current_epoch, tr.epochs)) + "/" +
                                  std::to_string(tr.epochs) + "  last loss " + fixed(last_loss, 4));
    };
    const TrainingResult r =
        initial ? train(data, *initial, tr, on_epoch, on_batch) : train(data, net, tr, on_epoch, on_batch);
    bar.end();
    const double train_s = r.history.empty() ? 0 : r.history.back().seconds;

    json record = {{"command", "topspin spin-train"},
                   {"network", json::parse(net.to_json())},
                   {"training", json::parse(tr.to_json())},
                   {"crops", data.size()},
                   {"crops_visible", visible},
                   {"render_seed", tr.seed},
                   {"train_crops", r.train_crops},
                   {"validation_crops", r.validation_crops},
                   {"torch_threads", threads},
                   {"render_seconds", render_s},
                   {"train_seconds", train_s},
                   {"parameters", r.model.parameter_count()},
                   {"multiply_adds", net.multiply_adds()},
                   {"learning_curve", curve}};
    std::string args_text;
    for (const auto& a : args) args_text += (args_text.empty() ? "" : " ") + a;
    record["arguments"] = args_text;
    if (initial) {
      // The chain of runs that made the weights: the initial model's own command, arguments,
      // final metrics and (if it was resumed too) its own initial model.
      json from = {{"model", init_path}};
      try {
        const json prev = json::parse(initial->training_json());
        for (const char* key : {"command", "arguments", "train_seconds", "validation", "test", "init"})
          if (prev.is_object() && prev.contains(key)) from[key] = prev[key];
      } catch (const json::exception&) {
        // A model whose record is no JSON object still names its file; nothing more is known.
      }
      record["init"] = from;
    }
    if (!r.history.empty() && r.history.back().validated) record["validation"] = metrics_json(r.history.back().validation);
    if (test_crops > 0) {
      if (!quiet) out << "rendering " << test_crops << " test crops (seed " << test_seed << ") ...\n" << std::flush;
      bar.begin("render test");
      const auto test = render_labelled_crops(test_crops, static_cast<std::uint64_t>(test_seed),
                                              [&](int d, int n) { bar.update(d, n); }, threads);
      bar.end();
      const Metrics tm = evaluate(r.model, test, 64, 0.0, tr.loss, tr.normalize_pose);
      record["test"] = metrics_json(tm);
      record["test_seed"] = test_seed;
      out << "test (" << test_crops << " crops, seed " << test_seed << "): " << metrics_text(tm) << "\n";
    }
    r.model.save(out_path, record.dump());
    const std::string record_path = record_path_for(out_path);
    {
      std::ofstream f(record_path);
      f << record.dump(2) << "\n";
      if (!f) throw std::runtime_error("cannot write " + record_path);
    }
    if (!r.history.empty() && r.history.back().validated)
      out << "final validation (" << r.validation_crops << " crops): " << metrics_text(r.history.back().validation) << "\n";
    out << "wrote " << out_path << " (" << r.model.parameter_count() << " parameters) and " << record_path << "; "
        << duration_text(now_s() - t_start) << " in all\n";
    return 0;
  });
}

int spin_eval_command(const std::vector<std::string>& args, std::ostream& out, std::ostream& err) {
  CLI::App app{"Renders --crops labelled crops of the spin camera (seed --seed) and prints the model's "
               "classification accuracy, mean/median vector angle and geodesic error (Table 4.3). Exit codes: 0 ok, "
               "2 bad arguments, 1 a failure.",
               "topspin spin-eval"};
  std::string model_path;
  int crops = 1000, batch = 64, threads = 2;
  std::uint64_t seed = 1001;
  double threshold = 0;
  app.add_option("--model", model_path, "the model file (spin-train --out)")->type_name("FILE.pt")->required();
  app.add_option("--crops", crops, "labelled crops to render")->check(CLI::Range(1, 10000000))->capture_default_str();
  app.add_option("--seed", seed, "seed of the rendered crops")
      ->check(CLI::Range(std::uint64_t{0}, std::uint64_t{1} << 62))
      ->capture_default_str();
  app.add_option("--batch", batch, "batch size of the inference")->check(CLI::Range(1, 65536))->capture_default_str();
  app.add_option("--threshold", threshold, "visibility threshold of the classification output")
      ->check(CLI::Range(-1.0, 1.0))
      ->capture_default_str();
  app.add_option("--threads", threads, "libtorch and rendering threads")->check(CLI::Range(1, 256))->capture_default_str();
  return guarded(app, args, out, err, [&] {
    set_torch_threads(threads);
    const LogoCnn model = LogoCnn::load(model_path);
    Progress bar(out, is_terminal(out));
    bar.begin("render");
    const auto data = render_labelled_crops(crops, seed, [&](int d, int n) { bar.update(d, n); }, threads);
    bar.end();
    const double t0 = now_s();
    const Metrics m = evaluate(model, data, batch, threshold, LossNorm::kSquared, false);
    const double dt = now_s() - t0;
    out << model_path << " on " << crops << " rendered crops (seed " << seed << "): " << metrics_text(m) << "\n"
        << "inference " << fixed(1e3 * dt / std::max(1, m.crops), 3) << " ms per crop in batches of " << batch << " on "
        << threads << " thread(s)\n";
    return 0;
  });
}

}  // namespace topspin::logo_cnn
