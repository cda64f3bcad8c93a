// Benchmark: loading a 200-node graph (a 200-node graph must validate in well under 100 ms). The graph is a ticker, 99 generic relays ($T, so unification does real work), 99
// Scalar filters with a parameter each, and a recorder fed by every filter (fan-in), written as
// one YAML text. Parse (YAML, composition) and validation are timed apart and together.
#include <benchmark/benchmark.h>

#include <string>

#include "fake_types.h"

namespace topspin::graph_test {
namespace {

std::string graph_text(int relays, int filters) {
  std::string y =
      "settings: {clock: virtual, seed: 1, duration: 5.0}\nnodes:\n  tick: {type: test/Ticker, params: {period: "
      "0.001}}\n";
  for (int i = 0; i < relays; ++i) y += "  r" + std::to_string(i) + ": {type: test/Relay}\n";
  for (int i = 0; i < filters; ++i)
    y += "  f" + std::to_string(i) + ": {type: test/Filter, params: {gain: " + std::to_string(0.01 * i) + "}}\n";
  y += "  rec: {type: test/Recorder, params: {file: /tmp/x.mcap}}\nedges:\n";
  std::string prev = "tick.out";
  for (int i = 0; i < relays; ++i) {
    y += "  - {from: " + prev + ", to: r" + std::to_string(i) + ".in}\n";
    prev = "r" + std::to_string(i) + ".out";
  }
  for (int i = 0; i < filters; ++i) {
    y += "  - {from: " + prev + ", to: f" + std::to_string(i) + ".in, queue: 8}\n";
    prev = "f" + std::to_string(i) + ".out";
    y += "  - {from: " + prev + ", to: rec.in}\n";
  }
  return y;
}

const FakeTypes& types() {
  static const FakeTypes t;
  return t;
}

void BM_Parse200(benchmark::State& state) {
  const std::string text = graph_text(99, 99);
  for (auto _ : state) benchmark::DoNotOptimize(parse_graph_text(text, "/bench/graph.yaml"));
}
BENCHMARK(BM_Parse200)->Unit(benchmark::kMillisecond);

void BM_Validate200(benchmark::State& state) {
  const ParsedGraph parsed = parse_graph_text(graph_text(99, 99), "/bench/graph.yaml");
  std::size_t nodes = 0;
  for (auto _ : state) {
    const ResolvedGraph g = validate_graph(parsed, types());
    nodes = g.nodes.size();
    benchmark::DoNotOptimize(g);
  }
  state.counters["nodes"] = static_cast<double>(nodes);
}
BENCHMARK(BM_Validate200)->Unit(benchmark::kMillisecond);

void BM_ParseAndValidate(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const std::string text = graph_text(n / 2 - 1, n / 2 - 1);
  std::size_t nodes = 0;
  for (auto _ : state) {
    const ResolvedGraph g = validate_graph(parse_graph_text(text, "/bench/graph.yaml"), types());
    nodes = g.nodes.size();
  }
  state.counters["nodes"] = static_cast<double>(nodes);
  state.SetLabel("target for 200 nodes: well under 100 ms");
}
BENCHMARK(BM_ParseAndValidate)->Arg(50)->Arg(200)->Arg(800)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace topspin::graph_test

BENCHMARK_MAIN();
