// Parts of the MCAP support shared by writer and reader: CRC-32, names, packet JSON.
#include <array>
#include <bit>
#include <cstring>
#include <stdexcept>
#include <string>

#include "topspin/mcap.h"

namespace topspin {
namespace mcap {

namespace {
// Slicing-by-8 tables for the reflected CRC-32 polynomial 0xEDB88320 (the zlib / PNG / MCAP CRC).
struct CrcTables {
  std::array<std::array<std::uint32_t, 256>, 8> t{};
  constexpr CrcTables() {
    for (std::uint32_t i = 0; i < 256; ++i) {
      std::uint32_t c = i;
      for (int k = 0; k < 8; ++k) c = (c & 1u) ? (0xEDB88320u ^ (c >> 1)) : (c >> 1);
      t[0][i] = c;
    }
    for (std::uint32_t i = 0; i < 256; ++i)
      for (int s = 1; s < 8; ++s) t[s][i] = (t[s - 1][i] >> 8) ^ t[0][t[s - 1][i] & 0xFFu];
  }
};
constexpr CrcTables kCrc{};
}  // namespace

std::uint32_t crc32_update(std::uint32_t crc, const void* data, std::size_t size) {
  const auto* p = static_cast<const unsigned char*>(data);
  std::uint32_t c = ~crc;
  while (size >= 8) {
    std::uint32_t lo, hi;
    std::memcpy(&lo, p, 4);
    std::memcpy(&hi, p + 4, 4);
    if constexpr (std::endian::native == std::endian::big) {
      lo = __builtin_bswap32(lo);
      hi = __builtin_bswap32(hi);
    }
    lo ^= c;
    c = kCrc.t[7][lo & 0xFF] ^ kCrc.t[6][(lo >> 8) & 0xFF] ^ kCrc.t[5][(lo >> 16) & 0xFF] ^ kCrc.t[4][lo >> 24] ^
        kCrc.t[3][hi & 0xFF] ^ kCrc.t[2][(hi >> 8) & 0xFF] ^ kCrc.t[1][(hi >> 16) & 0xFF] ^ kCrc.t[0][hi >> 24];
    p += 8;
    size -= 8;
  }
  while (size--) c = kCrc.t[0][(c ^ *p++) & 0xFF] ^ (c >> 8);
  return ~c;
}

std::string_view opcode_name(std::uint8_t opcode) {
  switch (opcode) {
    case 0x01: return "Header";
    case 0x02: return "Footer";
    case 0x03: return "Schema";
    case 0x04: return "Channel";
    case 0x05: return "Message";
    case 0x06: return "Chunk";
    case 0x07: return "MessageIndex";
    case 0x08: return "ChunkIndex";
    case 0x09: return "Attachment";
    case 0x0A: return "AttachmentIndex";
    case 0x0B: return "Statistics";
    case 0x0C: return "Metadata";
    case 0x0D: return "MetadataIndex";
    case 0x0E: return "SummaryOffset";
    case 0x0F: return "DataEnd";
    default: break;
  }
  static const std::array<std::string, 256> unknown = [] {
    std::array<std::string, 256> names;
    static const char* hex = "0123456789ABCDEF";
    for (int i = 0; i < 256; ++i) names[i] = std::string("Unknown(0x") + hex[i >> 4] + hex[i & 15] + ")";
    return names;
  }();
  return unknown[opcode];
}

}  // namespace mcap

std::string_view to_string(McapReadStatus s) {
  switch (s) {
    case McapReadStatus::kComplete: return "complete";
    case McapReadStatus::kTruncated: return "truncated";
    case McapReadStatus::kCorrupt: return "corrupt";
    case McapReadStatus::kUnsupported: return "unsupported";
    case McapReadStatus::kNotMcap: return "not an MCAP file";
  }
  return "?";
}

std::string_view compression_record_name(McapCompression c) {
  switch (c) {
    case McapCompression::kNone: return "";
    case McapCompression::kZstd: return "zstd";
    case McapCompression::kLz4: return "lz4";
  }
  return "";
}

std::string_view to_string(McapCompression c) {
  return c == McapCompression::kNone ? std::string_view("none") : compression_record_name(c);
}

std::optional<McapCompression> parse_compression(std::string_view text) {
  if (text == "none" || text.empty()) return McapCompression::kNone;
  if (text == "zstd") return McapCompression::kZstd;
  if (text == "lz4") return McapCompression::kLz4;
  return std::nullopt;
}

std::string encode_packet_json(const Packet& packet) {
  if (packet.type == nullptr || packet.payload == nullptr)
    throw std::invalid_argument("cannot encode an empty packet as JSON");
  return packet.type->to_json(packet.payload.get()).dump(-1, ' ', false, Json::error_handler_t::replace);
}

std::string encode_recorded_json(const Packet& packet) {
  if (packet.type == nullptr || packet.payload == nullptr)
    throw std::invalid_argument("cannot encode an empty packet as JSON");
  Json j = packet.type->to_json(packet.payload.get());
  const std::string key(mcap::kStampKey);
  if (!j.is_object())
    throw std::invalid_argument("message type '" + packet.type->name + "' does not encode as a JSON object");
  if (j.contains(key))
    throw std::invalid_argument("message type '" + packet.type->name + "' has a field '" + key +
                                "', which the recorded stamp would overwrite");
  j[key] = packet.stamp.ns;
  return j.dump(-1, ' ', false, Json::error_handler_t::replace);
}

Json recorded_schema(const MessageType& type) {
  Json s = type.schema;
  const std::string key(mcap::kStampKey);
  if (!s.is_object()) s = Json::object();
  Json& props = s["properties"];
  if (!props.is_object()) props = Json::object();
  if (props.contains(key))
    throw std::invalid_argument("message type '" + type.name + "' has a field '" + key +
                                "', which the recorded stamp would overwrite");
  props[key] = {{"type", "integer"},
                {"description", "ns, run clock: the time the data refers to (the packet stamp)"}};
  Json& req = s["required"];
  if (!req.is_array()) req = Json::array();
  req.push_back(key);
  return s;
}

}  // namespace topspin
