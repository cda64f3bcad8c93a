// Conformance: files written by topspin are read by an independent MCAP implementation, the npm
// package @mcap/core (tests/conformance/read_mcap.mjs), through the summary and by streaming.
// It must report the same channels, schemas, message count and checksum of the decoded JSON as
// our own reader, for a complete file, a file truncated mid-chunk (streaming only: the indexed
// reader must refuse it), and a recording made by core/Recorder in a real graph run. Needs
// `node` and tests/conformance/node_modules (`npm ci` in tests/conformance, done by the set-up
// script); without them this test fails and says so.
#include <gtest/gtest.h>

#include <bit>
#include <cstdio>
#include <filesystem>

#include "../framework/graph_builder.h"
#include "../framework_recording/recording_test_util.h"
#include "topspin/plugin_loader.h"
#include "topspin/runtime.h"

using namespace topspin;
using namespace topspin::test;
namespace fs = std::filesystem;

namespace {

const fs::path kScriptDir = fs::path(TOPSPIN_SOURCE_DIR) / "tests" / "conformance";

std::uint64_t fnv1a(std::uint64_t h, std::string_view bytes) {
  for (unsigned char c : bytes) {
    h ^= c;
    h *= 0x100000001b3ull;
  }
  return h;
}
constexpr std::uint64_t kFnvOffset = 0xcbf29ce484222325ull;
std::string hex16(std::uint64_t v) {
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(v));
  return buf;
}

// The canonical form of read_mcap.mjs (see its header).
void canonical(const Json& v, std::string& out) {
  if (v.is_null()) {
    out += 'n';
  } else if (v.is_boolean()) {
    out += v.get<bool>() ? 't' : 'f';
  } else if (v.is_number()) {
    double d;
    if (v.is_number_unsigned()) d = static_cast<double>(v.get<std::uint64_t>());
    else if (v.is_number_integer()) d = static_cast<double>(v.get<std::int64_t>());
    else d = v.get<double>();
    out += 'd' + hex16(std::bit_cast<std::uint64_t>(d));
  } else if (v.is_string()) {
    const auto& s = v.get_ref<const std::string&>();
    out += 's' + std::to_string(s.size()) + ':' + s;
  } else if (v.is_array()) {
    out += '[';
    for (std::size_t i = 0; i < v.size(); ++i) {
      if (i) out += ',';
      canonical(v[i], out);
    }
    out += ']';
  } else {
    out += '{';
    bool first = true;
    for (auto it = v.begin(); it != v.end(); ++it) {  // std::map: keys in byte order
      if (!first) out += ',';
      first = false;
      canonical(Json(it.key()), out);
      out += ':';
      canonical(it.value(), out);
    }
    out += '}';
  }
}

// What our reader sees, in read_mcap.mjs's report format.
Json our_report(const fs::path& file) {
  McapReader r = McapReader::open(file.string());
  Json channels = Json::array();
  for (const auto& [id, c] : r.channels()) {
    Json meta = Json::object();
    for (const auto& [k, v] : c.metadata) meta[k] = v;
    channels.push_back({{"id", id}, {"topic", c.topic}, {"messageEncoding", c.message_encoding},
                        {"schemaId", c.schema_id}, {"metadata", meta}});
  }
  Json schemas = Json::array();
  for (const auto& [id, s] : r.schemas()) {
    const Json parsed = Json::parse(s.data, nullptr, false);
    schemas.push_back({{"id", id}, {"name", s.name}, {"encoding", s.encoding},
                       {"dataFnv", hex16(fnv1a(kFnvOffset, s.data))},
                       {"rootType", parsed.is_object() && parsed.contains("type") ? parsed["type"] : Json(nullptr)}});
  }
  auto ms = r.read_messages();
  std::stable_sort(ms.begin(), ms.end(), [](const McapMessage& a, const McapMessage& b) {
    if (a.log_time != b.log_time) return a.log_time < b.log_time;
    if (a.channel_id != b.channel_id) return a.channel_id < b.channel_id;
    return a.sequence < b.sequence;
  });
  std::uint64_t h = kFnvOffset;
  for (const auto& m : ms) {
    std::string line = std::to_string(m.channel_id) + "|" + std::to_string(m.sequence) + "|" +
                       std::to_string(m.log_time) + "|" + std::to_string(m.publish_time) + "|";
    canonical(Json::parse(m.data), line);
    line += '\n';
    h = fnv1a(h, line);
  }
  return {{"status", std::string(to_string(r.status()))}, {"channels", channels}, {"schemas", schemas},
          {"messageCount", ms.size()}, {"checksum", hex16(h)}};
}

// Runs read_mcap.mjs on the file; fails the test (and returns null) when it cannot.
Json node_report(const fs::path& file) {
  if (std::string(TOPSPIN_NODE_EXECUTABLE).empty()) {
    ADD_FAILURE() << "node (Node.js) was not found when configuring; install nodejs and re-run cmake";
    return nullptr;
  }
  if (!fs::exists(kScriptDir / "node_modules" / "@mcap" / "core" / "package.json")) {
    ADD_FAILURE() << "tests/conformance/node_modules is missing: run `npm ci` in " << kScriptDir.string()
                  << " (scripts/setup.sh does it)";
    return nullptr;
  }
  const std::string cmd = "cd '" + kScriptDir.string() + "' && '" + TOPSPIN_NODE_EXECUTABLE +
                          "' read_mcap.mjs '" + file.string() + "' 2>&1";
  std::string out;
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) {
    ADD_FAILURE() << "cannot run: " << cmd;
    return nullptr;
  }
  char buf[4096];
  for (std::size_t n; (n = fread(buf, 1, sizeof buf, p)) > 0;) out.append(buf, n);
  const int rc = pclose(p);
  const Json j = Json::parse(out, nullptr, false);
  if (rc != 0 || j.is_discarded()) {
    ADD_FAILURE() << "read_mcap.mjs failed (" << rc << "):\n" << out;
    return nullptr;
  }
  return j;
}

void expect_agree(const Json& ours, const Json& theirs, const std::string& which) {
  SCOPED_TRACE(which);
  ASSERT_TRUE(theirs.value("ok", false)) << theirs.dump(1);
  EXPECT_EQ(theirs["channels"], ours["channels"]);
  EXPECT_EQ(theirs["schemas"], ours["schemas"]);
  EXPECT_EQ(theirs["messageCount"], ours["messageCount"]);
  EXPECT_EQ(theirs["checksum"], ours["checksum"]);
  EXPECT_EQ(theirs["schemaViolations"], 0) << theirs["firstViolation"];
  for (const auto& s : theirs["schemas"]) EXPECT_EQ(s["rootType"], "object") << s["name"];
}

fs::path write_recording(const fs::path& dir) {
  const fs::path file = dir / "complete.mcap";
  McapWriterOptions o;
  o.background_flush = false;
  o.chunk_size = 4096;
  o.compression = McapCompression::kNone;  // @mcap/core has no zstd or lz4 decoder built in
  McapWriter w(file.string(), o);
  w.write_metadata("topspin.manifest", {{"manifest_json", "{\"seed\":3}"}, {"seed", "3"}});
  const auto all = w.add_packet_channel("src.all", message_type<AllFields>());
  const auto sc = w.add_packet_channel("ticker.out", message_type<Scalar>());
  const auto ev = w.add_packet_channel("ref.events", message_type<Event>());
  const auto bu = w.add_packet_channel("sync.out", message_type<Bundle>(), "topspin.Bundle[topspin.Scalar]");
  std::mt19937_64 rng(2024);
  for (int i = 0; i < 40; ++i) {
    const Time t{2'000'000ll * i};
    const auto ns = static_cast<std::uint64_t>(t.ns);
    w.write_packet(all, make_packet(t, random_all_fields(rng, i)), ns + 100, ns);
    w.write_packet(sc, make_packet(t, Scalar{random_finite_double(rng), "tick"}), ns, ns);
    if (i % 7 == 0) w.write_packet(ev, make_packet(t, Event{"bounce", "\xc3\xa9t\xc3\xa9 \"x\""}), ns, ns);
    if (i % 4 == 0) {
      Bundle b;
      b.sources = {"cam1", "cam2"};
      b.items = {make_packet(t, Scalar{0.5, "l"}), make_packet(t, Scalar{-1e-300, "r"})};
      w.write_packet(bu, make_packet(t, std::move(b)), ns, ns);
    }
    if (i == 20) w.write_attachment({static_cast<std::uint64_t>(t.ns), 0, "graph.yaml", "text/yaml", "nodes: {}\n"});
  }
  w.close();
  return file;
}

TEST(McapConformance, CompleteFileReadsTheSameThroughSummaryAndStream) {
  const fs::path dir = scratch_dir("complete");
  const fs::path file = write_recording(dir);
  const Json ours = our_report(file);
  ASSERT_EQ(ours["status"], "complete");
  ASSERT_GT(ours["messageCount"].get<int>(), 80);
  const Json theirs = node_report(file);
  ASSERT_FALSE(theirs.is_null());
  expect_agree(ours, theirs["indexed"], "@mcap/core McapIndexedReader");
  expect_agree(ours, theirs["stream"], "@mcap/core McapStreamReader");
  EXPECT_EQ(theirs["indexed"]["profile"], "x-topspin");
  EXPECT_EQ(theirs["indexed"]["statisticsMessageCount"], ours["messageCount"]);
  EXPECT_EQ(theirs["indexed"]["metadataNames"], Json::array({"topspin.manifest"}));
  EXPECT_EQ(theirs["stream"]["complete"], true);
  EXPECT_TRUE(theirs["stream"]["error"].is_null()) << theirs["stream"]["error"];
}

TEST(McapConformance, TruncatedFileStreamsUpToTheLastCompleteChunk) {
  const fs::path dir = scratch_dir("truncated");
  const fs::path full = write_recording(dir);
  McapReader complete = McapReader::open(full.string());
  ASSERT_GE(complete.chunks().size(), 4u);
  const McapChunkInfo& c = complete.chunks()[3];
  const fs::path file = dir / "truncated.mcap";
  write_file(file, read_file(full).substr(0, c.offset + c.length / 2));  // cut inside chunk 4
  const Json ours = our_report(file);
  ASSERT_EQ(ours["status"], "truncated");
  std::uint64_t expected = 0;
  for (int i = 0; i < 3; ++i) expected += complete.chunks()[i].message_count;
  ASSERT_EQ(ours["messageCount"], expected);
  const Json theirs = node_report(file);
  ASSERT_FALSE(theirs.is_null());
  EXPECT_FALSE(theirs["indexed"]["ok"].get<bool>()) << "an indexed reader must refuse a file without footer";
  expect_agree(ours, theirs["stream"], "@mcap/core McapStreamReader");
  EXPECT_EQ(theirs["stream"]["complete"], false);
}

// A recording made by core/Recorder, uncompressed and with lz4 chunks (@mcap/core decompresses
// them through lz4_frame.mjs, our small decoder written from the LZ4 frame format; Node.js 20 has
// no zstd, so zstd chunks are checked in framework_mcap_test against libzstd's streaming output).
void check_graph_recording(const std::string& compression) {
  SCOPED_TRACE(compression);
  const fs::path dir = scratch_dir("graph_" + compression);
  const fs::path file = dir / "run.mcap";
  PluginSet plugins;
  plugins.load_file(std::string(TOPSPIN_TEST_PLUGIN_DIR) + "/libtopspin-core.so");
  topspin::testing::GraphBuilder g(plugins);
  g.node("tick", "core/Ticker", {{"period", 0.01}, {"count", std::int64_t{50}}})
      .node("slow", "core/Ticker", {{"period", 0.03}, {"count", std::int64_t{10}}, {"label", std::string("slow")}})
      .node("rec", "core/Recorder",
            {{"file", file.string()}, {"chunk_size", std::int64_t{600}}, {"compression", compression}})
      .edge("tick.out", "rec.in")
      .edge("slow.out", "rec.in")
      .seed(11);
  const RunResult res = run_graph(g.build());
  ASSERT_TRUE(res.ok) << res.error;
  const Json ours = our_report(file);
  ASSERT_EQ(ours["status"], "complete");
  EXPECT_EQ(ours["messageCount"], 60);
  McapReader r = McapReader::open(file.string());
  ASSERT_GT(r.chunks().size(), 3u);
  EXPECT_EQ(r.chunks()[0].compression, compression == "none" ? "" : compression);
  const Json theirs = node_report(file);
  ASSERT_FALSE(theirs.is_null());
  expect_agree(ours, theirs["indexed"], "@mcap/core McapIndexedReader");
  expect_agree(ours, theirs["stream"], "@mcap/core McapStreamReader");
  EXPECT_EQ(theirs["indexed"]["metadataNames"], Json::array({"topspin.manifest"}));
}

TEST(McapConformance, RecordingOfARealGraphRun) { check_graph_recording("none"); }

TEST(McapConformance, Lz4RecordingOfARealGraphRun) { check_graph_recording("lz4"); }

}  // namespace
