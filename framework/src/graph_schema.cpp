// The keys of the graph file format and its JSON Schema (draft 2020-12).
#include "graph_schema.h"

#include <limits>

#include "topspin/graph.h"

namespace topspin {
namespace graph_detail {

const std::vector<std::string>& top_level_keys() {
  static const std::vector<std::string> k = {"extends", "include", "settings", "nodes", "edges"};
  return k;
}
const std::vector<std::string>& fragment_keys() {
  static const std::vector<std::string> k = {"include", "nodes", "edges"};
  return k;
}
const std::vector<std::string>& settings_keys() {
  static const std::vector<std::string> k = {"clock", "seed", "duration", "plugin_path", "log_level"};
  return k;
}
const std::vector<std::string>& node_keys() {
  static const std::vector<std::string> k = {"type", "params", "doc"};
  return k;
}
const std::vector<std::string>& edge_keys() {
  static const std::vector<std::string> k = {"from", "to", "queue", "policy", "delay", "name", "remove"};
  return k;
}
const std::vector<std::string>& clock_names() {
  static const std::vector<std::string> k = {"virtual", "realtime"};
  return k;
}
const std::vector<std::string>& policy_names() {
  static const std::vector<std::string> k = {"drop_oldest", "block", "fail"};
  return k;
}
const std::vector<std::string>& log_level_names() {
  static const std::vector<std::string> k = {"trace", "debug", "info", "warn", "error", "off"};
  return k;
}

namespace {
bool name_start(char c) { return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || c == '_'; }
bool name_rest(char c) { return name_start(c) || (c >= '0' && c <= '9') || c == '-'; }
}  // namespace

bool valid_node_name(std::string_view name) {
  if (name.empty() || !name_start(name[0])) return false;
  for (char c : name.substr(1))
    if (!name_rest(c)) return false;
  return true;
}

bool valid_edge_name(std::string_view name) {
  if (name.empty() || !name_start(name[0])) return false;
  for (char c : name.substr(1))
    if (!name_rest(c) && c != '.') return false;
  return true;
}

}  // namespace graph_detail

namespace {
Json with_description(Json j, const char* text) {
  j["description"] = text;
  return j;
}
}  // namespace

Json graph_file_schema() {
  using namespace graph_detail;
  const std::string node_name = "^[A-Za-z_][A-Za-z0-9_-]*$";
  const std::string endpoint = "^[A-Za-z_][A-Za-z0-9_-]*\\..+$";
  const Json file_list = {{"oneOf",
                           {{{"type", "string"}},
                            {{"type", "array"}, {"items", {{"type", "string"}, {"minLength", 1}}}},
                            {{"type", "null"}}}}};

  Json settings = {
      {"type", {"object", "null"}},
      {"description",
       "How the graph runs. In an extending file each setting overrides the base's; ~ restores the default. "
       "Any other key is a shared parameter group of the graph's node types (settings.table: {net_height: 0}), "
       "checked by the validator against the types that declare it."},
      {"additionalProperties", {{"type", {"object", "null"}}}},
      {"properties",
       {{"clock",
         {{"enum", {"virtual", "realtime", nullptr}},
          {"default", "virtual"},
          {"description",
           "virtual: discrete-event time, as fast as possible, deterministic; realtime: the monotonic clock."}}},
        {"seed",
         {{"type", {"integer", "null"}},
          {"minimum", 0},
          {"maximum", std::numeric_limits<std::uint64_t>::max()},
          {"default", 0},
          {"description", "The graph seed; every node derives its own seed from it and its name."}}},
        {"duration",
         {{"type", {"number", "null"}},
          {"exclusiveMinimum", 0},
          {"maximum", kMaxSeconds},
          {"description", "Run length in seconds; omitted: until every source has finished."}}},
        {"plugin_path", with_description(file_list,
                                         "Folders searched for plugins after the build's plugin folder and "
                                         "TOPSPIN_PLUGIN_PATH; relative to this file.")},
        {"log_level",
         {{"enum", {"trace", "debug", "info", "warn", "error", "off", nullptr}},
          {"default", "info"},
          {"description", "Level of every node's logger."}}}}}};

  Json node = {
      {"type", "object"},
      {"description", "One node. In an extending file only the keys given override the base's node (params merge)."},
      {"additionalProperties", false},
      {"properties",
       {{"type",
         {{"type", "string"},
          {"pattern", "^[^/]+/.+$"},
          {"description", "The node type, plugin/Type (see `topspin plugins`)."}}},
        {"params",
         {{"type", {"object", "null"}},
          {"description", "Parameter values, checked against the type's parameter schema (`topspin describe TYPE`)."},
          {"additionalProperties", {{"type", {"boolean", "integer", "number", "string", "array", "null"}}}}}},
        {"doc", {{"type", {"string", "null"}}, {"description", "Free text; ignored by the runtime."}}}}}};

  Json edge = {
      {"type", "object"},
      {"description", "A connection from an output port to an input port."},
      {"additionalProperties", false},
      {"required", {"from", "to"}},
      {"properties",
       {{"from", {{"type", "string"}, {"pattern", endpoint}, {"description", "node.port of an output."}}},
        {"to", {{"type", "string"}, {"pattern", endpoint}, {"description", "node.port of an input."}}},
        {"queue",
         {{"type", "integer"},
          {"minimum", 1},
          {"maximum", kMaxQueue},
          {"default", kDefaultQueue},
          {"description", "Real time: capacity of the edge's queue, in messages."}}},
        {"policy",
         {{"enum", {"drop_oldest", "block", "fail"}},
          {"default", "block"},
          {"description",
           "Real time: what a full queue does (drop its oldest message, block the publisher, fail the run)."}}},
        {"delay",
         {{"type", "number"},
          {"minimum", 0},
          {"maximum", kMaxSeconds},
          {"default", 0},
          {"description", "Delivery delay in seconds; every cycle of the graph needs an edge with a delay > 0."}}},
        {"name",
         {{"type", "string"},
          {"pattern", "^[A-Za-z_][A-Za-z0-9_.-]*$"},
          {"description", "Optional; an extending file replaces (or removes) the base's edge of the same name."}}},
        {"remove", {{"const", false}, {"description", "Only true in an edge removal."}}}}}};

  Json edge_removal = {{"type", "object"},
                       {"description", "In an extending file: removes the base's edge of this name."},
                       {"additionalProperties", false},
                       {"required", {"name", "remove"}},
                       {"properties",
                        {{"name", {{"type", "string"}, {"description", "The edge to remove."}}},
                         {"remove", {{"const", true}, {"description", "Marks the entry as a removal."}}}}}};

  Json schema = {
      {"$schema", "https://json-schema.org/draft/2020-12/schema"},
      {"$id", "urn:topspin:graph-file"},
      {"title", "topspin graph file"},
      {"description",
       "A dataflow graph: nodes (typed by plugins), edges between their ports, and run settings. "
       "See docs/graph-reference.md."},
      {"type", {"object", "null"}},
      {"additionalProperties", false},
      {"properties",
       {{"extends",
         {{"type", {"string", "null"}},
          {"minLength", 1},
          {"description", "A base graph this file overrides (deep merge, this file wins); relative to this file."}}},
        {"include", with_description(file_list,
                                     "Fragments whose nodes and edges are added (a name defined twice is an "
                                     "error); relative to this file.")},
        {"settings", {{"$ref", "#/$defs/settings"}}},
        {"nodes",
         {{"type", {"object", "null"}},
          {"description", "Node name -> node; a name is [A-Za-z_][A-Za-z0-9_-]*. name: ~ removes the base's node."},
          {"propertyNames", {{"pattern", node_name}}},
          {"additionalProperties",
           {{"oneOf",
             {{{"$ref", "#/$defs/node"}},
              {{"type", "null"}, {"description", "Removes the base's node and its edges."}}}}}}}},
        {"edges",
         {{"type", {"array", "null"}},
          {"description", "Connections, in order."},
          {"items", {{"oneOf", {{{"$ref", "#/$defs/edge"}}, {{"$ref", "#/$defs/edge_removal"}}}}}}}}}},
      {"$defs", {{"settings", settings}, {"node", node}, {"edge", edge}, {"edge_removal", edge_removal}}}};
  return schema;
}

}  // namespace topspin
