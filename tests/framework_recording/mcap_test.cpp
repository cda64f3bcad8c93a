// McapWriter and McapReader: CRC-32, the file layout we write, round trips of every field type
// (bit-exact doubles, Bundles, SharedBytes), summary and statistics, chunking and flushing,
// truncation at every byte, corruption, hand-built files from other writers, and bad input.
#include <gtest/gtest.h>

#include <chrono>
#include <thread>

#include "recording_test_util.h"

using namespace topspin;
using namespace topspin::test;
namespace fs = std::filesystem;

namespace {


std::uint64_t rd64(const std::string& b, std::size_t at) {
  std::uint64_t v = 0;
  for (int i = 0; i < 8; ++i) v |= std::uint64_t(static_cast<unsigned char>(b[at + i])) << (8 * i);
  return v;
}
std::uint32_t rd32(const std::string& b, std::size_t at) {
  std::uint32_t v = 0;
  for (int i = 0; i < 4; ++i) v |= std::uint32_t(static_cast<unsigned char>(b[at + i])) << (8 * i);
  return v;
}

// Bitwise reference CRC-32 (one bit at a time), to check the table-driven one.
std::uint32_t crc32_bitwise(const std::string& s) {
  std::uint32_t c = 0xFFFFFFFFu;
  for (unsigned char b : s) {
    c ^= b;
    for (int k = 0; k < 8; ++k) c = (c & 1) ? (c >> 1) ^ 0xEDB88320u : c >> 1;
  }
  return ~c;
}

McapWriterOptions quiet_options() {
  McapWriterOptions o;
  o.background_flush = false;
  o.flush_interval_s = 3600;
  return o;
}

// A recording with AllFields, Scalar and Bundle channels; returns the packets in write order.
struct Written {
  std::vector<std::pair<std::string, Packet>> packets;  // topic, packet
  std::uint64_t chunks = 0;
};
// log_time = stamp + 5 ns (AllFields), + 0 (Scalar), + 9 (Bundle); publish_time = stamp.
Written write_sample(const fs::path& file, int n, std::uint64_t chunk_size = 2048, bool attachment = true,
                     McapCompression compression = McapCompression::kNone) {
  McapWriterOptions o = quiet_options();
  o.chunk_size = chunk_size;
  o.compression = compression;
  McapWriter w(file.string(), o);
  w.write_metadata("topspin.manifest", {{"manifest_json", "{\"seed\":7}"}, {"seed", "7"}});
  const auto all = w.add_packet_channel("src.all", message_type<AllFields>());
  const auto sc = w.add_packet_channel("ticker.out", message_type<Scalar>());
  const auto bu = w.add_packet_channel("sync.out", message_type<Bundle>(), "topspin.Bundle[topspin.Scalar]");
  std::mt19937_64 rng(42);
  Written out;
  for (int i = 0; i < n; ++i) {
    const Time t{1'000'000ll * i + 17};
    Packet a = make_packet(t, random_all_fields(rng, i));
    const auto ns = static_cast<std::uint64_t>(t.ns);
    w.write_packet(all, a, ns + 5, ns);
    out.packets.emplace_back("src.all", a);
    Packet s = make_packet(t, Scalar{random_finite_double(rng), "tick " + std::to_string(i)});
    w.write_packet(sc, s, ns, ns);
    out.packets.emplace_back("ticker.out", s);
    if (i % 3 == 0) {
      Bundle b;
      b.sources = {"cam1", "cam2"};
      b.items = {make_packet(t, Scalar{1.5 * i, "a"}), make_packet(t + Duration{3}, Scalar{-0.0, "b"})};
      Packet bp = make_packet(t, std::move(b));
      w.write_packet(bu, bp, ns + 9, ns);
      out.packets.emplace_back("sync.out", bp);
    }
    if (attachment && i == n / 2) w.write_attachment({123, 456, "graph.yaml", "text/yaml", "nodes: {}\n"});
  }
  w.close();
  out.chunks = w.stats().chunks;
  return out;
}

TEST(Crc32, KnownValuesAndIncremental) {
  EXPECT_EQ(mcap::crc32(std::string_view("")), 0u);
  EXPECT_EQ(mcap::crc32(std::string_view("123456789")), 0xCBF43926u);  // the CRC-32 check value
  EXPECT_EQ(mcap::crc32(std::string_view("The quick brown fox jumps over the lazy dog")), 0x414FA339u);
  std::mt19937_64 rng(1);
  for (int len : {1, 7, 8, 9, 63, 64, 65, 1000, 4099}) {
    std::string s(len, '\0');
    for (auto& c : s) c = static_cast<char>(rng());
    EXPECT_EQ(mcap::crc32(s), crc32_bitwise(s)) << len;
    for (int cut : {0, 1, len / 3, len - 1}) {
      const std::uint32_t a = mcap::crc32(std::string_view(s).substr(0, cut));
      EXPECT_EQ(mcap::crc32_update(a, s.data() + cut, s.size() - cut), crc32_bitwise(s)) << len << " " << cut;
    }
  }
}

TEST(McapWriter, FileLayoutFollowsTheSpec) {
  const fs::path dir = scratch_dir("layout");
  const fs::path file = dir / "a.mcap";
  const Written w = write_sample(file, 30);
  const std::string b = read_file(file);
  ASSERT_GT(b.size(), 100u);
  EXPECT_EQ(b.substr(0, 8), magic());
  EXPECT_EQ(b.substr(b.size() - 8), magic());
  EXPECT_EQ(static_cast<unsigned char>(b[8]), 0x01);  // Header first
  const std::size_t footer = b.size() - 8 - 29;
  ASSERT_EQ(static_cast<unsigned char>(b[footer]), 0x02);
  EXPECT_EQ(rd64(b, footer + 1), 20u);
  const std::uint64_t summary_start = rd64(b, footer + 9);
  const std::uint64_t summary_offset_start = rd64(b, footer + 17);
  const std::uint32_t summary_crc = rd32(b, footer + 25);
  ASSERT_LT(summary_start, summary_offset_start);
  ASSERT_LT(summary_offset_start, footer);
  // Footer CRC: summary start .. end of the footer's summary_offset_start field.
  EXPECT_EQ(summary_crc, mcap::crc32(std::string_view(b).substr(summary_start, footer + 25 - summary_start)));
  // Data End right before the summary; its CRC covers every byte before it.
  const std::size_t data_end = summary_start - 13;
  ASSERT_EQ(static_cast<unsigned char>(b[data_end]), 0x0F);
  EXPECT_EQ(rd32(b, data_end + 9), mcap::crc32(std::string_view(b).substr(0, data_end)));
  // Summary records grouped by opcode: Schema, Channel, Statistics, ChunkIndex, AttachmentIndex,
  // MetadataIndex, then one Summary Offset per group pointing at it.
  std::vector<std::uint8_t> ops;
  std::map<std::uint8_t, std::pair<std::uint64_t, std::uint64_t>> groups;
  for (std::uint64_t at = summary_start; at < summary_offset_start;) {
    const std::uint8_t op = static_cast<unsigned char>(b[at]);
    const std::uint64_t len = rd64(b, at + 1);
    if (ops.empty() || ops.back() != op) {
      ops.push_back(op);
      groups[op] = {at, 0};
    }
    groups[op].second += 9 + len;
    at += 9 + len;
  }
  EXPECT_EQ(ops, (std::vector<std::uint8_t>{0x03, 0x04, 0x0B, 0x08, 0x0A, 0x0D}));
  std::size_t offsets = 0;
  for (std::uint64_t at = summary_offset_start; at < footer; ++offsets) {
    ASSERT_EQ(static_cast<unsigned char>(b[at]), 0x0E);
    const std::uint8_t group = static_cast<unsigned char>(b[at + 9]);
    EXPECT_EQ(rd64(b, at + 10), groups.at(group).first) << int(group);
    EXPECT_EQ(rd64(b, at + 18), groups.at(group).second) << int(group);
    at += 9 + rd64(b, at + 1);
  }
  EXPECT_EQ(offsets, groups.size());
  // The manifest Metadata record comes right after the Header.
  const std::uint64_t header_len = rd64(b, 9);
  EXPECT_EQ(static_cast<unsigned char>(b[8 + 9 + header_len]), 0x0C);
  EXPECT_GT(w.chunks, 3u);
}

TEST(McapRoundTrip, EveryFieldTypeBitExactThroughSummaryAndScan) {
  const fs::path dir = scratch_dir("roundtrip");
  for (McapCompression compression : {McapCompression::kNone, McapCompression::kZstd, McapCompression::kLz4})
  for (bool use_summary : {true, false}) {
    SCOPED_TRACE(std::string(to_string(compression)) + (use_summary ? " summary" : " scan"));
    const fs::path file = dir / (std::string(to_string(compression)) + ".mcap");
    const Written w = write_sample(file, 60, 2048, true, compression);
    McapReaderOptions ro;
    ro.use_summary = use_summary;
    McapReader r = McapReader::open(file.string(), ro);
    ASSERT_EQ(r.status(), McapReadStatus::kComplete) << r.status_text();
    EXPECT_TRUE(r.problems().empty());
    EXPECT_EQ(r.used_summary(), use_summary);
    EXPECT_EQ(r.profile(), "x-topspin");
    EXPECT_EQ(r.library().rfind("topspin ", 0), 0u) << r.library();
    const auto messages = r.read_messages();
    ASSERT_EQ(messages.size(), w.packets.size());
    EXPECT_EQ(r.message_count(), w.packets.size());
    std::map<std::string, std::uint32_t> seq;
    for (std::size_t i = 0; i < messages.size(); ++i) {
      const McapMessage& m = messages[i];
      const auto& [topic, sent] = w.packets[i];
      const McapChannel& ch = r.channels().at(m.channel_id);
      ASSERT_EQ(ch.topic, topic);
      EXPECT_EQ(m.sequence, seq[topic]++);
      EXPECT_EQ(m.publish_time, static_cast<std::uint64_t>(sent.stamp.ns));
      EXPECT_EQ(m.data, encode_recorded_json(sent));
      EXPECT_EQ(Json::parse(m.data)["stamp"], sent.stamp.ns);  // the stamp is in the payload
      const Packet back = r.decode(m);
      EXPECT_EQ(back.stamp, sent.stamp);
      ASSERT_EQ(back.type, sent.type);
      if (sent.holds<AllFields>()) {
        expect_same(sent.get<AllFields>(), back.get<AllFields>(), "message " + std::to_string(i));
        EXPECT_EQ(m.log_time, m.publish_time + 5);
      } else if (sent.holds<Scalar>()) {
        EXPECT_EQ(m.log_time, m.publish_time);
        EXPECT_TRUE(same_bits(sent.get<Scalar>().value, back.get<Scalar>().value));
        EXPECT_EQ(sent.get<Scalar>().label, back.get<Scalar>().label);
      } else {
        EXPECT_EQ(m.log_time, m.publish_time + 9);
        const Bundle& a = sent.get<Bundle>();
        const Bundle& b = back.get<Bundle>();
        EXPECT_EQ(a.sources, b.sources);
        ASSERT_EQ(a.items.size(), b.items.size());
        for (std::size_t k = 0; k < a.items.size(); ++k) {
          EXPECT_EQ(a.items[k].stamp, b.items[k].stamp);
          EXPECT_EQ(b.items[k].type, &message_type<Scalar>());
          EXPECT_TRUE(same_bits(a.items[k].get<Scalar>().value, b.items[k].get<Scalar>().value));
        }
      }
    }
    // Schemas: the types' JSON Schemas; channels: json + topspin.type.
    const McapChannel* all = r.find_channel("src.all");
    ASSERT_NE(all, nullptr);
    const McapSchema* s = r.schema_of(*all);
    ASSERT_NE(s, nullptr);
    EXPECT_EQ(s->name, "test.AllFields");
    EXPECT_EQ(s->encoding, "jsonschema");
    EXPECT_EQ(Json::parse(s->data), recorded_schema(message_type<AllFields>()));
    EXPECT_EQ(Json::parse(s->data)["properties"]["stamp"]["type"], "integer");
    EXPECT_EQ(Json::parse(s->data)["type"], "object");  // Foxglove requires an object schema
    EXPECT_EQ(Json::parse(s->data)["properties"]["blob"]["contentEncoding"], "base64");
    EXPECT_EQ(all->message_encoding, "json");
    const McapChannel* bundle = r.find_channel("sync.out");
    ASSERT_NE(bundle, nullptr);
    EXPECT_EQ(r.port_type_of(*bundle), "topspin.Bundle[topspin.Scalar]");
    EXPECT_EQ(r.schema_of(*bundle)->name, "topspin.Bundle");
    EXPECT_EQ(r.port_type_of(*r.find_channel("ticker.out")), "topspin.Scalar");
    // Metadata and attachment.
    const McapMetadata* manifest = r.find_metadata("topspin.manifest");
    ASSERT_NE(manifest, nullptr);
    EXPECT_EQ(manifest->entries.at("seed"), "7");
    ASSERT_EQ(r.attachments().size(), 1u);
    EXPECT_EQ(r.attachments()[0].name, "graph.yaml");
    EXPECT_EQ(r.attachments()[0].data, "nodes: {}\n");
    EXPECT_EQ(r.attachments()[0].log_time, 123u);
    EXPECT_EQ(r.attachments()[0].create_time, 456u);
  }
}

TEST(McapRoundTrip, StatisticsAndChunkIndexesMatchTheData) {
  const fs::path dir = scratch_dir("stats");
  const fs::path file = dir / "a.mcap";
  const Written w = write_sample(file, 45, 1500);
  McapReader r = McapReader::open(file.string());
  ASSERT_EQ(r.status(), McapReadStatus::kComplete) << r.status_text();
  ASSERT_TRUE(r.statistics());
  const McapStatistics& s = *r.statistics();
  EXPECT_EQ(s.message_count, w.packets.size());
  EXPECT_EQ(s.schema_count, 3);
  EXPECT_EQ(s.channel_count, 3u);
  EXPECT_EQ(s.attachment_count, 1u);
  EXPECT_EQ(s.metadata_count, 1u);
  EXPECT_EQ(s.chunk_count, w.chunks);
  EXPECT_EQ(r.chunks().size(), w.chunks);
  EXPECT_EQ(s.message_start_time, 17u);
  EXPECT_EQ(s.message_end_time, 44'000'000u + 17u + 5u);  // the last AllFields, received 5 ns late
  std::map<std::string, std::uint64_t> per_topic;
  for (const auto& [topic, p] : w.packets) ++per_topic[topic];
  for (const auto& [id, n] : s.channel_message_counts) EXPECT_EQ(n, per_topic.at(r.channels().at(id).topic));
  std::uint64_t in_chunks = 0;
  std::uint64_t prev_end = 0;
  for (const auto& c : r.chunks()) {
    in_chunks += c.message_count;
    EXPECT_EQ(c.compression, "");
    EXPECT_GE(c.offset, prev_end);
    prev_end = c.offset + c.length;
    EXPECT_LE(c.message_start_time, c.message_end_time);
  }
  EXPECT_EQ(in_chunks, w.packets.size());
  // The same statistics come out of a scan (computed from the records).
  McapReaderOptions ro;
  ro.use_summary = false;
  McapReader scanned = McapReader::open(file.string(), ro);
  ASSERT_TRUE(scanned.statistics());
  EXPECT_EQ(scanned.statistics()->message_count, s.message_count);
  EXPECT_EQ(scanned.statistics()->channel_message_counts, s.channel_message_counts);
  EXPECT_EQ(scanned.statistics()->message_start_time, s.message_start_time);
  EXPECT_EQ(scanned.statistics()->message_end_time, s.message_end_time);
  EXPECT_EQ(scanned.statistics()->chunk_count, s.chunk_count);
}

TEST(McapWriter, ChunksCloseAtTheirSizeLimit) {
  const fs::path file = scratch_dir("size") / "a.mcap";
  McapWriterOptions o = quiet_options();
  o.chunk_size = 1000;
  McapWriter w(file.string(), o);
  const auto ch = w.add_packet_channel("t.out", message_type<Scalar>());
  for (int i = 0; i < 200; ++i) w.write_packet(ch, make_packet(Time{i}, Scalar{double(i), "x"}), i, i);
  w.close();
  McapReader r = McapReader::open(file.string());
  ASSERT_EQ(r.status(), McapReadStatus::kComplete);
  ASSERT_GT(r.chunks().size(), 5u);
  for (std::size_t i = 0; i + 1 < r.chunks().size(); ++i) {
    EXPECT_GE(r.chunks()[i].uncompressed_size, 1000u);
    EXPECT_LT(r.chunks()[i].uncompressed_size, 1000u + 100u);  // one message record is < 100 bytes
  }
  EXPECT_EQ(r.message_count(), 200u);
}

TEST(McapWriter, ZeroFlushIntervalWritesEveryMessageAtOnce) {
  const fs::path file = scratch_dir("zero") / "a.mcap";
  McapWriterOptions o;
  o.flush_interval_s = 0;
  McapWriter w(file.string(), o);
  const auto ch = w.add_packet_channel("t.out", message_type<Scalar>());
  for (int i = 0; i < 5; ++i) {
    w.write_packet(ch, make_packet(Time{i}, Scalar{double(i), ""}), i, i);
    EXPECT_EQ(w.stats().messages_durable, static_cast<std::uint64_t>(i + 1));
    McapReader live = McapReader::open(file.string());  // the file is still open
    EXPECT_EQ(live.status(), McapReadStatus::kTruncated);
    EXPECT_EQ(live.message_count(), static_cast<std::uint64_t>(i + 1));
  }
  w.close();
  EXPECT_EQ(w.stats().chunks, 5u);
}

TEST(McapWriter, OpenChunkStaysInMemoryUntilFlushed) {
  const fs::path file = scratch_dir("manual") / "a.mcap";
  McapWriter w(file.string(), quiet_options());
  const auto ch = w.add_packet_channel("t.out", message_type<Scalar>());
  w.write_packet(ch, make_packet(Time{1}, Scalar{1, ""}), 1, 1);
  EXPECT_EQ(McapReader::open(file.string()).message_count(), 0u);
  EXPECT_EQ(w.stats().messages_durable, 0u);
  w.flush();
  EXPECT_EQ(McapReader::open(file.string()).message_count(), 1u);
  EXPECT_EQ(w.stats().messages_durable, 1u);
  w.close();
  w.close();  // idempotent
  EXPECT_EQ(McapReader::open(file.string()).status(), McapReadStatus::kComplete);
}

TEST(McapWriter, BackgroundFlusherWritesAnIdleChunkAfterTheInterval) {
  const fs::path file = scratch_dir("flusher") / "a.mcap";
  McapWriterOptions o;
  o.flush_interval_s = 0.05;
  McapWriter w(file.string(), o);
  const auto ch = w.add_packet_channel("t.out", message_type<Scalar>());
  const auto t0 = std::chrono::steady_clock::now();
  w.write_packet(ch, make_packet(Time{1}, Scalar{1, ""}), 1, 1);
  // No further call on the writer: only the background thread can write the chunk.
  std::uint64_t seen = 0;
  while (seen == 0 && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(10)) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
    seen = McapReader::open(file.string()).message_count();
  }
  const double waited = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_EQ(seen, 1u);
  EXPECT_GE(waited, 0.05);  // never before the interval has passed
  w.close();
}

TEST(McapWriter, ProfileAndLibraryAreConfigurable) {
  const fs::path file = scratch_dir("profile") / "a.mcap";
  McapWriterOptions o = quiet_options();
  o.profile = "";
  o.library = "my tool 2.0";
  McapWriter w(file.string(), o);
  w.close();
  McapReader r = McapReader::open(file.string());
  EXPECT_EQ(r.status(), McapReadStatus::kComplete) << r.status_text();
  EXPECT_EQ(r.profile(), "");
  EXPECT_EQ(r.library(), "my tool 2.0");
  EXPECT_EQ(r.message_count(), 0u);
  EXPECT_EQ(r.statistics()->message_start_time, 0u);
}

TEST(McapWriter, BadUseThrowsClearly) {
  const fs::path dir = scratch_dir("bad");
  EXPECT_THROW(McapWriter("/proc/no/such/dir/a.mcap"), std::runtime_error);
  McapWriterOptions bad = quiet_options();
  bad.chunk_size = 0;
  EXPECT_THROW(McapWriter((dir / "x.mcap").string(), bad), std::invalid_argument);
  bad = quiet_options();
  bad.flush_interval_s = std::nan("");
  EXPECT_THROW(McapWriter((dir / "y.mcap").string(), bad), std::invalid_argument);
  McapWriter w((dir / "a.mcap").string(), quiet_options());
  const auto ch = w.add_packet_channel("t.out", message_type<Scalar>());
  EXPECT_THROW(w.write_message(99, 0, 0, "{}"), std::invalid_argument);
  EXPECT_THROW(w.add_channel("x", "json", 42), std::invalid_argument);
  EXPECT_THROW(w.write_packet(ch, Packet{}, 0, 0), std::invalid_argument);
  w.close();
  EXPECT_THROW(w.write_message(ch, 0, 0, "{}"), std::logic_error);
  // Nested folders are created.
  McapWriter nested((dir / "deep" / "er" / "b.mcap").string(), quiet_options());
  nested.close();
  EXPECT_TRUE(fs::exists(dir / "deep" / "er" / "b.mcap"));
}

// Every prefix of a file is read without crashing; a prefix yields exactly the messages of the
// chunks it holds completely, in order, and nothing of a chunk it cuts.
TEST(McapReader, TruncationAtEveryByteRecoversExactlyTheCompleteChunks) {
  const fs::path file = scratch_dir("cut") / "a.mcap";
  write_sample(file, 12, 900, /*attachment=*/false);
  const std::string full = read_file(file);
  McapReader complete = McapReader::open(file.string());
  ASSERT_EQ(complete.status(), McapReadStatus::kComplete);
  const auto all = complete.read_messages();
  const auto chunks = complete.chunks();
  ASSERT_GT(chunks.size(), 4u);
  const std::uint64_t header_end = 8 + 9 + rd64(full, 9);
  std::vector<McapReadStatus> seen;
  for (std::size_t len = 0; len <= full.size(); ++len) {
    McapReader r = McapReader::from_bytes(full.substr(0, len));
    std::uint64_t expected = 0;
    for (const auto& c : chunks)
      if (c.offset + c.length <= len) expected += c.message_count;
    if (len == full.size()) {
      ASSERT_EQ(r.status(), McapReadStatus::kComplete);
    } else if (len < header_end) {
      ASSERT_EQ(r.status(), McapReadStatus::kNotMcap) << len;  // no complete Header yet
    } else {
      ASSERT_EQ(r.status(), McapReadStatus::kTruncated) << len << ": " << r.status_text();
      ASSERT_LE(r.stop_offset(), len);
    }
    ASSERT_EQ(r.message_count(), expected) << "prefix of " << len << " bytes";
    const auto got = r.read_messages();
    ASSERT_EQ(got.size(), expected);
    for (std::size_t i = 0; i < got.size(); ++i) {
      ASSERT_EQ(got[i].data, all[i].data) << len << " " << i;
      ASSERT_EQ(got[i].log_time, all[i].log_time);
    }
    if (seen.empty() || seen.back() != r.status()) seen.push_back(r.status());
  }
  EXPECT_EQ(seen, (std::vector<McapReadStatus>{McapReadStatus::kNotMcap, McapReadStatus::kTruncated,
                                                McapReadStatus::kComplete}));
  // The status text says where and why it stopped.
  const std::size_t mid = chunks[2].offset + chunks[2].length / 2;
  McapReader r = McapReader::from_bytes(full.substr(0, mid));
  EXPECT_NE(r.status_text().find("inside a Chunk record at byte " + std::to_string(chunks[2].offset)),
            std::string::npos)
      << r.status_text();
  EXPECT_EQ(r.stop_offset(), chunks[2].offset);
}

TEST(McapReader, ChunkCrcMismatchSkipsOnlyThatChunk) {
  const fs::path file = scratch_dir("crc") / "a.mcap";
  write_sample(file, 20, 1200, false);
  std::string b = read_file(file);
  McapReader good = McapReader::from_bytes(b);
  ASSERT_EQ(good.status(), McapReadStatus::kComplete);
  const McapChunkInfo victim = good.chunks()[1];
  b[victim.offset + victim.length - 10] ^= 0x20;  // inside that chunk's records
  for (bool use_summary : {true, false}) {
    McapReaderOptions ro;
    ro.use_summary = use_summary;
    McapReader r = McapReader::from_bytes(b, ro);
    EXPECT_EQ(r.status(), McapReadStatus::kCorrupt);
    EXPECT_EQ(r.message_count(), good.message_count() - victim.message_count);
    bool mentions_crc = false;
    for (const auto& p : r.problems()) mentions_crc |= p.find("CRC mismatch") != std::string::npos;
    EXPECT_TRUE(mentions_crc) << r.status_text();
    // With CRC checks off the flipped byte goes unnoticed by the chunk check.
    ro.verify_crcs = false;
    McapReader unchecked = McapReader::from_bytes(b, ro);
    EXPECT_EQ(unchecked.message_count(), good.message_count());
  }
}

TEST(McapReader, DamagedSummaryFallsBackToScanningTheData) {
  const fs::path file = scratch_dir("summary") / "a.mcap";
  write_sample(file, 20, 1200, true);
  const std::string b = read_file(file);
  McapReader good = McapReader::from_bytes(b);
  ASSERT_EQ(good.status(), McapReadStatus::kComplete);
  const std::uint64_t summary_start = rd64(b, b.size() - 8 - 29 + 9);
  std::string bad = b;
  bad[summary_start + 20] ^= 0x01;  // summary CRC no longer matches
  McapReader r = McapReader::from_bytes(bad);
  EXPECT_EQ(r.status(), McapReadStatus::kCorrupt);
  EXPECT_FALSE(r.used_summary());
  EXPECT_EQ(r.message_count(), good.message_count());
  ASSERT_FALSE(r.problems().empty());
  EXPECT_NE(r.problems().front().find("summary CRC mismatch"), std::string::npos) << r.problems().front();
  EXPECT_EQ(r.attachments().size(), 1u);
  // A changed Message Index byte breaks the data-section CRC (and the index check).
  std::string bad2 = b;
  const McapChunkInfo c = good.chunks()[0];
  bad2[c.offset + c.length + 12] ^= 0x01;
  McapReader r2 = McapReader::from_bytes(bad2);
  EXPECT_EQ(r2.status(), McapReadStatus::kCorrupt);
  EXPECT_EQ(r2.message_count(), good.message_count());
  bool data_crc = false;
  for (const auto& p : r2.problems()) data_crc |= p.find("data section CRC mismatch") != std::string::npos;
  EXPECT_TRUE(data_crc) << r2.status_text();
}

TEST(McapReader, ReadsUnchunkedFilesOfOtherWriters) {
  const std::string schema = R"({"type":"object","properties":{"value":{"type":"number"},"label":{"type":"string"}}})";
  std::string f = magic() + header_record() + schema_record(1, "topspin.Scalar", schema) +
                  channel_record(3, 1, "/tick") + message_record(3, 0, 10, R"({"value":0.5,"label":"a"})") +
                  message_record(3, 1, 20, R"({"value":-2,"label":"b"})") + unindexed_end();
  McapReader r = McapReader::from_bytes(f);
  ASSERT_EQ(r.status(), McapReadStatus::kComplete) << r.status_text();
  EXPECT_FALSE(r.used_summary());
  EXPECT_EQ(r.library(), "hand-made");
  const auto ms = r.read_messages();
  ASSERT_EQ(ms.size(), 2u);
  const Packet p = r.decode(ms[1]);
  EXPECT_EQ(p.stamp, Time{20});
  EXPECT_EQ(p.get<Scalar>().value, -2.0);
  EXPECT_EQ(p.get<Scalar>().label, "b");
  // The same without Data End and Footer: truncated, both messages recovered.
  McapReader t = McapReader::from_bytes(f.substr(0, f.size() - unindexed_end().size()));
  EXPECT_EQ(t.status(), McapReadStatus::kTruncated);
  EXPECT_EQ(t.message_count(), 2u);
}

TEST(McapReader, ReportsUnsupportedCompression) {
  std::string c;
  u64(c, 1);
  u64(c, 1);
  u64(c, 100);  // uncompressed size
  u32(c, 0);
  str(c, "brotli");
  u64(c, 4);
  c += "\x28\xb5\x2f\xfd";
  const std::string f = magic() + header_record() + record(0x06, c) + unindexed_end();
  McapReader r = McapReader::from_bytes(f);
  EXPECT_EQ(r.status(), McapReadStatus::kUnsupported);
  EXPECT_NE(r.status_text().find("'brotli'"), std::string::npos) << r.status_text();
  EXPECT_EQ(r.message_count(), 0u);
}

TEST(McapReader, RejectsWhatIsNotMcapWithoutThrowing) {
  EXPECT_EQ(McapReader::from_bytes("").status(), McapReadStatus::kNotMcap);
  EXPECT_EQ(McapReader::from_bytes("hello, world, this is not an mcap file at all").status(), McapReadStatus::kNotMcap);
  EXPECT_EQ(McapReader::from_bytes(magic()).status(), McapReadStatus::kNotMcap);
  // Magic, then a record that is not a Header.
  EXPECT_EQ(McapReader::from_bytes(magic() + channel_record(1, 0, "x") + unindexed_end()).status(),
            McapReadStatus::kNotMcap);
  // A message on a channel nobody defined, and a record length beyond the file.
  McapReader r = McapReader::from_bytes(magic() + header_record() + message_record(9, 0, 1, "{}") + unindexed_end());
  EXPECT_EQ(r.status(), McapReadStatus::kCorrupt);
  EXPECT_EQ(r.message_count(), 0u);
  std::string huge = magic() + header_record() + std::string(1, '\x06');
  u64(huge, ~0ull);
  McapReader h = McapReader::from_bytes(huge + "abc");
  EXPECT_EQ(h.status(), McapReadStatus::kTruncated);
  EXPECT_NE(h.status_text().find("inside a Chunk record"), std::string::npos);
  // Zero bytes (a preallocated or zero-filled tail) stop the scan as corruption.
  McapReader z = McapReader::from_bytes(magic() + header_record() + std::string(64, '\0'));
  EXPECT_EQ(z.status(), McapReadStatus::kCorrupt);
  EXPECT_THROW(McapReader::open("/no/such/file.mcap"), std::runtime_error);
  EXPECT_THROW(McapReader::open(TOPSPIN_SOURCE_DIR), std::runtime_error);
}

TEST(McapReader, DecodeErrorsNameTopicAndField) {
  const std::string schema = R"({"type":"object"})";
  const std::string f = magic() + header_record() + schema_record(1, "topspin.Scalar", schema) +
                        schema_record(2, "nobody.Knows", schema) + channel_record(1, 1, "a.out") +
                        channel_record(2, 2, "b.out") + message_record(1, 0, 1, R"({"value":"high","label":"x"})") +
                        message_record(1, 1, 2, "{not json") + message_record(2, 0, 3, "{}") + unindexed_end();
  McapReader r = McapReader::from_bytes(f);
  ASSERT_EQ(r.status(), McapReadStatus::kComplete) << r.status_text();
  const auto ms = r.read_messages();
  ASSERT_EQ(ms.size(), 3u);
  auto what = [&](const McapMessage& m) {
    try {
      r.decode(m);
    } catch (const std::runtime_error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(what(ms[0]).find("'a.out'"), std::string::npos);
  EXPECT_NE(what(ms[0]).find("value: expected a number"), std::string::npos) << what(ms[0]);
  EXPECT_NE(what(ms[1]).find("not valid JSON"), std::string::npos) << what(ms[1]);
  EXPECT_NE(what(ms[2]).find("'nobody.Knows' is not registered"), std::string::npos) << what(ms[2]);
}

TEST(McapRoundTrip, NanFieldsComeBackAsNan) {
  const fs::path file = scratch_dir("nan") / "a.mcap";
  McapWriter w(file.string(), quiet_options());
  const auto ch = w.add_packet_channel("t.out", message_type<Scalar>());
  w.write_packet(ch, make_packet(Time{1}, Scalar{std::nan(""), "nan"}), 1, 1);
  w.close();
  McapReader r = McapReader::open(file.string());
  const auto ms = r.read_messages();
  ASSERT_EQ(ms.size(), 1u);
  EXPECT_EQ(ms[0].data, R"({"label":"nan","stamp":1,"value":null})");
  EXPECT_TRUE(std::isnan(r.decode(ms[0]).get<Scalar>().value));
}

}  // namespace
