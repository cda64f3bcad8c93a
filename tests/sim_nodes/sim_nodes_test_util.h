// Shared helpers of the sim plugin's node tests: the build's plugins (core and sim), a probe
// node that records every packet it receives with its delivery time, and running a YAML graph
// text or file through parse -> validate -> run_graph.
#pragma once

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "../framework/node_test_support.h"
#include "topspin/graph.h"
#include "topspin/messages.h"
#include "topspin/plugin_loader.h"
#include "topspin/runtime.h"

namespace topspin::sim::test {

using topspin::testing::Delivery;
using topspin::testing::from;
using topspin::testing::mean;
using topspin::testing::probe_log;
using topspin::testing::read_file;
using topspin::testing::repo_graph;
using topspin::testing::shared_file;
using topspin::testing::stddev;

// The core and sim plugins, test/Probe, and whatever a test adds (call before the first run).
inline topspin::testing::NodeTestBench& bench() {
  static auto* b = new topspin::testing::NodeTestBench({"core", "sim"}, "sim_nodes");
  return *b;
}
inline topspin::testing::TestRegistry& registry() { return bench().registry(); }
inline const PluginSet& plugins() { return bench().plugins(); }



}  // namespace topspin::sim::test
