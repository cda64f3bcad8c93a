// McapWriter: chunked MCAP files (zstd, lz4 or uncompressed chunks) with message indexes and a
// full summary. Record layouts follow the MCAP specification (mcap.dev/spec); see topspin/mcap.h.
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstring>
#include <filesystem>
#include <mutex>
#include <stdexcept>
#include <thread>

#include <lz4frame.h>
#include <zstd.h>

#include "topspin/mcap.h"
#include "topspin/version.h"

namespace topspin {

namespace {

using Clock = std::chrono::steady_clock;

// ---- little-endian serialisation (MCAP "Serialization" section) -----------------------------
void put_u8(std::string& out, std::uint8_t v) { out.push_back(static_cast<char>(v)); }
void put_u16(std::string& out, std::uint16_t v) {
  for (int i = 0; i < 2; ++i) out.push_back(static_cast<char>((v >> (8 * i)) & 0xFF));
}
void put_u32(std::string& out, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) out.push_back(static_cast<char>((v >> (8 * i)) & 0xFF));
}
void put_u64(std::string& out, std::uint64_t v) {
  for (int i = 0; i < 8; ++i) out.push_back(static_cast<char>((v >> (8 * i)) & 0xFF));
}
void put_string(std::string& out, std::string_view s) {
  if (s.size() > 0xFFFFFFFFull) throw std::invalid_argument("MCAP string longer than 4 GiB");
  put_u32(out, static_cast<std::uint32_t>(s.size()));
  out.append(s);
}
void put_string_map(std::string& out, const std::map<std::string, std::string>& m) {
  std::string body;
  for (const auto& [k, v] : m) {
    put_string(body, k);
    put_string(body, v);
  }
  put_string(out, body);  // uint32 byte length + entries
}
void put_u16_u64_map(std::string& out, const std::map<std::uint16_t, std::uint64_t>& m) {
  put_u32(out, static_cast<std::uint32_t>(m.size() * 10));
  for (const auto& [k, v] : m) {
    put_u16(out, k);
    put_u64(out, v);
  }
}
// <opcode><uint64 content length><content>
void put_record(std::string& out, mcap::Opcode op, std::string_view content) {
  put_u8(out, static_cast<std::uint8_t>(op));
  put_u64(out, content.size());
  out.append(content);
}

std::string schema_content(const McapSchema& s) {
  std::string c;
  put_u16(c, s.id);
  put_string(c, s.name);
  put_string(c, s.encoding);
  put_string(c, s.data);  // uint32 length-prefixed bytes
  return c;
}
std::string channel_content(const McapChannel& ch) {
  std::string c;
  put_u16(c, ch.id);
  put_u16(c, ch.schema_id);
  put_string(c, ch.topic);
  put_string(c, ch.message_encoding);
  put_string_map(c, ch.metadata);
  return c;
}

struct ChunkIndexRecord {
  std::uint64_t start = 0, end = 0, offset = 0, length = 0;
  std::map<std::uint16_t, std::uint64_t> message_index_offsets;
  std::uint64_t message_index_length = 0;
  std::uint64_t compressed_size = 0, uncompressed_size = 0;
};

// Compresses chunk records. One context per writer, reused for every chunk.
class ChunkCompressor {
 public:
  ChunkCompressor() = default;
  ChunkCompressor(const ChunkCompressor&) = delete;
  ChunkCompressor& operator=(const ChunkCompressor&) = delete;
  ~ChunkCompressor() {
    if (zstd_) ZSTD_freeCCtx(zstd_);
  }

  // `records` compressed as `c` into `out` (replacing it). Throws std::runtime_error.
  void compress(McapCompression c, int zstd_level, std::string_view records, std::string& out) {
    out.clear();
    if (c == McapCompression::kZstd) {
      if (!zstd_ && !(zstd_ = ZSTD_createCCtx())) throw std::runtime_error("zstd: cannot create a compression context");
      out.resize(ZSTD_compressBound(records.size()));
      const std::size_t n =
          ZSTD_compressCCtx(zstd_, out.data(), out.size(), records.data(), records.size(), zstd_level);
      if (ZSTD_isError(n)) throw std::runtime_error(std::string("zstd compression failed: ") + ZSTD_getErrorName(n));
      out.resize(n);
    } else if (c == McapCompression::kLz4) {
      // One LZ4 frame with independent blocks and the content size in its header; the chunk's
      // own CRC covers the content, so no LZ4 checksum is added.
      LZ4F_preferences_t prefs;
      std::memset(&prefs, 0, sizeof prefs);
      prefs.frameInfo.blockSizeID = LZ4F_max4MB;
      prefs.frameInfo.blockMode = LZ4F_blockIndependent;
      prefs.frameInfo.contentSize = records.size();
      out.resize(LZ4F_compressFrameBound(records.size(), &prefs));
      const std::size_t n = LZ4F_compressFrame(out.data(), out.size(), records.data(), records.size(), &prefs);
      if (LZ4F_isError(n)) throw std::runtime_error(std::string("lz4 compression failed: ") + LZ4F_getErrorName(n));
      out.resize(n);
    } else {
      out.assign(records);
    }
  }

 private:
  ZSTD_CCtx* zstd_ = nullptr;
};
struct AttachmentIndexRecord {
  std::uint64_t offset = 0, length = 0, log_time = 0, create_time = 0, data_size = 0;
  std::string name, media_type;
};
struct MetadataIndexRecord {
  std::uint64_t offset = 0, length = 0;
  std::string name;
};

std::string errno_text() { return std::strerror(errno); }

}  // namespace

struct McapWriter::Impl {
  mutable std::mutex mu;
  std::condition_variable cv;
  std::thread flusher;
  bool stop_flusher = false;

  int fd = -1;
  std::string path;
  McapWriterOptions opt;
  std::string failure;  // set after a failed write; every later call rethrows it

  std::uint64_t offset = 0;    // bytes written so far
  std::uint32_t data_crc = 0;  // running CRC of every byte written (the data section, until close)

  std::vector<McapSchema> schemas;
  std::map<std::string, std::uint16_t> schema_ids;  // name \0 encoding \0 data -> id
  std::vector<McapChannel> channels;                // channel id = index + 1
  std::vector<std::uint32_t> next_sequence;
  std::vector<std::uint64_t> channel_counts;

  // The open chunk.
  std::string chunk;
  std::uint64_t chunk_start = 0, chunk_end = 0, chunk_messages = 0;
  std::map<std::uint16_t, std::vector<std::pair<std::uint64_t, std::uint64_t>>> chunk_entries;
  std::optional<Clock::time_point> chunk_first_message_at;
  std::string scratch;  // reused output buffer
  std::string compressed;  // reused buffer of the compressed chunk records
  ChunkCompressor compressor;
  std::uint64_t chunk_uncompressed_bytes = 0, chunk_compressed_bytes = 0;

  std::vector<ChunkIndexRecord> chunk_indexes;
  std::vector<AttachmentIndexRecord> attachment_indexes;
  std::vector<MetadataIndexRecord> metadata_indexes;
  std::uint64_t messages = 0, messages_durable = 0;
  std::uint64_t first_time = 0, last_time = 0;

  void check_usable() const {
    if (!failure.empty()) throw std::runtime_error(failure);
    if (fd < 0) throw std::logic_error("McapWriter: the writer is not open");
  }

  void write_all(std::string_view bytes) {
    const char* p = bytes.data();
    std::size_t left = bytes.size();
    while (left > 0) {
      const ssize_t n = ::write(fd, p, left);
      if (n < 0) {
        if (errno == EINTR) continue;
        failure = "MCAP file '" + path + "': write failed after " + std::to_string(offset) + " bytes: " + errno_text();
        throw std::runtime_error(failure);
      }
      p += n;
      left -= static_cast<std::size_t>(n);
    }
    data_crc = mcap::crc32_update(data_crc, bytes.data(), bytes.size());
    offset += bytes.size();
  }

  void sync() {
    if (opt.fsync && ::fsync(fd) != 0) {
      failure = "MCAP file '" + path + "': fsync failed: " + errno_text();
      throw std::runtime_error(failure);
    }
  }

  // Closes the open chunk and writes it with its Message Index records in one write(2).
  void close_chunk() {
    if (chunk.empty()) return;
    std::string& out = scratch;
    out.clear();
    const std::uint32_t crc = mcap::crc32(chunk);  // of the uncompressed records, per the spec
    try {
      compressor.compress(opt.compression, opt.zstd_level, chunk, compressed);
    } catch (const std::exception& e) {
      failure = "MCAP file '" + path + "': chunk at byte " + std::to_string(offset) + ": " + e.what();
      throw std::runtime_error(failure);
    }
    const std::string_view compression = compression_record_name(opt.compression);
    const std::uint64_t content_length = 8 + 8 + 8 + 4 + (4 + compression.size()) + 8 + compressed.size();
    put_u8(out, static_cast<std::uint8_t>(mcap::Opcode::kChunk));
    put_u64(out, content_length);
    put_u64(out, chunk_messages ? chunk_start : 0);
    put_u64(out, chunk_messages ? chunk_end : 0);
    put_u64(out, chunk.size());  // uncompressed_size
    put_u32(out, crc);           // uncompressed_crc
    put_string(out, compression);
    put_u64(out, compressed.size());  // records, uint64 length-prefixed
    out.append(compressed);

    ChunkIndexRecord index;
    index.start = chunk_messages ? chunk_start : 0;
    index.end = chunk_messages ? chunk_end : 0;
    index.offset = offset;
    index.length = out.size();
    index.compressed_size = compressed.size();
    index.uncompressed_size = chunk.size();
    for (auto& [channel, entries] : chunk_entries) {
      std::stable_sort(entries.begin(), entries.end(),
                       [](const auto& a, const auto& b) { return a.first < b.first; });
      index.message_index_offsets[channel] = offset + out.size();
      std::string content;
      put_u16(content, channel);
      put_u32(content, static_cast<std::uint32_t>(entries.size() * 16));
      for (const auto& [log_time, record_offset] : entries) {
        put_u64(content, log_time);
        put_u64(content, record_offset);
      }
      put_record(out, mcap::Opcode::kMessageIndex, content);
    }
    index.message_index_length = out.size() - index.length;

    if (opt.on_chunk_closing) opt.on_chunk_closing(messages);
    write_all(out);
    sync();
    chunk_indexes.push_back(std::move(index));
    chunk_uncompressed_bytes += chunk.size();
    chunk_compressed_bytes += compressed.size();
    messages_durable = messages;
    chunk.clear();
    chunk_entries.clear();
    chunk_messages = 0;
    chunk_first_message_at.reset();
    if (opt.on_chunk_written) opt.on_chunk_written(messages_durable, offset);
  }

  bool chunk_due(Clock::time_point now) const {
    if (chunk.empty()) return false;
    if (chunk.size() >= opt.chunk_size) return true;
    if (!chunk_first_message_at) return false;
    return now - *chunk_first_message_at >= std::chrono::duration<double>(opt.flush_interval_s);
  }

  void flusher_loop() {
    std::unique_lock lock(mu);
    const auto interval = std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(opt.flush_interval_s));
    while (!stop_flusher) {
      if (!chunk_first_message_at || !failure.empty()) {
        cv.wait(lock);
        continue;
      }
      const auto deadline = *chunk_first_message_at + interval;
      if (Clock::now() >= deadline) {
        try {
          close_chunk();
        } catch (...) {
          // `failure` is set; the next call on the writer reports it.
          chunk.clear();
          chunk_first_message_at.reset();
        }
        continue;
      }
      cv.wait_until(lock, deadline);
    }
  }

  void write_outside_chunk(mcap::Opcode op, const std::string& content) {
    close_chunk();
    std::string& out = scratch;
    out.clear();
    put_record(out, op, content);
    write_all(out);
    sync();
  }

  void finish_file() {
    close_chunk();
    std::string tail;
    // Data End: CRC of every byte of the data section (magic and Header included).
    std::string data_end;
    put_u32(data_end, data_crc);
    put_record(tail, mcap::Opcode::kDataEnd, data_end);

    const std::uint64_t summary_start = offset + tail.size();
    std::string summary;
    struct Group {
      mcap::Opcode op;
      std::uint64_t start, length;
    };
    std::vector<Group> groups;
    auto group = [&](mcap::Opcode op, auto&& emit) {
      const std::size_t before = summary.size();
      emit();
      if (summary.size() > before) groups.push_back({op, summary_start + before, summary.size() - before});
    };
    group(mcap::Opcode::kSchema, [&] {
      for (const auto& s : schemas) put_record(summary, mcap::Opcode::kSchema, schema_content(s));
    });
    group(mcap::Opcode::kChannel, [&] {
      for (const auto& c : channels) put_record(summary, mcap::Opcode::kChannel, channel_content(c));
    });
    group(mcap::Opcode::kStatistics, [&] {
      std::string c;
      put_u64(c, messages);
      put_u16(c, static_cast<std::uint16_t>(schemas.size()));
      put_u32(c, static_cast<std::uint32_t>(channels.size()));
      put_u32(c, static_cast<std::uint32_t>(attachment_indexes.size()));
      put_u32(c, static_cast<std::uint32_t>(metadata_indexes.size()));
      put_u32(c, static_cast<std::uint32_t>(chunk_indexes.size()));
      put_u64(c, messages ? first_time : 0);
      put_u64(c, messages ? last_time : 0);
      std::map<std::uint16_t, std::uint64_t> counts;
      for (std::size_t i = 0; i < channels.size(); ++i) counts[channels[i].id] = channel_counts[i];
      put_u16_u64_map(c, counts);
      put_record(summary, mcap::Opcode::kStatistics, c);
    });
    group(mcap::Opcode::kChunkIndex, [&] {
      for (const auto& ci : chunk_indexes) {
        std::string c;
        put_u64(c, ci.start);
        put_u64(c, ci.end);
        put_u64(c, ci.offset);
        put_u64(c, ci.length);
        put_u16_u64_map(c, ci.message_index_offsets);
        put_u64(c, ci.message_index_length);
        put_string(c, compression_record_name(opt.compression));
        put_u64(c, ci.compressed_size);
        put_u64(c, ci.uncompressed_size);
        put_record(summary, mcap::Opcode::kChunkIndex, c);
      }
    });
    group(mcap::Opcode::kAttachmentIndex, [&] {
      for (const auto& ai : attachment_indexes) {
        std::string c;
        put_u64(c, ai.offset);
        put_u64(c, ai.length);
        put_u64(c, ai.log_time);
        put_u64(c, ai.create_time);
        put_u64(c, ai.data_size);
        put_string(c, ai.name);
        put_string(c, ai.media_type);
        put_record(summary, mcap::Opcode::kAttachmentIndex, c);
      }
    });
    group(mcap::Opcode::kMetadataIndex, [&] {
      for (const auto& mi : metadata_indexes) {
        std::string c;
        put_u64(c, mi.offset);
        put_u64(c, mi.length);
        put_string(c, mi.name);
        put_record(summary, mcap::Opcode::kMetadataIndex, c);
      }
    });
    const std::uint64_t summary_offset_start = summary_start + summary.size();
    for (const auto& g : groups) {
      std::string c;
      put_u8(c, static_cast<std::uint8_t>(g.op));
      put_u64(c, g.start);
      put_u64(c, g.length);
      put_record(summary, mcap::Opcode::kSummaryOffset, c);
    }
    // Footer; its CRC covers the summary and summary-offset sections and the footer up to the CRC.
    std::string footer;
    put_u8(footer, static_cast<std::uint8_t>(mcap::Opcode::kFooter));
    put_u64(footer, 8 + 8 + 4);
    put_u64(footer, summary_start);
    put_u64(footer, summary_offset_start);
    std::uint32_t summary_crc = mcap::crc32(summary);
    summary_crc = mcap::crc32_update(summary_crc, footer.data(), footer.size());
    put_u32(footer, summary_crc);

    tail += summary;
    tail += footer;
    tail.append(reinterpret_cast<const char*>(mcap::kMagic.data()), mcap::kMagic.size());
    write_all(tail);
    if (opt.fsync && ::fsync(fd) != 0) throw std::runtime_error("MCAP file '" + path + "': fsync failed: " + errno_text());
  }
};

McapWriter::McapWriter() : impl_(std::make_unique<Impl>()) {}

McapWriter::McapWriter(const std::string& path, McapWriterOptions options) : McapWriter() {
  open(path, std::move(options));
}

McapWriter::~McapWriter() {
  try {
    close();
  } catch (...) {
    // A destructor must not throw; close() explicitly to see errors.
  }
}

void McapWriter::open(const std::string& path, McapWriterOptions options) {
  if (is_open()) throw std::logic_error("McapWriter::open: '" + impl_->path + "' is still open");
  if (options.chunk_size == 0) throw std::invalid_argument("McapWriter: chunk_size must be > 0");
  if (!std::isfinite(options.flush_interval_s) || options.flush_interval_s < 0)
    throw std::invalid_argument("McapWriter: flush_interval_s must be finite and >= 0");
  if (options.library.empty()) options.library = std::string("topspin ") + TOPSPIN_VERSION_STRING;
  if (options.compression == McapCompression::kZstd &&
      (options.zstd_level < 1 || options.zstd_level > ZSTD_maxCLevel()))
    throw std::invalid_argument("McapWriter: zstd_level must be 1.." + std::to_string(ZSTD_maxCLevel()) + ", not " +
                                std::to_string(options.zstd_level));

  const std::filesystem::path p(path);
  if (p.has_parent_path()) {
    std::error_code ec;
    std::filesystem::create_directories(p.parent_path(), ec);
    if (ec) throw std::runtime_error("MCAP file '" + path + "': cannot create its folder: " + ec.message());
  }
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw std::runtime_error("MCAP file '" + path + "': cannot create: " + errno_text());

  impl_ = std::make_unique<Impl>();
  Impl& im = *impl_;
  im.fd = fd;
  im.path = path;
  im.opt = std::move(options);

  std::string start(reinterpret_cast<const char*>(mcap::kMagic.data()), mcap::kMagic.size());
  std::string header;
  put_string(header, im.opt.profile);
  put_string(header, im.opt.library);
  put_record(start, mcap::Opcode::kHeader, header);
  try {
    im.write_all(start);
  } catch (...) {
    ::close(im.fd);
    im.fd = -1;
    throw;
  }
  if (im.opt.background_flush && im.opt.flush_interval_s > 0) im.flusher = std::thread([&im] { im.flusher_loop(); });
}

bool McapWriter::is_open() const {
  std::lock_guard lock(impl_->mu);
  return impl_->fd >= 0;
}

const std::string& McapWriter::path() const { return impl_->path; }

std::uint16_t McapWriter::add_schema(const std::string& name, const std::string& encoding, const std::string& data) {
  Impl& im = *impl_;
  std::lock_guard lock(im.mu);
  im.check_usable();
  std::string key = name;
  key += '\0';
  key += encoding;
  key += '\0';
  key += data;
  auto it = im.schema_ids.find(key);
  if (it != im.schema_ids.end()) return it->second;
  if (im.schemas.size() >= 0xFFFF) throw std::runtime_error("MCAP file '" + im.path + "': more than 65535 schemas");
  McapSchema s{static_cast<std::uint16_t>(im.schemas.size() + 1), name, encoding, data};
  // Written into the open chunk, so it precedes the first message that needs it in every
  // prefix of the file that a reader can recover.
  put_record(im.chunk, mcap::Opcode::kSchema, schema_content(s));
  im.schemas.push_back(s);
  im.schema_ids.emplace(std::move(key), s.id);
  return s.id;
}

std::uint16_t McapWriter::add_message_type(const MessageType& type) {
  return add_schema(type.name, std::string(mcap::kJsonSchemaEncoding), recorded_schema(type).dump());
}

std::uint16_t McapWriter::add_channel(const std::string& topic, const std::string& message_encoding,
                                      std::uint16_t schema_id, const std::map<std::string, std::string>& metadata) {
  Impl& im = *impl_;
  std::lock_guard lock(im.mu);
  im.check_usable();
  if (schema_id != 0 && schema_id > im.schemas.size())
    throw std::invalid_argument("MCAP file '" + im.path + "': channel '" + topic + "' refers to unknown schema " +
                                std::to_string(schema_id));
  if (im.channels.size() >= 0xFFFF) throw std::runtime_error("MCAP file '" + im.path + "': more than 65535 channels");
  McapChannel ch{static_cast<std::uint16_t>(im.channels.size() + 1), schema_id, topic, message_encoding, metadata};
  put_record(im.chunk, mcap::Opcode::kChannel, channel_content(ch));
  im.channels.push_back(std::move(ch));
  im.next_sequence.push_back(0);
  im.channel_counts.push_back(0);
  return im.channels.back().id;
}

std::uint16_t McapWriter::add_packet_channel(const std::string& topic, const MessageType& type,
                                             const std::string& port_type) {
  const std::uint16_t schema = add_message_type(type);
  return add_channel(topic, std::string(mcap::kJsonEncoding), schema,
                     {{std::string(mcap::kChannelTypeKey), port_type.empty() ? type.name : port_type}});
}

void McapWriter::write_message(std::uint16_t channel_id, std::uint64_t log_time, std::uint64_t publish_time,
                               std::string_view data) {
  Impl& im = *impl_;
  std::lock_guard lock(im.mu);
  im.check_usable();
  if (channel_id == 0 || channel_id > im.channels.size())
    throw std::invalid_argument("MCAP file '" + im.path + "': message on unknown channel " + std::to_string(channel_id));
  const std::size_t ci = channel_id - 1u;
  const bool was_empty_of_messages = !im.chunk_first_message_at.has_value();
  const std::uint64_t record_offset = im.chunk.size();
  put_u8(im.chunk, static_cast<std::uint8_t>(mcap::Opcode::kMessage));
  put_u64(im.chunk, 2 + 4 + 8 + 8 + data.size());
  put_u16(im.chunk, channel_id);
  put_u32(im.chunk, im.next_sequence[ci]++);
  put_u64(im.chunk, log_time);
  put_u64(im.chunk, publish_time);
  im.chunk.append(data);
  im.chunk_entries[channel_id].emplace_back(log_time, record_offset);

  if (im.chunk_messages == 0) {
    im.chunk_start = im.chunk_end = log_time;
  } else {
    im.chunk_start = std::min(im.chunk_start, log_time);
    im.chunk_end = std::max(im.chunk_end, log_time);
  }
  if (im.messages == 0) {
    im.first_time = im.last_time = log_time;
  } else {
    im.first_time = std::min(im.first_time, log_time);
    im.last_time = std::max(im.last_time, log_time);
  }
  ++im.chunk_messages;
  ++im.messages;
  ++im.channel_counts[ci];

  const auto now = Clock::now();
  if (was_empty_of_messages) im.chunk_first_message_at = now;
  if (im.chunk_due(now)) {
    im.close_chunk();
  } else if (was_empty_of_messages && im.flusher.joinable()) {
    im.cv.notify_all();  // the flusher now has a deadline to watch
  }
}

void McapWriter::write_packet(std::uint16_t channel_id, const Packet& packet, std::uint64_t log_time,
                              std::uint64_t publish_time) {
  if (packet.empty() || packet.type == nullptr) throw std::invalid_argument("McapWriter::write_packet: empty packet");
  write_message(channel_id, log_time, publish_time, encode_recorded_json(packet));
}

void McapWriter::write_metadata(const std::string& name, const std::map<std::string, std::string>& entries) {
  Impl& im = *impl_;
  std::lock_guard lock(im.mu);
  im.check_usable();
  std::string content;
  put_string(content, name);
  put_string_map(content, entries);
  im.close_chunk();
  const std::uint64_t at = im.offset;
  im.write_outside_chunk(mcap::Opcode::kMetadata, content);
  im.metadata_indexes.push_back({at, im.offset - at, name});
}

void McapWriter::write_attachment(const McapAttachment& a) {
  Impl& im = *impl_;
  std::lock_guard lock(im.mu);
  im.check_usable();
  std::string content;
  put_u64(content, a.log_time);
  put_u64(content, a.create_time);
  put_string(content, a.name);
  put_string(content, a.media_type);
  put_u64(content, a.data.size());  // uint64 length-prefixed bytes
  content.append(a.data);
  put_u32(content, mcap::crc32(content));  // CRC of the preceding fields
  im.close_chunk();
  const std::uint64_t at = im.offset;
  im.write_outside_chunk(mcap::Opcode::kAttachment, content);
  im.attachment_indexes.push_back({at, im.offset - at, a.log_time, a.create_time, a.data.size(), a.name, a.media_type});
}

void McapWriter::flush() {
  Impl& im = *impl_;
  std::lock_guard lock(im.mu);
  im.check_usable();
  im.close_chunk();
}

void McapWriter::close() {
  Impl& im = *impl_;
  {
    std::lock_guard lock(im.mu);
    if (im.fd < 0) return;
    im.stop_flusher = true;
  }
  im.cv.notify_all();
  if (im.flusher.joinable()) im.flusher.join();
  std::lock_guard lock(im.mu);
  std::string error = im.failure;
  if (error.empty()) {
    try {
      im.finish_file();
    } catch (const std::exception& e) {
      error = e.what();
    }
  }
  if (::close(im.fd) != 0 && error.empty()) error = "MCAP file '" + im.path + "': close failed: " + errno_text();
  im.fd = -1;
  if (!error.empty()) throw std::runtime_error(error);
}

McapWriterStats McapWriter::stats() const {
  const Impl& im = *impl_;
  std::lock_guard lock(im.mu);
  McapWriterStats s;
  s.messages = im.messages;
  s.messages_durable = im.messages_durable;
  s.chunks = im.chunk_indexes.size();
  s.bytes = im.offset;
  s.chunk_uncompressed_bytes = im.chunk_uncompressed_bytes;
  s.chunk_compressed_bytes = im.chunk_compressed_bytes;
  s.channels = static_cast<std::uint16_t>(im.channels.size());
  s.schemas = static_cast<std::uint16_t>(im.schemas.size());
  return s;
}

}  // namespace topspin
