// Compressed MCAP chunks: what our writer produces with zstd and lz4, and what the reader makes
// of chunks compressed by another implementation (built here with the libraries' streaming APIs,
// the way other MCAP writers call them: several zstd frames without content size but with a
// checksum, an LZ4 frame of 64 KiB independent blocks with block and content checksums), of a
// wrong CRC, of damaged and truncated compressed data, and of sizes that lie.
#include <gtest/gtest.h>
#include <lz4frame.h>
#include <zstd.h>

#include "recording_test_util.h"

using namespace topspin;
using namespace topspin::test;
namespace fs = std::filesystem;

namespace {


// Chunk records as another writer lays them out: a Schema, a Channel, then `n` Scalar messages
// (log times 1000 + 10 i, one of them large enough to span several 64 KiB LZ4 blocks).
std::string foreign_records(int n) {
  std::string s;
  u16(s, 1);
  str(s, "topspin.Scalar");
  str(s, "jsonschema");
  str(s, R"({"type":"object","properties":{"value":{"type":"number"},"label":{"type":"string"}}})");
  std::string c;
  u16(c, 4);
  u16(c, 1);
  str(c, "/scalar");
  str(c, "json");
  u32(c, 0);
  std::string out = record(0x03, s) + record(0x04, c);
  for (int i = 0; i < n; ++i) {
    std::string m;
    u16(m, 4);
    u32(m, static_cast<std::uint32_t>(i));
    u64(m, 1000 + 10 * i);
    u64(m, 1000 + 10 * i);
    const std::string label = i == 2 ? std::string(150'000, 'x') : "m" + std::to_string(i);
    m += R"({"value":)" + std::to_string(0.5 * i) + R"(,"label":")" + label + R"("})";
    out += record(0x05, m);
  }
  return out;
}

std::string chunk_record(const std::string& compression, const std::string& stored, std::uint64_t uncompressed_size,
                         std::uint32_t crc, std::uint64_t start, std::uint64_t end) {
  std::string c;
  u64(c, start);
  u64(c, end);
  u64(c, uncompressed_size);
  u32(c, crc);
  str(c, compression);
  u64(c, stored.size());
  c += stored;
  return record(0x06, c);
}

// zstd the way a streaming writer emits it: two frames, no content size, with checksums.
std::string zstd_two_frames(const std::string& in) {
  ZSTD_CCtx* cctx = ZSTD_createCCtx();
  ZSTD_CCtx_setParameter(cctx, ZSTD_c_compressionLevel, 5);
  ZSTD_CCtx_setParameter(cctx, ZSTD_c_checksumFlag, 1);
  ZSTD_CCtx_setParameter(cctx, ZSTD_c_contentSizeFlag, 0);
  std::string out;
  const std::size_t half = in.size() / 2;
  for (auto part : {std::string_view(in).substr(0, half), std::string_view(in).substr(half)}) {
    ZSTD_inBuffer src{part.data(), part.size(), 0};
    std::string buf(ZSTD_CStreamOutSize(), '\0');
    for (;;) {
      ZSTD_outBuffer dst{buf.data(), buf.size(), 0};
      const std::size_t left = ZSTD_compressStream2(cctx, &dst, &src, ZSTD_e_end);
      EXPECT_FALSE(ZSTD_isError(left));
      out.append(buf.data(), dst.pos);
      if (left == 0) break;
    }
  }
  ZSTD_freeCCtx(cctx);
  EXPECT_EQ(ZSTD_getFrameContentSize(out.data(), out.size()), ZSTD_CONTENTSIZE_UNKNOWN);
  return out;
}

// LZ4 frame through the streaming API: 64 KiB independent blocks, block and content checksums.
std::string lz4_streamed_frame(const std::string& in) {
  LZ4F_cctx* cctx = nullptr;
  EXPECT_FALSE(LZ4F_isError(LZ4F_createCompressionContext(&cctx, LZ4F_VERSION)));
  LZ4F_preferences_t prefs;
  std::memset(&prefs, 0, sizeof prefs);
  prefs.frameInfo.blockSizeID = LZ4F_max64KB;
  prefs.frameInfo.blockMode = LZ4F_blockIndependent;
  prefs.frameInfo.contentChecksumFlag = LZ4F_contentChecksumEnabled;
  prefs.frameInfo.blockChecksumFlag = LZ4F_blockChecksumEnabled;
  std::string out(LZ4F_compressBound(in.size(), &prefs) + LZ4F_HEADER_SIZE_MAX, '\0');
  std::size_t at = LZ4F_compressBegin(cctx, out.data(), out.size(), &prefs);
  EXPECT_FALSE(LZ4F_isError(at));
  constexpr std::size_t kPiece = 10'000;  // fed in pieces, as a writer appending records does
  for (std::size_t pos = 0; pos < in.size(); pos += kPiece) {
    const std::size_t n = std::min(kPiece, in.size() - pos);
    const std::size_t w = LZ4F_compressUpdate(cctx, out.data() + at, out.size() - at, in.data() + pos, n, nullptr);
    EXPECT_FALSE(LZ4F_isError(w));
    at += w;
  }
  const std::size_t w = LZ4F_compressEnd(cctx, out.data() + at, out.size() - at, nullptr);
  EXPECT_FALSE(LZ4F_isError(w));
  out.resize(at + w);
  LZ4F_freeCompressionContext(cctx);
  return out;
}

void expect_foreign_messages(McapReader& r, int n) {
  ASSERT_EQ(r.status(), McapReadStatus::kComplete) << r.status_text();
  const auto ms = r.read_messages();
  ASSERT_EQ(ms.size(), static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    EXPECT_EQ(ms[i].sequence, static_cast<std::uint32_t>(i));
    EXPECT_EQ(ms[i].log_time, 1000u + 10u * i);
    const Packet p = r.decode(ms[i]);
    EXPECT_EQ(p.stamp, Time{1000 + 10 * i});  // no "stamp" member: the log time
    EXPECT_EQ(p.get<Scalar>().value, 0.5 * i);
    EXPECT_EQ(p.get<Scalar>().label.size(), i == 2 ? 150'000u : ("m" + std::to_string(i)).size());
  }
}

TEST(McapCompression, ReadsZstdFramesOfAnotherWriter) {
  const std::string records = foreign_records(6);
  const std::string z = zstd_two_frames(records);
  ASSERT_LT(z.size(), records.size() / 10);
  const std::string f = magic() + header_record("another writer") +
                        chunk_record("zstd", z, records.size(), mcap::crc32(records), 1000, 1050) + unindexed_end();
  McapReader r = McapReader::from_bytes(f);
  expect_foreign_messages(r, 6);
  ASSERT_EQ(r.chunks().size(), 1u);
  EXPECT_EQ(r.chunks()[0].compression, "zstd");
  EXPECT_EQ(r.chunks()[0].compressed_size, z.size());
  EXPECT_EQ(r.chunks()[0].uncompressed_size, records.size());
}

TEST(McapCompression, ReadsLz4FramesOfAnotherWriter) {
  const std::string records = foreign_records(6);
  const std::string l = lz4_streamed_frame(records);
  ASSERT_LT(l.size(), records.size() / 10);
  // CRC 0: "not computed", as the spec allows; the frame's own checksums still apply.
  const std::string f =
      magic() + header_record("another writer") + chunk_record("lz4", l, records.size(), 0, 1000, 1050) + unindexed_end();
  McapReader r = McapReader::from_bytes(f);
  expect_foreign_messages(r, 6);
  EXPECT_EQ(r.chunks()[0].compression, "lz4");
  // A flipped byte inside the frame fails LZ4's content or block checksum, even without our CRC.
  std::string bad = l;
  bad[bad.size() / 2] ^= 0x01;
  McapReader b = McapReader::from_bytes(magic() + header_record("another writer") +
                                        chunk_record("lz4", bad, records.size(), 0, 1000, 1050) + unindexed_end());
  EXPECT_EQ(b.status(), McapReadStatus::kCorrupt);
  EXPECT_EQ(b.message_count(), 0u);
}

TEST(McapCompression, CrcMismatchOfACompressedChunkIsRefused) {
  const std::string records = foreign_records(4);
  for (const std::string compression : {"zstd", "lz4"}) {
    SCOPED_TRACE(compression);
    const std::string stored = compression == "zstd" ? zstd_two_frames(records) : lz4_streamed_frame(records);
    const fs::path file = scratch_dir(compression) / "crc.mcap";
    const std::string prefix = magic() + header_record("another writer");
    write_file(file, prefix + chunk_record(compression, stored, records.size(), mcap::crc32(records) ^ 1u, 1000, 1030) +
                         unindexed_end());
    McapReader r = McapReader::open(file.string());
    EXPECT_EQ(r.status(), McapReadStatus::kCorrupt);
    EXPECT_EQ(r.message_count(), 0u);
    ASSERT_FALSE(r.problems().empty());
    const std::string& p = r.problems().front();
    EXPECT_NE(p.find("'" + file.string() + "': Chunk at byte " + std::to_string(prefix.size())), std::string::npos)
        << p;
    EXPECT_NE(p.find("CRC mismatch"), std::string::npos) << p;
    // Without CRC checks the same chunk reads.
    McapReaderOptions o;
    o.verify_crcs = false;
    EXPECT_EQ(McapReader::open(file.string(), o).message_count(), 4u);
  }
}

// Damaged or cut compressed data and lying sizes: a clear problem naming the file and the chunk,
// the other chunks intact, never a crash.
TEST(McapCompression, DamagedTruncatedOrMisdeclaredChunksAreClearErrors) {
  const std::string records = foreign_records(4);
  const std::string good_chunk = chunk_record("", records, records.size(), mcap::crc32(records), 1000, 1030);
  const std::string prefix = magic() + header_record("another writer") + good_chunk;  // one readable chunk first
  struct Case {
    std::string name, compression, stored;
    std::uint64_t declared;
    std::string expect;
  };
  const std::string z = zstd_two_frames(records);
  const std::string l = lz4_streamed_frame(records);
  std::string z_flipped = z;
  z_flipped[z.size() / 3] ^= 0x40;
  const std::vector<Case> cases = {
      {"zstd cut", "zstd", z.substr(0, z.size() - 7), records.size(), "do not decompress"},
      {"zstd damaged", "zstd", z_flipped, records.size(), "do not decompress"},
      {"zstd too small", "zstd", z, records.size() - 1, "more than the declared"},
      {"zstd too large", "zstd", z, records.size() + 1, "decompress to " + std::to_string(records.size())},
      {"lz4 cut", "lz4", l.substr(0, l.size() / 2), records.size(), "ends inside a frame"},
      {"lz4 too small", "lz4", l, records.size() - 100, "more than the declared"},
      {"lz4 garbage", "lz4", std::string(40, 'q'), records.size(), "do not decompress"},
      {"beyond the limit", "zstd", z, std::uint64_t{1} << 40, "more than the reader's limit"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.name);
    const fs::path file = scratch_dir("damaged") / "f.mcap";
    write_file(file, prefix + chunk_record(c.compression, c.stored, c.declared, 0, 1000, 1030) + unindexed_end());
    for (bool use_summary : {true, false}) {
      McapReaderOptions o;
      o.use_summary = use_summary;
      McapReader r = McapReader::open(file.string(), o);
      EXPECT_EQ(r.status(), McapReadStatus::kCorrupt) << r.status_text();
      EXPECT_EQ(r.message_count(), 4u);  // the first chunk's
      ASSERT_FALSE(r.problems().empty());
      const std::string& p = r.problems().front();
      EXPECT_NE(p.find("'" + file.string() + "': Chunk at byte " + std::to_string(prefix.size())), std::string::npos)
          << p;
      EXPECT_NE(p.find(c.expect), std::string::npos) << p;
      EXPECT_NE(r.status_text().find(file.string()), std::string::npos) << r.status_text();
    }
  }
}

// Our writer's three compressions: the same messages, smaller files, the sizes in the indexes.
TEST(McapCompression, WriterCompressesChunksAndRecordsBothSizes) {
  const fs::path dir = scratch_dir("writer");
  std::map<std::string, std::uint64_t> file_size;
  std::vector<std::string> reference;
  for (McapCompression c : {McapCompression::kNone, McapCompression::kZstd, McapCompression::kLz4}) {
    const std::string name(to_string(c));
    SCOPED_TRACE(name);
    const fs::path file = dir / (name + ".mcap");
    McapWriterOptions o;
    o.background_flush = false;
    o.flush_interval_s = 3600;
    o.chunk_size = 64 * 1024;
    o.compression = c;
    McapWriter w(file.string(), o);
    const auto ch = w.add_packet_channel("src.all", message_type<AllFields>());
    std::mt19937_64 rng(5);
    for (int i = 0; i < 400; ++i)
      w.write_packet(ch, make_packet(Time{1000 * i}, random_all_fields(rng, i)), 1000u * i + 7, 1000u * i);
    w.close();
    const McapWriterStats s = w.stats();
    McapReader r = McapReader::open(file.string());
    ASSERT_EQ(r.status(), McapReadStatus::kComplete) << r.status_text();
    ASSERT_GT(r.chunks().size(), 3u);
    std::uint64_t stored = 0, raw = 0;
    for (const auto& info : r.chunks()) {
      EXPECT_EQ(info.compression, compression_record_name(c));
      stored += info.compressed_size;
      raw += info.uncompressed_size;
    }
    EXPECT_EQ(stored, s.chunk_compressed_bytes);
    EXPECT_EQ(raw, s.chunk_uncompressed_bytes);
    // Random doubles printed as text compress poorly; zstd still finds the structure and digits.
    if (c == McapCompression::kNone) EXPECT_EQ(stored, raw);
    else if (c == McapCompression::kZstd) EXPECT_LT(stored, raw * 3 / 4);
    else EXPECT_LT(stored, raw);
    std::vector<std::string> data;
    for (const auto& m : r.read_messages()) data.push_back(m.data);
    if (reference.empty()) reference = data;
    else EXPECT_EQ(data, reference);
    file_size[name] = r.file_size();
  }
  EXPECT_LT(file_size["zstd"], file_size["none"]);
  EXPECT_LT(file_size["lz4"], file_size["none"]);
  EXPECT_LE(file_size["zstd"], file_size["lz4"]);
  // A bad level is refused when the file is opened.
  McapWriterOptions bad;
  bad.zstd_level = 0;
  EXPECT_THROW(McapWriter((dir / "bad.mcap").string(), bad), std::invalid_argument);
}

}  // namespace
