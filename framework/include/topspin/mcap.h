// MCAP recordings: topspin's own writer and reader of the MCAP container format.
//
// MCAP (https://mcap.dev/spec, major version "0") is the log format that Foxglove and
// PlotJuggler open. Written from the specification; no third-party MCAP code is used. Chunk
// compression goes through Debian's libzstd (zstd frames) and liblz4 (LZ4 frame format).
//
// McapWriter consumes schemas, channels and messages (topspin packets, encoded as JSON with a
// JSON Schema per message type) and produces a file laid out as
//
//   <magic> <Header profile="x-topspin">
//   <Metadata "topspin.manifest">                  run manifest, written and flushed at open
//   { <Chunk: [Schema] [Channel] Message...> <MessageIndex per channel> }*   one write(2) each
//   [<Attachment>] [<Metadata>]
//   <DataEnd data_section_crc>
//   <Schema>* <Channel>* <Statistics> <ChunkIndex>* [<AttachmentIndex>*] [<MetadataIndex>*]
//   <SummaryOffset per group> <Footer summary_crc> <magic>
//
// Chunks are compressed with zstd (default), lz4 or not at all (McapWriterOptions::compression);
// the reader decompresses all three and checks each chunk's uncompressed size and CRC.
//
// Durability: a chunk is closed and handed to the kernel with write(2) when it reaches
// `chunk_size` bytes and at the latest `flush_interval_s` after its first message (a background
// thread watches the clock, so an idle recorder flushes too). A process killed with SIGKILL
// therefore loses at most the last `flush_interval_s` of data: everything in closed chunks is in
// the kernel's page cache and reaches the disk. (`fsync` additionally survives power loss.)
//
// McapReader reads a complete file through its summary (footer -> summary -> chunk, message,
// metadata and attachment indexes, each cross-checked against the records they point at), and a
// file without a valid footer (the writer was killed) by scanning records from the start up to
// the last complete chunk. It validates every CRC (data section, summary, chunks, attachments),
// never trusts a length field beyond the bytes present, and reports how it stopped through
// status() / status_text(). It never throws on file content; only a file that cannot be opened
// throws. decode() turns a message back into a Packet through the MessageRegistry
// (MessageType::from_json); doubles round-trip bit-exactly.
//
// Parameters that matter: McapWriterOptions::compression, chunk_size and flush_interval_s
// (size, durability versus file overhead). Message encoding "json", schema encoding "jsonschema"
// (Foxglove's convention: a JSON Schema with "type": "object", binary fields as base64 strings
// with "contentEncoding": "base64"). Times follow the spec: log_time is when the message was
// recorded and publish_time when it was published, both uint64 nanoseconds since the Unix epoch
// (the recorder adds the run's start time to run-clock times); the packet stamp, the time the
// data refers to, is the payload's "stamp" member (integer ns, run clock). See docs/recording.md.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "topspin/message.h"
#include "topspin/time.h"

namespace topspin {

namespace mcap {
// 0x89 'M' 'C' 'A' 'P' '0' '\r' '\n': starts and ends every file ('0' is the major version).
inline constexpr std::array<std::uint8_t, 8> kMagic = {0x89, 'M', 'C', 'A', 'P', 0x30, '\r', '\n'};

enum class Opcode : std::uint8_t {
  kHeader = 0x01,
  kFooter = 0x02,
  kSchema = 0x03,
  kChannel = 0x04,
  kMessage = 0x05,
  kChunk = 0x06,
  kMessageIndex = 0x07,
  kChunkIndex = 0x08,
  kAttachment = 0x09,
  kAttachmentIndex = 0x0A,
  kStatistics = 0x0B,
  kMetadata = 0x0C,
  kMetadataIndex = 0x0D,
  kSummaryOffset = 0x0E,
  kDataEnd = 0x0F,
};
std::string_view opcode_name(std::uint8_t opcode);  // "Chunk", "Unknown(0x81)" ...

// The profile topspin writes into the Header ("x-" marks a custom profile, per the spec).
inline constexpr std::string_view kTopspinProfile = "x-topspin";
// Name of the Metadata record that holds the run manifest.
inline constexpr std::string_view kManifestMetadataName = "topspin.manifest";
// Key, in that record, of the whole manifest as one JSON text.
inline constexpr std::string_view kManifestJsonKey = "manifest_json";
// Channel metadata key holding the port type of the recorded output ("topspin.Bundle[T]" for a
// synchroniser's bundles, where the schema is the generic "topspin.Bundle").
inline constexpr std::string_view kChannelTypeKey = "topspin.type";
inline constexpr std::string_view kJsonEncoding = "json";
inline constexpr std::string_view kJsonSchemaEncoding = "jsonschema";
// Member of a recorded message's JSON object that holds the packet stamp (integer ns, run clock),
// next to the payload's own fields; the channel's JSON Schema declares it.
inline constexpr std::string_view kStampKey = "stamp";
// Manifest Metadata entries: the wall-clock time of run time 0 (ns since the Unix epoch), which
// the recorder adds to run-clock times to make log and publish times, and what log_time means.
inline constexpr std::string_view kStartTimeKey = "start_unix_time_ns";
inline constexpr std::string_view kLogTimeKey = "log_time";
inline constexpr std::string_view kLogTimeReception = "reception";

// CRC-32 (ISO-HDLC / zlib: reflected polynomial 0xEDB88320, init and final xor 0xFFFFFFFF), as
// the MCAP spec uses. crc32_update continues a running CRC: start with crc = 0.
std::uint32_t crc32_update(std::uint32_t crc, const void* data, std::size_t size);
inline std::uint32_t crc32(const void* data, std::size_t size) { return crc32_update(0, data, size); }
inline std::uint32_t crc32(std::string_view bytes) { return crc32_update(0, bytes.data(), bytes.size()); }
}  // namespace mcap

// Chunk compression. The Chunk record's compression string is "" (none), "zstd" (one or more
// zstd frames) or "lz4" (one or more LZ4 frames, the lz4frame.h format).
enum class McapCompression { kNone, kZstd, kLz4 };
// "" / "zstd" / "lz4": the text written into Chunk and Chunk Index records.
std::string_view compression_record_name(McapCompression c);
// "none" / "zstd" / "lz4": the parameter spelling.
std::string_view to_string(McapCompression c);
// Parses "none" (or ""), "zstd", "lz4"; nullopt for anything else.
std::optional<McapCompression> parse_compression(std::string_view text);

// ---- records as the reader returns them (and the writer takes them) --------------------------

struct McapSchema {
  std::uint16_t id = 0;   // 1..65535 (0 means "no schema" and is never a real schema)
  std::string name;       // for us: the message type name, "topspin.BallState"
  std::string encoding;   // "jsonschema"
  std::string data;       // the JSON Schema text
};

struct McapChannel {
  std::uint16_t id = 0;
  std::uint16_t schema_id = 0;  // 0: no schema
  std::string topic;            // for us: the publishing output, "est.state"
  std::string message_encoding; // "json"
  std::map<std::string, std::string> metadata;
};

struct McapMessage {
  std::uint16_t channel_id = 0;
  std::uint32_t sequence = 0;      // per channel, 0, 1, 2, ... as written
  std::uint64_t log_time = 0;      // ns since the epoch: when the message was recorded (received)
  std::uint64_t publish_time = 0;  // ns since the epoch: when it was published
  std::string data;                // for "json": UTF-8 JSON text of the message
};

struct McapMetadata {
  std::string name;
  std::map<std::string, std::string> entries;
};

struct McapAttachment {
  std::uint64_t log_time = 0;     // ns
  std::uint64_t create_time = 0;  // ns, 0 when unknown
  std::string name;               // "graph.yaml"
  std::string media_type;         // "text/yaml"
  std::string data;
};

struct McapStatistics {
  std::uint64_t message_count = 0;
  std::uint16_t schema_count = 0;
  std::uint32_t channel_count = 0;
  std::uint32_t attachment_count = 0;
  std::uint32_t metadata_count = 0;
  std::uint32_t chunk_count = 0;
  std::uint64_t message_start_time = 0;  // ns, earliest log_time (0 without messages)
  std::uint64_t message_end_time = 0;    // ns, latest log_time
  std::map<std::uint16_t, std::uint64_t> channel_message_counts;
};

// One chunk as found in the file (through its Chunk Index, or by scanning).
struct McapChunkInfo {
  std::uint64_t offset = 0;              // of the Chunk record (its opcode byte), from file start
  std::uint64_t length = 0;              // of the whole record, opcode and length prefix included
  std::uint64_t message_start_time = 0;  // ns
  std::uint64_t message_end_time = 0;    // ns
  std::uint64_t uncompressed_size = 0;   // bytes of records
  std::uint64_t compressed_size = 0;     // bytes of records as stored (= uncompressed_size for "")
  std::string compression;               // "", "zstd" or "lz4"
  std::uint64_t message_count = 0;
};

// ---- writer ---------------------------------------------------------------------------------

struct McapWriterOptions {
  // Header profile: kTopspinProfile ("x-topspin") or "" (none). Any text is written as given.
  std::string profile = std::string(mcap::kTopspinProfile);

  // Header library text. Empty: "topspin <framework version>".
  std::string library;

  // How chunks are compressed. zstd at level 3 shrinks topspin's JSON several times for a few
  // milliseconds of CPU per MiB; lz4 is faster and compresses less; none writes records as they
  // are (the byte layout tests inspect).
  McapCompression compression = McapCompression::kZstd;
  // zstd level, 1 (fast) .. 19 (small); used with kZstd only.
  int zstd_level = 3;

  // Bytes of uncompressed records at which the open chunk is closed and written. Default 1 MiB.
  // Smaller chunks lose less on a crash and make truncated files finer-grained; each chunk costs
  // about 100 bytes of records plus one Message Index per channel. Must be > 0.
  std::uint64_t chunk_size = 1u << 20;

  // Seconds: a chunk is closed and written (write(2), so it survives SIGKILL) at the latest this
  // long after its first message. Default 0.5 s. 0: every message closes its own chunk.
  // Must be finite and >= 0.
  double flush_interval_s = 0.5;

  // true: a background thread enforces flush_interval_s even when no further message arrives
  // (the recorder of an idle graph). false: the interval is checked only in write_message()
  // and flush() (deterministic tests).
  bool background_flush = true;

  // true: fsync(2) after each chunk and at close, so data also survives power loss. Default
  // false: write(2) is enough for SIGKILL, and fsync costs milliseconds per chunk on most disks.
  bool fsync = false;

  // Called after each chunk (with its message indexes) reached the kernel, with the number of
  // messages now durable and the file size. On the writing thread, which may be the background
  // flusher: keep it short and thread-safe. For tests and progress displays; may be empty.
  std::function<void(std::uint64_t messages_written, std::uint64_t file_bytes)> on_chunk_written;

  // Called just before a chunk is handed to write(2), with the message count it will make
  // durable. Same threading rules as on_chunk_written (the SIGKILL test uses both).
  std::function<void(std::uint64_t messages_after_chunk)> on_chunk_closing;
};

struct McapWriterStats {
  std::uint64_t messages = 0;          // written with write_message (open chunk included)
  std::uint64_t messages_durable = 0;  // in chunks that reached the kernel
  std::uint64_t chunks = 0;
  std::uint64_t bytes = 0;             // file size so far
  std::uint64_t chunk_uncompressed_bytes = 0;  // records of written chunks, before compression
  std::uint64_t chunk_compressed_bytes = 0;    // the same records as stored
  std::uint16_t channels = 0;
  std::uint16_t schemas = 0;
};

// Writes one MCAP file. Thread-safe (a mutex guards every call; the background flusher takes it
// too). Errors (cannot create the file, disk full, a bad id, a closed writer) throw
// std::runtime_error / std::invalid_argument naming the file; the destructor closes the file and
// swallows errors.
class McapWriter {
 public:
  McapWriter();
  McapWriter(const std::string& path, McapWriterOptions options = {});  // opens
  ~McapWriter();
  McapWriter(const McapWriter&) = delete;
  McapWriter& operator=(const McapWriter&) = delete;

  // Creates (truncates) `path` and writes magic and Header. Parent folders are created.
  void open(const std::string& path, McapWriterOptions options = {});
  bool is_open() const;
  const std::string& path() const;

  // A schema; identical (name, encoding, data) triples share one id. Returns the id (>= 1).
  std::uint16_t add_schema(const std::string& name, const std::string& encoding, const std::string& data);
  // The schema of a recorded topspin message type: name = type.name, "jsonschema", and
  // type.schema with the member "stamp" (integer ns) added, as write_packet writes it. Throws
  // std::invalid_argument when the type has a field of that name itself.
  std::uint16_t add_message_type(const MessageType& type);
  // A channel; schema_id 0 or an id from add_schema. Returns the id (1, 2, ...).
  std::uint16_t add_channel(const std::string& topic, const std::string& message_encoding,
                            std::uint16_t schema_id, const std::map<std::string, std::string>& metadata = {});
  // The channel of a topspin output: topic, "json", the type's schema, metadata "topspin.type"
  // = port_type (or the type's name when empty).
  std::uint16_t add_packet_channel(const std::string& topic, const MessageType& type,
                                   const std::string& port_type = {});

  // A message on a channel; sequence numbers are assigned per channel (0, 1, ...). Messages are
  // written in call order: a caller that wants a file in log-time order (streaming readers need
  // no index then) calls in that order, as core/Recorder does.
  void write_message(std::uint16_t channel_id, std::uint64_t log_time, std::uint64_t publish_time,
                     std::string_view data);
  // A packet as JSON, its stamp as the member "stamp" (encode_recorded_json). Throws
  // std::invalid_argument for an empty packet.
  void write_packet(std::uint16_t channel_id, const Packet& packet, std::uint64_t log_time,
                    std::uint64_t publish_time);

  // A Metadata record (written outside chunks and flushed at once, with any open chunk first).
  void write_metadata(const std::string& name, const std::map<std::string, std::string>& entries);
  // An Attachment record (written outside chunks and flushed at once).
  void write_attachment(const McapAttachment& attachment);

  // Closes the open chunk (if it holds anything) and writes it now.
  void flush();
  // Writes the open chunk, Data End, the summary and the footer, and closes the file. Idempotent.
  void close();

  McapWriterStats stats() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// The JSON text of a packet's payload, as written into MCAP messages (invalid UTF-8 in strings is
// replaced by U+FFFD rather than failing).
std::string encode_packet_json(const Packet& packet);
// The JSON text of a packet as recorded: the payload's object with the stamp added as "stamp"
// (integer ns). Throws std::invalid_argument when the payload is not a JSON object or has a
// "stamp" member of its own.
std::string encode_recorded_json(const Packet& packet);
// type.schema with the "stamp" member declared (the schema of encode_recorded_json's output).
Json recorded_schema(const MessageType& type);

// ---- reader ---------------------------------------------------------------------------------

enum class McapReadStatus {
  kComplete,   // footer, summary and data agree; every CRC matched; every message is readable
  kTruncated,  // no valid footer (writer killed or still writing): read by scanning up to the
               // last complete record; messages of an incomplete chunk are not returned
  kCorrupt,    // a CRC mismatch, a malformed record or an inconsistent index: what could be
               // read intact is returned, problems() lists the rest
  kUnsupported,  // well-formed, but a chunk uses a compression other than zstd and lz4:
                 // those chunks' messages are skipped, everything else is returned
  kNotMcap,    // no MCAP magic and Header at the start: nothing was read
};
std::string_view to_string(McapReadStatus s);

struct McapReaderOptions {
  // Verify the data-section, summary, chunk and attachment CRCs (a CRC of 0 means "not
  // computed" per the spec and is skipped). Default true.
  bool verify_crcs = true;
  // Use the summary when the footer is valid. false: always scan the data section from the
  // start (the truncated-file path), also for complete files.
  bool use_summary = true;
  // A chunk that declares (or decompresses to) more uncompressed bytes than this is refused as
  // corrupt, so a damaged size field or a decompression bomb cannot exhaust memory. Output
  // buffers grow with the bytes actually produced, not with the declared size.
  std::uint64_t max_chunk_uncompressed_size = std::uint64_t{4} << 30;
};

// Opens a file, validates it completely (open() reads the whole file once, twice via the summary:
// the data-section CRC, then the chunks), and then serves its records. Nothing in a file's
// content makes it throw; the status says what was found. Not thread-safe: one reader per thread.
class McapReader {
 public:
  // Throws std::runtime_error when the file cannot be opened or read (naming the path and errno).
  static McapReader open(const std::string& path, McapReaderOptions options = {});
  // Reads from memory (tests, the fuzzer).
  static McapReader from_bytes(std::string bytes, McapReaderOptions options = {});

  McapReader(McapReader&&) noexcept;
  McapReader& operator=(McapReader&&) noexcept;
  ~McapReader();

  McapReadStatus status() const;
  // One sentence on how reading went or stopped: "complete: 3 chunks, 120 messages, read via
  // the summary", "truncated at byte 5120 of 6000: the file ends inside a Chunk record ...".
  const std::string& status_text() const;
  // Every problem found (CRC mismatches, malformed records), in file order.
  const std::vector<std::string>& problems() const;
  bool used_summary() const;
  std::uint64_t file_size() const;
  const std::string& path() const;  // as given to open(); "<memory>" for from_bytes
  // Byte offset where reading of the data section stopped (file size when complete).
  std::uint64_t stop_offset() const;

  const std::string& profile() const;
  const std::string& library() const;
  const std::map<std::uint16_t, McapSchema>& schemas() const;
  const std::map<std::uint16_t, McapChannel>& channels() const;
  const std::vector<McapMetadata>& metadata() const;
  const McapMetadata* find_metadata(std::string_view name) const;
  const std::vector<McapAttachment>& attachments() const;
  // From the summary; for a scanned file, computed from what was read.
  const std::optional<McapStatistics>& statistics() const;
  // The readable chunks, in file order.
  const std::vector<McapChunkInfo>& chunks() const;
  // Readable messages (all messages of readable chunks, plus messages outside chunks).
  std::uint64_t message_count() const;

  // Every readable message in file order (within a chunk, in record order). Re-reads the file;
  // content that changed since open() is skipped and added to problems().
  void for_each_message(const std::function<void(const McapMessage&)>& fn);
  std::vector<McapMessage> read_messages();

  const McapChannel* find_channel(std::string_view topic) const;  // first channel of that topic
  const McapSchema* schema_of(const McapChannel& channel) const;  // nullptr: no schema
  // The topspin message type of a channel: its schema's name, else metadata "topspin.type";
  // nullptr when that type is not registered in this process.
  const MessageType* message_type_of(const McapChannel& channel) const;
  // The port type the channel was recorded from: metadata "topspin.type", else the schema name.
  std::string port_type_of(const McapChannel& channel) const;
  // The message as a Packet: the payload decoded by MessageType::from_json, the stamp from the
  // payload's "stamp" member (integer ns) and, where it has none (files of other writers, older
  // topspin files), log_time.
  // Throws std::runtime_error naming the topic, sequence and field when the channel is not
  // JSON, the type is not registered, or the JSON does not match the type.
  Packet decode(const McapMessage& message) const;

 private:
  struct Impl;
  explicit McapReader(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace topspin
