// Time per crop of the logo CNN's inference on this CPU (target: <= 2 ms per crop, the spin
// camera's 380 fps leaves ~2.6 ms per frame), with the baseline in the same run.
//
//   logo_cnn      the committed model graphs/models/logo_cnn.pt (its architecture; falls back to
//                 the default NetworkConfig with random weights if the file is missing)
//   resnet18      the paper's network width (ResNet-18: base width 64, 2 blocks per stage, FC
//                 512) with the same stem and input, random weights: what the dissertation's
//                 GPU network (Table 4.3) costs on this CPU
// Each runs batch 1 and batch 5 (the vision/LogoCnn node's default max_batch), torch on 1 and 2
// threads. Counter s_per_crop = iteration time / batch. The crops are synthetic 64x64 BGR
// balls (the time of a forward pass does not depend on the pixels). A summary at the end prints
// the per-crop times, the speed-up against the baseline and whether the target is met.
#include <benchmark/benchmark.h>

#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "topspin/logo_cnn/logo_cnn.h"

namespace {

using namespace topspin::logo_cnn;

constexpr double kTargetMs = 2.0;

std::string committed_model() { return std::string(TOPSPIN_SOURCE_DIR) + "/graphs/models/logo_cnn.pt"; }

const LogoCnn& model(const std::string& name) {
  static std::map<std::string, std::unique_ptr<LogoCnn>> models;
  auto& m = models[name];
  if (!m) {
    if (name == "logo_cnn") {
      m = std::filesystem::exists(committed_model()) ? std::make_unique<LogoCnn>(LogoCnn::load(committed_model()))
                                                     : std::make_unique<LogoCnn>(NetworkConfig{});
    } else {
      NetworkConfig r18;
      r18.base_width = 64;
      r18.blocks_per_stage = 2;
      r18.fc_width = 512;
      m = std::make_unique<LogoCnn>(r18);
    }
  }
  return *m;
}

std::vector<cv::Mat> crops(int n) {
  std::vector<cv::Mat> v;
  for (int i = 0; i < n; ++i) {
    cv::Mat img(64, 64, CV_8UC3, cv::Scalar(110, 60, 40));
    cv::circle(img, cv::Point(32, 32), 22, cv::Scalar(40, 140, 240), cv::FILLED);
    cv::circle(img, cv::Point(26 + 2 * i, 30), 5, cv::Scalar(20, 20, 20), cv::FILLED);
    v.push_back(img);
  }
  return v;
}

// The machine's 1-minute load average: a shared CPU slows every number here.
double load_average() {
  double l = -1;
  if (std::FILE* f = std::fopen("/proc/loadavg", "r")) {
    if (std::fscanf(f, "%lf", &l) != 1) l = -1;
    std::fclose(f);
  }
  return l;
}

std::map<std::string, double>& results() {
  static std::map<std::string, double> r;
  return r;
}

void run(benchmark::State& state, const std::string& name) {
  const int batch = static_cast<int>(state.range(0)), threads = static_cast<int>(state.range(1));
  set_torch_threads(threads);
  const LogoCnn& m = model(name);
  const auto input = crops(batch);
  for (int i = 0; i < 3; ++i) benchmark::DoNotOptimize(m.predict(input));  // oneDNN primitives, caches
  for (auto _ : state) benchmark::DoNotOptimize(m.predict(input));
  state.counters["s_per_crop"] =
      benchmark::Counter(static_cast<double>(state.iterations()) * batch, benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.counters["mmac_per_crop"] = m.config().multiply_adds() / 1e6;
  state.counters["load_average"] = load_average();
}

void BM_LogoCnn(benchmark::State& state) { run(state, "logo_cnn"); }
void BM_ResNet18Baseline(benchmark::State& state) { run(state, "resnet18"); }

BENCHMARK(BM_LogoCnn)->ArgsProduct({{1, 5}, {1, 2}})->ArgNames({"batch", "threads"})->MinTime(1.0)->UseRealTime();
BENCHMARK(BM_ResNet18Baseline)->ArgsProduct({{1, 5}, {1, 2}})->ArgNames({"batch", "threads"})->MinTime(1.0)->UseRealTime();

class SummaryReporter : public benchmark::ConsoleReporter {
 public:
  void ReportRuns(const std::vector<Run>& runs) override {
    for (const auto& r : runs) {
      const auto it = r.counters.find("s_per_crop");
      if (it != r.counters.end()) results()[r.benchmark_name()] = 1e3 * it->second.value;
    }
    ConsoleReporter::ReportRuns(runs);
  }
};

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  std::printf("logo CNN model: %s\n", std::filesystem::exists(committed_model()) ? committed_model().c_str()
                                                                                 : "(default architecture, random weights)");
  std::printf("logo CNN: %s, %.1f M multiply-adds; baseline ResNet-18 width: %.1f M\n", model("logo_cnn").config().to_json().c_str(),
              model("logo_cnn").config().multiply_adds() / 1e6, model("resnet18").config().multiply_adds() / 1e6);
  SummaryReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  std::printf("\nsummary: time per crop [ms] (target <= %.1f ms)\n", kTargetMs);
  for (int threads : {1, 2}) {
    for (int batch : {1, 5}) {
      const std::string args = "/batch:" + std::to_string(batch) + "/threads:" + std::to_string(threads) + "/min_time:1.000/real_time";
      const auto a = results().find("BM_LogoCnn" + args), b = results().find("BM_ResNet18Baseline" + args);
      if (a == results().end() || b == results().end()) continue;
      std::printf("  batch %d, %d thread(s): logo CNN %.3f ms, ResNet-18 width %.3f ms (%.1fx faster)  %s\n", batch, threads,
                  a->second, b->second, b->second / a->second, a->second <= kTargetMs ? "meets the target" : "MISSES the target");
    }
  }
  benchmark::Shutdown();
  return 0;
}
