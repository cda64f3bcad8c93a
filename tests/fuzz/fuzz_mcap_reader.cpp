// libFuzzer target for McapReader: any bytes must give a status, never a crash, an out-of-bounds
// read, an unbounded allocation or an exception; decoding may only fail with std::runtime_error.
// Chunks may be compressed (zstd, lz4): damaged frames, lying sizes and decompression bombs go
// through the same decoders (the seed corpus holds compressed files to mutate).
// Both read paths run (via the summary, and scanning). Invariants checked on every input:
//   * the messages served equal message_count();
//   * a complete file's Statistics agree with the messages served;
//   * every served message is on a known channel.
// Built by tests/fuzz/framework_mcap.cmake; the same entry point runs every file of
// tests/fuzz/regressions/fuzz_mcap_reader/ and the seed corpus in framework_mcap_test.
#include <cstdint>
#include <cstdlib>
#include <string>

#include "topspin/mcap.h"

namespace {
void check(bool ok) {
  if (!ok) std::abort();
}

void run(const std::string& bytes, bool use_summary) {
  topspin::McapReaderOptions options;
  options.use_summary = use_summary;
  // A small limit keeps a bomb's output (and each run) small; the limit logic is what is tested.
  options.max_chunk_uncompressed_size = 1u << 20;
  topspin::McapReader reader = topspin::McapReader::from_bytes(bytes, options);
  check(!reader.status_text().empty());
  check(reader.stop_offset() <= reader.file_size());
  std::uint64_t served = 0;
  reader.for_each_message([&](const topspin::McapMessage& m) {
    ++served;
    check(reader.channels().count(m.channel_id) == 1);
    try {
      (void)reader.decode(m);
    } catch (const std::runtime_error&) {
      // Content that does not decode is reported, not fatal.
    }
  });
  check(served == reader.message_count());
  if (reader.status() == topspin::McapReadStatus::kComplete && reader.statistics())
    check(reader.statistics()->message_count == served);
  for (const auto& [id, ch] : reader.channels()) {
    (void)reader.port_type_of(ch);
    (void)reader.message_type_of(ch);
  }
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string bytes(reinterpret_cast<const char*>(data), size);
  run(bytes, true);
  run(bytes, false);
  return 0;
}
