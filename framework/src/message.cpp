#include "topspin/message.h"

#include <stdexcept>

namespace topspin {

MessageRegistry& MessageRegistry::global() {
  static MessageRegistry registry;
  return registry;
}

namespace {
thread_local std::string registering_origin;

std::string origin_or_default(const std::string& origin) {
  return origin.empty() ? "the topspin core or a type first used at run time" : origin;
}

// The schema without its prose: a reworded doc string is not a different struct.
Json structural(const Json& schema) {
  if (schema.is_object()) {
    Json out = Json::object();
    for (auto it = schema.begin(); it != schema.end(); ++it)
      if (it.key() != "description" && it.key() != "title") out[it.key()] = structural(it.value());
    return out;
  }
  if (schema.is_array()) {
    Json out = Json::array();
    for (const auto& item : schema) out.push_back(structural(item));
    return out;
  }
  return schema;
}
}  // namespace

MessageRegistry::OriginScope::OriginScope(std::string origin) : previous_(std::move(registering_origin)) {
  registering_origin = std::move(origin);
}
MessageRegistry::OriginScope::~OriginScope() { registering_origin = std::move(previous_); }

const MessageType& MessageRegistry::add(MessageType type) {
  std::lock_guard lock(mutex_);
  type.id = type_id_of_name(type.name);
  type.origin = origin_or_default(registering_origin);
  auto it = types_.find(type.id);
  if (it != types_.end()) {
    const MessageType& known = *it->second;
    if (known.name != type.name)
      throw std::logic_error("message type names '" + known.name + "' and '" + type.name +
                             "' have the same 64-bit id");
    const bool same_size = known.size == 0 || type.size == 0 || known.size == type.size;
    if (!same_size || structural(known.schema) != structural(type.schema))
      throw std::logic_error("message type '" + type.name + "' of " + type.origin +
                             " is not the one registered by " + known.origin + " (" +
                             (same_size ? "their fields differ" : "their sizes differ: " +
                                              std::to_string(type.size) + " and " + std::to_string(known.size) + " bytes") +
                             "): rebuild both against the same message headers");
    return known;
  }
  auto owned = std::make_unique<MessageType>(std::move(type));
  const MessageType& ref = *owned;
  types_.emplace(ref.id, std::move(owned));
  return ref;
}

const MessageType* MessageRegistry::find(std::string_view name) const { return find(type_id_of_name(name)); }

const MessageType* MessageRegistry::find(std::uint64_t id) const {
  std::lock_guard lock(mutex_);
  auto it = types_.find(id);
  return it == types_.end() ? nullptr : it->second.get();
}

std::vector<const MessageType*> MessageRegistry::all() const {
  std::lock_guard lock(mutex_);
  std::vector<const MessageType*> out;
  for (const auto& [id, t] : types_) out.push_back(t.get());
  return out;
}

void Packet::throw_type_mismatch(std::string_view wanted) const {
  throw std::logic_error("packet holds '" + (type ? type->name : std::string("nothing")) + "', not '" +
                         std::string(wanted) + "'");
}

Json FieldCodec<Bundle>::to_json(const Bundle& b) {
  Json items = Json::array();
  for (const Packet& p : b.items) {
    items.push_back({{"type", p.type ? p.type->name : ""},
                     {"stamp", p.stamp.ns},
                     {"data", p.type ? p.type->to_json(p.payload.get()) : Json(nullptr)}});
  }
  return {{"sources", b.sources}, {"items", items}};
}

void FieldCodec<Bundle>::from_json(const Json& j, Bundle& b, const std::string& path) {
  if (!j.is_object()) throw DecodeError(path, "expected an object");
  FieldCodec<std::vector<std::string>>::from_json(j.value("sources", Json::array()), b.sources,
                                                  detail::join_path(path, "sources"));
  auto items = j.find("items");
  if (items == j.end() || !items->is_array()) throw DecodeError(detail::join_path(path, "items"), "expected an array");
  if (items->size() != b.sources.size())
    throw DecodeError(path, "sources and items differ in length");
  b.items.clear();
  for (std::size_t i = 0; i < items->size(); ++i) {
    const std::string item_path = detail::index_path(detail::join_path(path, "items"), i);
    const Json& item = (*items)[i];
    if (!item.is_object() || !item.contains("type") || !item["type"].is_string() || !item.contains("stamp") ||
        !item["stamp"].is_number_integer() || !item.contains("data"))
      throw DecodeError(item_path, "expected {type, stamp, data}");
    const MessageType* type = MessageRegistry::global().find(item["type"].get<std::string>());
    if (!type) throw DecodeError(item_path, "unknown message type '" + item["type"].get<std::string>() + "'");
    Packet p;
    p.stamp = Time{item["stamp"].get<std::int64_t>()};
    p.type = type;
    try {
      p.payload = type->from_json(item["data"]);
    } catch (const DecodeError& e) {
      throw DecodeError(item_path + ".data", e.what());
    }
    b.items.push_back(std::move(p));
  }
}

Json FieldCodec<Bundle>::schema() {
  return {{"type", "object"},
          {"properties",
           {{"sources", {{"type", "array"}, {"items", {{"type", "string"}}}}},
            {"items",
             {{"type", "array"},
              {"items",
               {{"type", "object"},
                {"properties",
                 {{"type", {{"type", "string"}}}, {"stamp", {{"type", "integer"}}}, {"data", Json::object()}}},
                {"required", {"type", "stamp", "data"}}}}}}}},
          {"required", {"sources", "items"}}};
}

void FieldCodec<Bundle>::csv_columns(const std::string& prefix, std::vector<std::string>& out) {
  out.push_back(detail::join_path(prefix, "sources"));
  out.push_back(detail::join_path(prefix, "items"));
}

void FieldCodec<Bundle>::csv_values(const Bundle& b, std::vector<std::string>& out) {
  std::string sources;
  for (const auto& s : b.sources) sources += (sources.empty() ? "" : ";") + s;
  out.push_back(sources);
  out.push_back(to_json(b)["items"].dump());
}

}  // namespace topspin
