// `topspin mcap info` and `topspin mcap cat`: their output for a zstd recording, topic selection,
// and the exit codes for files that are not MCAP, corrupt files and unknown topics.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <sstream>

#include "recording_test_util.h"

using namespace topspin;
using namespace topspin::test;
namespace fs = std::filesystem;

namespace {

struct Result {
  int code = -1;
  std::string out, err;
};

Result topspin_cli(const std::string& args) {
  static int call = 0;
  const fs::path dir = scratch_dir("cli" + std::to_string(call++));
  const std::string cmd = std::string(TOPSPIN_BINARY_DIR) + "/bin/topspin " + args + " >" + (dir / "out").string() +
                          " 2>" + (dir / "err").string();
  const int status = std::system(cmd.c_str());
  Result r;
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = read_file(dir / "out");
  r.err = read_file(dir / "err");
  return r;
}

// 30 ticks and 4 events, zstd, in two or more chunks.
fs::path write_recording(const fs::path& file) {
  McapWriterOptions o;
  o.background_flush = false;
  o.chunk_size = 1024;
  McapWriter w(file.string(), o);
  w.write_metadata("topspin.manifest", {{"seed", "1"}});
  const auto tick = w.add_packet_channel("tick.out", message_type<Scalar>());
  const auto ref = w.add_packet_channel("ref.events", message_type<Event>());
  const std::uint64_t start = 1'766'620'800'000'000'000ull;  // a midnight UTC, in ns since the epoch
  for (int i = 0; i < 30; ++i) {
    const Time t = Time::from_seconds(0.01 * i);
    w.write_packet(tick, make_packet(t, Scalar{0.5 * i, "tick"}), start + t.ns + 1000, start + t.ns);
    if (i % 8 == 0) w.write_packet(ref, make_packet(t, Event{"bounce", "n" + std::to_string(i)}), start + t.ns + 2000,
                                   start + t.ns);
  }
  w.close();
  return file;
}

TEST(McapCli, InfoSummarisesTheFile) {
  const fs::path file = write_recording(scratch_dir("info") / "r.mcap");
  McapReader reader = McapReader::open(file.string());
  const Result r = topspin_cli("mcap info " + file.string());
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("status:      complete: 34 messages in " + std::to_string(reader.chunks().size()) + " chunks"),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("profile:     x-topspin"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("library:     topspin "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("messages:    34"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("2025-12-25T00:00:00.000001000Z .. 2025-12-25T00:00:00.290001000Z, 0.290 s"),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("chunks:      " + std::to_string(reader.chunks().size()) + " (zstd " +
                       std::to_string(reader.chunks().size()) + ")"),
            std::string::npos)
      << r.out;
  std::uint64_t stored = 0, raw = 0;
  for (const auto& c : reader.chunks()) stored += c.compressed_size, raw += c.uncompressed_size;
  EXPECT_NE(r.out.find("chunk bytes: " + std::to_string(stored) + " stored, " + std::to_string(raw) + " uncompressed"),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("      1  tick.out    topspin.Scalar  json      30"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("      2  ref.events  topspin.Event   json      4"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("metadata:    1 (topspin.manifest)"), std::string::npos) << r.out;
}

TEST(McapCli, CatPrintsJsonLinesOfTheChosenTopics) {
  const fs::path file = write_recording(scratch_dir("cat") / "r.mcap");
  const Result all = topspin_cli("mcap cat " + file.string());
  ASSERT_EQ(all.code, 0) << all.err;
  std::vector<Json> lines;
  std::istringstream in(all.out);
  for (std::string line; std::getline(in, line);) lines.push_back(Json::parse(line));
  ASSERT_EQ(lines.size(), 34u);
  // File order: tick 0, event 0, tick 1, ...
  EXPECT_EQ(lines[0]["topic"], "tick.out");
  EXPECT_EQ(lines[1]["topic"], "ref.events");
  EXPECT_EQ(lines[1]["data"]["name"], "bounce");
  const Json& t3 = lines[4];  // tick 3
  EXPECT_EQ(t3["topic"], "tick.out");
  EXPECT_EQ(t3["sequence"], 3);
  EXPECT_EQ(t3["log_time"], 1'766'620'800'030'001'000ull);
  EXPECT_EQ(t3["publish_time"], 1'766'620'800'030'000'000ull);
  EXPECT_EQ(t3["data"]["value"], 1.5);
  EXPECT_EQ(t3["data"]["stamp"], 30'000'000);
  const Result events = topspin_cli("mcap cat " + file.string() + " --topic ref.events");
  ASSERT_EQ(events.code, 0) << events.err;
  EXPECT_EQ(std::count(events.out.begin(), events.out.end(), '\n'), 4);
  const Result both = topspin_cli("mcap cat " + file.string() + " --topic ref.events --topic tick.out");
  EXPECT_EQ(both.out, all.out);
  const Result unknown = topspin_cli("mcap cat " + file.string() + " --topic nope");
  EXPECT_EQ(unknown.code, 2);
  EXPECT_NE(unknown.err.find("topic 'nope' is not in"), std::string::npos) << unknown.err;
  EXPECT_NE(unknown.err.find("ref.events, tick.out"), std::string::npos) << unknown.err;
}

TEST(McapCli, BadFilesAndArgumentsGiveClearErrors) {
  const fs::path dir = scratch_dir("bad");
  write_file(dir / "junk.mcap", "not an mcap file");
  Result r = topspin_cli("mcap info " + (dir / "junk.mcap").string());
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("is not an MCAP file"), std::string::npos) << r.err;
  r = topspin_cli("mcap info " + (dir / "missing.mcap").string());
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("cannot open"), std::string::npos) << r.err;
  r = topspin_cli("mcap frobnicate x");
  EXPECT_EQ(r.code, 2);
  // A damaged chunk: info and cat report it, name the file and chunk, and exit 1.
  const fs::path file = write_recording(dir / "r.mcap");
  McapReader good = McapReader::open(file.string());
  std::string bytes = read_file(file);
  const McapChunkInfo c = good.chunks()[1];
  bytes[c.offset + c.length - 5] ^= 0x10;
  write_file(file, bytes);
  r = topspin_cli("mcap info " + file.string());
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.out.find("'" + file.string() + "': Chunk at byte " + std::to_string(c.offset)), std::string::npos)
      << r.out;
  r = topspin_cli("mcap cat " + file.string());
  EXPECT_EQ(r.code, 1);
  EXPECT_EQ(static_cast<std::uint64_t>(std::count(r.out.begin(), r.out.end(), '\n')),
            good.message_count() - c.message_count);
  EXPECT_NE(r.err.find("warning: '" + file.string() + "' is corrupt"), std::string::npos) << r.err;
}

}  // namespace
