// Messages and packets.
//
// A message is an immutable value of a registered message type (a struct described with
// `fields`, see reflect.h). Between nodes it travels inside a Packet: a timestamp (the time the
// data refers to), its type, and a shared pointer to the const payload. Handing a packet on
// copies one pointer; pixels and other large payloads are never copied between nodes.
//
// Message types are registered by name in the process-wide MessageRegistry. Plugins register
// their own types with PluginRegistry::add_message<T>() (see plugin.h); a type that is used on
// a port is registered automatically.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <vector>

#include "topspin/reflect.h"
#include "topspin/time.h"

namespace topspin {

// 64-bit FNV-1a of a type name: the identity of a message type across shared objects.
constexpr std::uint64_t type_id_of_name(std::string_view name) {
  std::uint64_t h = 14695981039346656037ull;
  for (char c : name) {
    h ^= static_cast<unsigned char>(c);
    h *= 1099511628211ull;
  }
  return h;
}

// Everything the runtime needs to know about one message type, type-erased.
struct MessageType {
  std::string name;  // "topspin.BallState"
  std::string doc;
  std::uint64_t id = 0;
  Json schema;  // JSON Schema of the JSON encoding (embedded in MCAP files)
  std::function<Json(const void*)> to_json;
  std::function<std::shared_ptr<const void>(const Json&)> from_json;  // throws DecodeError
  std::function<std::vector<std::string>()> csv_header;
  std::function<void(const void*, std::vector<std::string>&)> csv_row;
  std::size_t size = 0;  // sizeof the C++ struct: a layout change the schema cannot show
  // Who registered it first ("plugin 'sim' (/path/libtopspin-sim.so)"), for error messages.
  std::string origin;
};

class MessageRegistry {
 public:
  static MessageRegistry& global();
  // Registers `type` unless a type of that name exists; returns the registered entry either way.
  // Every plugin that uses a type carries its own copy of the struct (and a packet's payload is
  // cast, not converted), so a second registration must describe the same struct: a different
  // schema or size throws std::logic_error naming both origins, instead of undefined behaviour
  // when a plugin built against an older message header meets a newer one.
  const MessageType& add(MessageType type);
  const MessageType* find(std::string_view name) const;
  const MessageType* find(std::uint64_t id) const;
  std::vector<const MessageType*> all() const;

  // While alive, registrations on this thread are attributed to `origin` (the plugin loader
  // names the plugin being registered); otherwise the origin is "the topspin core or a type
  // first used at run time".
  class OriginScope {
   public:
    explicit OriginScope(std::string origin);
    ~OriginScope();
    OriginScope(const OriginScope&) = delete;
    OriginScope& operator=(const OriginScope&) = delete;

   private:
    std::string previous_;
  };

 private:
  mutable std::mutex mutex_;
  std::map<std::uint64_t, std::unique_ptr<MessageType>> types_;
};

template <class T>
MessageType describe_message_type() {
  MessageType t;
  t.name = std::string(T::kTypeName);
  if constexpr (requires { T::kDoc; }) t.doc = std::string(T::kDoc);
  t.id = type_id_of_name(T::kTypeName);
  t.size = sizeof(T);
  t.schema = FieldCodec<T>::schema();
  t.schema["$schema"] = "https://json-schema.org/draft/2020-12/schema";
  t.schema["title"] = t.name;
  if (!t.doc.empty()) t.schema["description"] = t.doc;
  t.to_json = [](const void* p) { return FieldCodec<T>::to_json(*static_cast<const T*>(p)); };
  t.from_json = [](const Json& j) -> std::shared_ptr<const void> {
    auto value = std::make_shared<T>();
    FieldCodec<T>::from_json(j, *value, "");
    return value;
  };
  t.csv_header = [] {
    std::vector<std::string> cols;
    FieldCodec<T>::csv_columns("", cols);
    return cols;
  };
  t.csv_row = [](const void* p, std::vector<std::string>& out) {
    FieldCodec<T>::csv_values(*static_cast<const T*>(p), out);
  };
  return t;
}

// The registered entry for T (registering T on first use).
template <class T>
const MessageType& message_type() {
  static const MessageType* cached = &MessageRegistry::global().add(describe_message_type<T>());
  return *cached;
}

struct Packet {
  Time stamp;                          // the time the data refers to (e.g. exposure time)
  const MessageType* type = nullptr;
  std::shared_ptr<const void> payload;

  bool empty() const { return payload == nullptr; }
  template <class T>
  bool holds() const {
    return type != nullptr && type->id == type_id_of_name(T::kTypeName);
  }
  // The payload as T; throws std::logic_error when the packet holds another type.
  template <class T>
  const T& get() const {
    if (!holds<T>()) throw_type_mismatch(T::kTypeName);
    return *static_cast<const T*>(payload.get());
  }
  template <class T>
  std::shared_ptr<const T> share() const {
    get<T>();
    return std::static_pointer_cast<const T>(payload);
  }

 private:
  [[noreturn]] void throw_type_mismatch(std::string_view wanted) const;
};

template <class T>
Packet make_packet(Time stamp, std::shared_ptr<const T> payload) {
  return Packet{stamp, &message_type<T>(), std::move(payload)};
}
template <class T>
Packet make_packet(Time stamp, T value) {
  return make_packet<T>(stamp, std::make_shared<const T>(std::move(value)));
}

// Framework message types that carry no domain knowledge.

// A number or an event with a label; for ticks, counters, metrics and triggers.
struct Scalar {
  static constexpr std::string_view kTypeName = "topspin.Scalar";
  static constexpr std::string_view kDoc = "A labelled number (tick, count, metric, event).";
  double value = 0;
  std::string label;
  template <class Self, class V>
  static void fields(Self& s, V& v) {
    v("value", s.value);
    v("label", s.label);
  }
};

// A named event with a free-text detail (phase changes, faults, markers).
struct Event {
  static constexpr std::string_view kTypeName = "topspin.Event";
  static constexpr std::string_view kDoc = "A named event with a detail text.";
  std::string name;
  std::string detail;
  template <class Self, class V>
  static void fields(Self& s, V& v) {
    v("name", s.name);
    v("detail", s.detail);
  }
};

// Packets from several inputs grouped by time (the output of core/Synchronizer). Port type
// "topspin.Bundle[T]": every item holds a T. `sources` names the input each item came from.
struct Bundle {
  static constexpr std::string_view kTypeName = "topspin.Bundle";
  static constexpr std::string_view kDoc = "Messages of several inputs within a time tolerance.";
  std::vector<std::string> sources;
  std::vector<Packet> items;
  template <class T>
  std::vector<std::pair<std::string, std::shared_ptr<const T>>> typed() const {
    std::vector<std::pair<std::string, std::shared_ptr<const T>>> out;
    for (std::size_t i = 0; i < items.size(); ++i) out.emplace_back(sources[i], items[i].template share<T>());
    return out;
  }
};

// The port type string of a bundle of T.
inline std::string bundle_type_name(std::string_view item_type) {
  return "topspin.Bundle[" + std::string(item_type) + "]";
}

// Bundles encode each item with its own type: {"sources": [..], "items": [{"type", "stamp", "data"}]}.
template <>
struct FieldCodec<Bundle> {
  static Json to_json(const Bundle& b);
  static void from_json(const Json& j, Bundle& b, const std::string& path);
  static Json schema();
  static void csv_columns(const std::string& prefix, std::vector<std::string>& out);
  static void csv_values(const Bundle& b, std::vector<std::string>& out);
};

}  // namespace topspin
