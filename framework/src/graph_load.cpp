// Phase 1 of graph loading: reading graph files, `extends:` merging, `include:` fragments,
// `--set` overrides and with_fragment(). See topspin/graph.h and docs/graph-reference.md.
//
// Composition of one file F (recursively, with cycle detection on the chain of files):
//   1. its base: the fully composed graph of `extends:` (if any);
//   2. its fragments: each `include:` file's nodes and edges are added; a name that already
//      exists is an error (fragments add, they never redefine);
//   3. its own content, merged over the result: settings and node bodies merge key by key (F
//      wins), `name: ~` removes a node and every edge touching it, a named edge replaces the
//      base's edge of that name, `{name: x, remove: true}` removes it. A node or edge that F
//      defines and one of F's own fragments also defines is an error.
// Overrides are then merged like a last extending file holding one value each; `--set @FILE`
// merges a whole file (an overlay: include, settings, nodes, edges, no extends) the same way.
#include <fmt/format.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <map>
#include <set>

#include "graph_document.h"
#include "graph_schema.h"

namespace topspin {

using namespace graph_detail;
namespace fs = std::filesystem;

GraphDocument::NodeEntry* GraphDocument::find_node(std::string_view name) {
  for (auto& n : nodes)
    if (n.name == name) return &n;
  return nullptr;
}
const GraphDocument::NodeEntry* GraphDocument::find_node(std::string_view name) const {
  for (const auto& n : nodes)
    if (n.name == name) return &n;
  return nullptr;
}

namespace graph_detail {
std::optional<std::string> edge_name(const YNode& body) {
  if (!body.is_mapping()) return std::nullopt;
  const YNode* n = body.find("name");
  if (!n || !n->is_scalar()) return std::nullopt;
  return n->text;
}
std::string endpoint_node(const YNode* value) {
  if (!value || !value->is_scalar()) return "";
  return value->text.substr(0, value->text.find('.'));
}
}  // namespace graph_detail

namespace {

enum class Role { kMain, kBase, kFragment };

struct Layer {
  YPtr settings;  // mapping or nullptr
  std::vector<GraphDocument::NodeEntry> nodes;
  std::vector<GraphDocument::EdgeEntry> edges;
};

bool contains(const std::vector<std::string>& v, std::string_view s) {
  for (const auto& x : v)
    if (x == s) return true;
  return false;
}

std::string current_dir() {
  std::error_code ec;
  auto p = fs::current_path(ec);
  return ec ? std::string("/") : p.string();
}

// Deep merge, "over wins": mappings merge key by key, a null value removes the key, anything
// else replaces. The tree is immutable, so the result shares every unchanged subtree.
YPtr merge(const YPtr& base, const YPtr& over) {
  if (!base) return over;
  if (!base->is_mapping() || !over->is_mapping()) return over;
  std::vector<std::pair<YPtr, YPtr>> entries = base->entries;
  for (const auto& entry : over->entries) {
    const YPtr& k = entry.first;
    const YPtr& v = entry.second;
    auto it = std::find_if(entries.begin(), entries.end(), [&](const auto& e) { return e.first->text == k->text; });
    if (v->is_null()) {
      if (it != entries.end()) entries.erase(it);
    } else if (it != entries.end()) {
      *it = {k, merge(it->second, v)};
    } else {
      entries.emplace_back(k, v);
    }
  }
  return make_mapping(std::move(entries), base->loc);
}

bool read_text_file(const fs::path& path, std::string& out, std::string& why) {
  std::error_code ec;
  const auto st = fs::status(path, ec);
  if (ec || !fs::exists(st)) {
    why = ec ? ec.message() : "No such file or directory";
    return false;
  }
  if (fs::is_directory(st)) {
    why = "it is a folder, not a file";
    return false;
  }
  if (!fs::is_regular_file(st)) {
    why = "it is not a regular file";
    return false;
  }
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) {
    why = std::strerror(errno);
    return false;
  }
  out.clear();
  char buf[65536];
  std::size_t n = 0;
  bool ok = true;
  while ((n = std::fread(buf, 1, sizeof(buf), f)) > 0) {
    out.append(buf, n);
    if (out.size() > kMaxFileBytes) {
      why = fmt::format("it is larger than {} MiB", kMaxFileBytes >> 20);
      ok = false;
      break;
    }
  }
  if (ok && std::ferror(f)) {
    why = std::strerror(errno);
    ok = false;
  }
  std::fclose(f);
  return ok;
}

class Loader {
 public:
  explicit Loader(GraphDocument& doc) : doc_(doc) {}

  Diags fatal;
  Diags deferred;

  int add_source(std::string name, std::string dir, std::string canonical, std::string_view text) {
    auto s = std::make_shared<Source>();
    s->name = std::move(name);
    s->dir = std::move(dir);
    s->canonical = std::move(canonical);
    if (!text.empty()) s->lines = split_lines(text);
    doc_.sources.push_back(std::move(s));
    return static_cast<int>(doc_.sources.size()) - 1;
  }

  // "base.yaml:3:5" for messages.
  std::string where(const Loc& loc) const { return to_public(loc, doc_.sources).to_string(); }

  // The top-level file (text given: parse_graph_text).
  Layer compose_top(const fs::path& abs, const std::string& display, const std::string* text) {
    std::string content;
    if (text) {
      content = *text;
      if (content.size() > kMaxFileBytes) {
        const int src = add_source(display, abs.parent_path().string(), canonical(abs), "");
        fatal.error(Loc{src, 0, 0},
                    fmt::format("cannot read {}: it is larger than {} MiB", quote(display), kMaxFileBytes >> 20));
        return {};
      }
    } else {
      std::string why;
      if (!read_text_file(abs, content, why)) {
        const int src = add_source(display, abs.parent_path().string(), canonical(abs), "");
        fatal.error(Loc{src, 0, 0}, fmt::format("cannot read {}: {}", quote(display), why));
        return {};
      }
    }
    return compose_text(abs, display, content, Role::kMain, Loc{});
  }

  // Applies one --set text.
  void apply_override(const std::string& text, Layer& layer);
  // Adds a with_fragment() JSON fragment.
  void apply_json_fragment(const Json& fragment, const std::string& origin, Layer& layer);
  void add_fragment(Layer& out, Layer frag, int tag);

 private:
  static std::string canonical(const fs::path& p) {
    std::error_code ec;
    auto c = fs::weakly_canonical(p, ec);
    return ec ? p.lexically_normal().string() : c.string();
  }

  fs::path resolve(int src, const std::string& written) const {
    fs::path p(written);
    if (p.is_absolute()) return p.lexically_normal();
    return (fs::path(doc_.sources[src]->dir) / p).lexically_normal();
  }
  std::string display_for(int src, const std::string& written) const {
    fs::path p(written);
    if (p.is_absolute()) return p.lexically_normal().string();
    return (fs::path(doc_.sources[src]->name).parent_path() / p).lexically_normal().string();
  }

  Layer compose_file(int from_src, const YNode& written, Role role) {
    if (written.text.empty()) {
      fatal.error(written.loc,
                  fmt::format("{}: the file name is empty", role == Role::kFragment ? "include" : "extends"));
      return {};
    }
    const fs::path abs = resolve(from_src, written.text);
    const std::string display = display_for(from_src, written.text);
    const std::string canon = canonical(abs);
    for (std::size_t i = 0; i < chain_.size(); ++i) {
      if (chain_[i].first == canon) {
        std::string cycle;
        for (std::size_t j = i; j < chain_.size(); ++j) cycle += chain_[j].second + " -> ";
        fatal.error(written.loc,
                    fmt::format("{} cycle: {}{}", role == Role::kFragment ? "include" : "extends", cycle, display));
        return {};
      }
    }
    if (auto it = loaded_.find(canon); it != loaded_.end()) {
      deferred.error(written.loc, fmt::format("{} is already part of this graph (loaded at {}); a file is loaded "
                                              "only once",
                                              quote(display), it->second));
      return {};
    }
    std::string content, why;
    if (!read_text_file(abs, content, why)) {
      fatal.error(written.loc, fmt::format("cannot read {} (resolved to {}): {}", quote(display), abs.string(), why));
      return {};
    }
    return compose_text(abs, display, content, role, written.loc);
  }

  Layer compose_text(const fs::path& abs, const std::string& display, const std::string& content, Role role, Loc from) {
    const std::string canon = canonical(abs);
    const int src = add_source(display, abs.parent_path().string(), canon, content);
    loaded_[canon] = from.source >= 0 ? where(from) : display;
    YPtr root = parse_yaml(content, src, 0, fatal, deferred);
    if (!root) return {};
    chain_.emplace_back(canon, display);
    Layer layer = compose_root(*root, src, role);
    chain_.pop_back();
    return layer;
  }

  Layer compose_root(const YNode& root, int src, Role role);
  // A file's own content (include, settings, nodes, edges) merged over `out`.
  void apply_body(Layer& out, const YNode& root, int src, Role role);
  // `--set @FILE`: FILE's content merged over the composed graph, as if FILE extended it.
  void apply_overlay_file(const std::string& written, const Loc& at, Layer& layer);
  void apply_settings(Layer& out, const YNode& value);
  void apply_nodes(Layer& out, const YNode& value, int tag);
  void apply_edges(Layer& out, const YNode& value, int tag);
  void remove_node(Layer& out, const std::string& name);

  GraphDocument& doc_;
  std::vector<std::pair<std::string, std::string>> chain_;  // (canonical, display) being composed
  std::map<std::string, std::string> loaded_;               // canonical -> where it was loaded
  int next_tag_ = 1;

 public:
  int fresh_tag() { return next_tag_++; }
};

Layer Loader::compose_root(const YNode& root, int src, Role role) {
  Layer out;
  if (root.is_null()) return out;
  if (!root.is_mapping()) {
    fatal.error(root.loc,
                "a graph file is a mapping with the keys extends, include, settings, nodes and edges; "
                "this one is " +
                    describe_value(root));
    return out;
  }
  const auto& allowed = role == Role::kFragment ? fragment_keys() : top_level_keys();
  for (const auto& [k, v] : root.entries) {
    if (!contains(top_level_keys(), k->text)) {
      deferred.error(k->loc, "unknown top-level key " + quote(k->text) + suggest(k->text, allowed));
    } else if (!contains(allowed, k->text)) {
      deferred.error(k->loc, fmt::format("{} is not allowed in an included fragment: a fragment adds nodes and "
                                         "edges (allowed keys: {})",
                                         quote(k->text), join(allowed, ", ")));
    }
  }

  if (role != Role::kFragment) {
    if (const YNode* e = root.find("extends")) {
      if (e->is_scalar())
        out = compose_file(src, *e, Role::kBase);
      else if (!e->is_null())
        fatal.error(e->loc, "extends: expects one file name, not " + describe_value(*e));
    }
  }
  apply_body(out, root, src, role);
  return out;
}

void Loader::apply_body(Layer& out, const YNode& root, int src, Role role) {
  const int tag = fresh_tag();
  if (const YNode* inc = root.find("include")) {
    std::vector<const YNode*> files;
    if (inc->is_scalar()) {
      files.push_back(inc);
    } else if (inc->is_sequence()) {
      for (const auto& item : inc->items) {
        if (item->is_scalar())
          files.push_back(item.get());
        else
          fatal.error(item->loc, "include: expects file names, not " + describe_value(*item));
      }
    } else if (!inc->is_null()) {
      fatal.error(inc->loc, "include: expects a file name or a list of file names, not " + describe_value(*inc));
    }
    for (const YNode* f : files) add_fragment(out, compose_file(src, *f, Role::kFragment), tag);
  }

  if (role != Role::kFragment) {
    if (const YNode* s = root.find("settings")) apply_settings(out, *s);
  }
  if (const YNode* n = root.find("nodes")) apply_nodes(out, *n, tag);
  if (const YNode* e = root.find("edges")) apply_edges(out, *e, tag);
}

void Loader::apply_settings(Layer& out, const YNode& value) {
  if (value.is_null()) return;
  if (!value.is_mapping()) {
    deferred.error(value.loc, "settings: expects a mapping (clock, seed, duration, plugin_path, log_level), not " +
                                  describe_value(value));
    return;
  }
  auto self = std::make_shared<YNode>(value);
  out.settings = merge(out.settings, self);
}

void Loader::add_fragment(Layer& out, Layer frag, int tag) {
  for (auto& node : frag.nodes) {
    auto it = std::find_if(out.nodes.begin(), out.nodes.end(), [&](const auto& n) { return n.name == node.name; });
    if (it != out.nodes.end()) {
      deferred.error(node.key->loc, fmt::format("node {} is defined twice: here and at {} (an included fragment adds "
                                                "nodes; it cannot redefine one)",
                                                quote(node.name), where(it->key->loc)));
      continue;
    }
    node.tag = tag;
    out.nodes.push_back(std::move(node));
  }
  for (auto& edge : frag.edges) {
    if (auto name = edge_name(*edge.body)) {
      auto it =
          std::find_if(out.edges.begin(), out.edges.end(), [&](const auto& e) { return edge_name(*e.body) == name; });
      if (it != out.edges.end()) {
        deferred.error(edge.body->find("name")->loc, fmt::format("edge name {} is used twice: here and at {}",
                                                                 quote(*name), where(it->body->find("name")->loc)));
        continue;
      }
    }
    edge.tag = tag;
    out.edges.push_back(std::move(edge));
  }
}

void Loader::remove_node(Layer& out, const std::string& name) {
  out.nodes.erase(std::remove_if(out.nodes.begin(), out.nodes.end(), [&](const auto& n) { return n.name == name; }),
                  out.nodes.end());
  out.edges.erase(std::remove_if(out.edges.begin(), out.edges.end(),
                                 [&](const auto& e) {
                                   return endpoint_node(e.body->find("from")) == name ||
                                          endpoint_node(e.body->find("to")) == name;
                                 }),
                  out.edges.end());
}

void Loader::apply_nodes(Layer& out, const YNode& value, int tag) {
  if (value.is_null()) return;
  if (!value.is_mapping()) {
    deferred.error(value.loc,
                   "nodes: expects a mapping of node names to nodes ({name: {type: ..., params: ...}}), "
                   "not " +
                       describe_value(value));
    return;
  }
  for (const auto& [k, v] : value.entries) {
    const std::string& name = k->text;
    auto it = std::find_if(out.nodes.begin(), out.nodes.end(), [&](const auto& n) { return n.name == name; });
    if (v->is_null()) {
      if (it == out.nodes.end()) {
        std::vector<std::string> names;
        for (const auto& n : out.nodes) names.push_back(n.name);
        deferred.error(k->loc, fmt::format("{}: ~ removes a node, but the base graph has no node {}{}", name,
                                           quote(name), suggest(name, names)));
      } else {
        remove_node(out, name);
      }
    } else if (v->is_mapping()) {
      if (it == out.nodes.end()) {
        out.nodes.push_back(GraphDocument::NodeEntry{name, k, v, 0});
      } else if (it->tag == tag) {
        deferred.error(k->loc, fmt::format("node {} is defined twice: here and in the included fragment at {}",
                                           quote(name), where(it->key->loc)));
      } else {
        it->body = merge(it->body, v);
      }
    } else {
      deferred.error(v->loc, fmt::format("node {} must be a mapping (type, params, doc), or ~ to remove it; found {}",
                                         quote(name), describe_value(*v)));
    }
  }
}

void Loader::apply_edges(Layer& out, const YNode& value, int tag) {
  if (value.is_null()) return;
  if (!value.is_sequence()) {
    deferred.error(value.loc,
                   "edges: expects a list of edges (- {from: node.port, to: node.port}), not " + describe_value(value));
    return;
  }
  std::map<std::string, Loc> own_names;
  auto names_of = [&] {
    std::vector<std::string> names;
    for (const auto& e : out.edges)
      if (auto n = edge_name(*e.body)) names.push_back(*n);
    return names;
  };
  for (const auto& item : value.items) {
    if (!item->is_mapping()) {
      deferred.error(item->loc, "an edge is a mapping with from and to ({from: node.port, to: node.port}); found " +
                                    describe_value(*item));
      continue;
    }
    if (const YNode* r = item->find("remove")) {
      auto flag = scalar_bool(*r);
      if (!flag) {
        deferred.error(r->loc, "remove: expects true or false, not " + describe_value(*r));
        continue;
      }
      if (*flag) {
        const YNode* name_node = item->find("name");
        if (!name_node || !name_node->is_scalar()) {
          deferred.error(item->loc, "an edge removal {name: ..., remove: true} needs the name of the edge to remove");
          continue;
        }
        bool clean = true;
        for (const auto& [k, v] : item->entries) {
          if (k->text != "name" && k->text != "remove") {
            deferred.error(k->loc, fmt::format("an edge removal holds only name and remove; {} is not allowed here",
                                               quote(k->text)));
            clean = false;
          }
        }
        if (!clean) continue;
        auto it = std::find_if(out.edges.begin(), out.edges.end(),
                               [&](const auto& e) { return edge_name(*e.body) == name_node->text; });
        if (it == out.edges.end()) {
          deferred.error(name_node->loc, fmt::format("no edge named {} to remove{}", quote(name_node->text),
                                                     suggest(name_node->text, names_of())));
        } else {
          out.edges.erase(it);
        }
        continue;
      }
    }
    if (auto name = edge_name(*item)) {
      const Loc name_loc = item->find("name")->loc;
      if (auto seen = own_names.find(*name); seen != own_names.end()) {
        deferred.error(name_loc, fmt::format("duplicate edge name {} (first at line {}, column {})", quote(*name),
                                             seen->second.line, seen->second.column));
        continue;
      }
      own_names.emplace(*name, name_loc);
      auto it =
          std::find_if(out.edges.begin(), out.edges.end(), [&](const auto& e) { return edge_name(*e.body) == name; });
      if (it != out.edges.end()) {
        if (it->tag == tag) {
          deferred.error(name_loc, fmt::format("edge name {} is used twice: here and in the included fragment at {}",
                                               quote(*name), where(it->body->find("name")->loc)));
        } else {
          it->body = item;
          it->tag = 0;
        }
        continue;
      }
    }
    out.edges.push_back(GraphDocument::EdgeEntry{item, 0});
  }
}

// ---- overrides --------------------------------------------------------------------------------

struct Segment {
  std::string text;
  Loc loc;
};

YPtr overlay(const std::vector<Segment>& path, std::size_t from, YPtr value) {
  for (std::size_t i = path.size(); i-- > from;)
    value = make_mapping({{make_scalar(path[i].text, false, path[i].loc), value}}, path[i].loc);
  return value;
}

void Loader::apply_overlay_file(const std::string& written, const Loc& at, Layer& layer) {
  if (written.empty()) {
    fatal.error(at, "--set @FILE: the file name is empty");
    return;
  }
  fs::path abs = fs::path(written).is_absolute() ? fs::path(written) : fs::path(current_dir()) / written;
  abs = abs.lexically_normal();
  const std::string canon = canonical(abs);
  if (auto it = loaded_.find(canon); it != loaded_.end()) {
    fatal.error(at, fmt::format("{} is already part of this graph (loaded at {}); a file is loaded only once",
                                quote(written), it->second));
    return;
  }
  std::string content, why;
  if (!read_text_file(abs, content, why)) {
    fatal.error(at, fmt::format("cannot read {} (resolved to {}): {}", quote(written), abs.string(), why));
    return;
  }
  const int src = add_source(written, abs.parent_path().string(), canon, content);
  loaded_[canon] = where(at);
  YPtr root = parse_yaml(content, src, 0, fatal, deferred);
  if (!root || root->is_null()) return;
  if (!root->is_mapping()) {
    fatal.error(root->loc, "an overlay is a mapping with the keys include, settings, nodes and edges; this one is " +
                               describe_value(*root));
    return;
  }
  for (const auto& [k, v] : root->entries) {
    if (k->text == "extends") {
      fatal.error(k->loc, "an overlay (--set @FILE) is merged over the graph being run and brings no base of its "
                          "own: remove extends:");
      return;
    }
    if (!contains(top_level_keys(), k->text))
      deferred.error(k->loc, "unknown top-level key " + quote(k->text) + suggest(k->text, top_level_keys()));
  }
  chain_.emplace_back(canon, written);
  apply_body(layer, *root, src, Role::kMain);
  chain_.pop_back();
}

void Loader::apply_override(const std::string& text, Layer& layer) {
  const int src = add_source("<command line>", current_dir(), "", text.empty() ? std::string_view(" ") : text);
  const Loc start{src, 1, 1};
  if (text.find('\n') != std::string::npos || text.find('\r') != std::string::npos) {
    fatal.error(start, "an override is one line: path=value");
    return;
  }
  if (!text.empty() && text[0] == '@') {
    apply_overlay_file(text.substr(1), start, layer);
    return;
  }
  const auto eq = text.find('=');
  if (eq == std::string::npos) {
    fatal.error(start, "an override is path=value (e.g. nodes.est.params.window=12); this one has no '='");
    return;
  }
  std::vector<Segment> path;
  {
    std::size_t pos = 0;
    while (true) {
      const auto dot = text.find('.', pos);
      const std::size_t end = dot == std::string::npos || dot > eq ? eq : dot;
      path.push_back(Segment{text.substr(pos, end - pos), Loc{src, 1, static_cast<int>(pos) + 1}});
      if (path.back().text.empty()) {
        fatal.error(path.back().loc, "empty name in the override path " + quote(text.substr(0, eq)));
        return;
      }
      if (end == eq) break;
      pos = end + 1;
    }
  }
  YPtr value = parse_yaml(text.substr(eq + 1), src, static_cast<int>(eq) + 1, fatal, deferred);
  if (!value) return;
  if (value->is_null() && value->loc.column < static_cast<int>(eq) + 2)
    value = make_null(Loc{src, 1, static_cast<int>(eq) + 2});

  const std::string& head = path[0].text;
  if (head == "settings") {
    YPtr over = overlay(path, 1, value);
    if (over->is_null()) {
      layer.settings = nullptr;
    } else if (!over->is_mapping()) {
      fatal.error(over->loc, "settings is a mapping; set one setting: settings.seed=3");
    } else {
      layer.settings = merge(layer.settings, over);
    }
  } else if (head == "nodes") {
    if (path.size() < 2) {
      fatal.error(path[0].loc, "name the node: nodes.<name>.type=..., nodes.<name>.params.<param>=...");
      return;
    }
    if (path.size() > 4 && path[2].text == "params") {
      // Everything after params. is the parameter's name.
      Segment joined{path[3].text, path[3].loc};
      for (std::size_t i = 4; i < path.size(); ++i) joined.text += "." + path[i].text;
      path.resize(3);
      path.push_back(joined);
    }
    YPtr nodes = overlay(path, 1, value);
    apply_nodes(layer, *nodes, fresh_tag());
  } else if (head == "edges") {
    if (path.size() < 2) {
      fatal.error(path[0].loc, "name the edge: edges.<name>.<key>=value (or its index: edges.0.queue=8)");
      return;
    }
    const std::string& sel = path[1].text;
    auto it =
        std::find_if(layer.edges.begin(), layer.edges.end(), [&](const auto& e) { return edge_name(*e.body) == sel; });
    if (it == layer.edges.end() && std::all_of(sel.begin(), sel.end(), [](char c) { return c >= '0' && c <= '9'; }) &&
        sel.size() < 10) {
      const std::size_t index = std::stoul(sel);
      if (index < layer.edges.size()) it = layer.edges.begin() + static_cast<std::ptrdiff_t>(index);
    }
    if (it == layer.edges.end()) {
      std::vector<std::string> names;
      for (const auto& e : layer.edges)
        if (auto n = edge_name(*e.body)) names.push_back(*n);
      fatal.error(path[1].loc, fmt::format("no edge named {} (and no edge of that index; the graph has {}){}",
                                           quote(sel), layer.edges.size(), suggest(sel, names)));
      return;
    }
    if (path.size() == 2) {
      if (value->is_null())
        layer.edges.erase(it);
      else if (value->is_mapping())
        it->body = value;
      else
        fatal.error(value->loc,
                    "an edge is a mapping ({from: node.port, to: node.port}); found " + describe_value(*value));
    } else {
      it->body = merge(it->body, overlay(path, 2, value));
    }
  } else if (head == "extends" || head == "include") {
    fatal.error(path[0].loc, quote(head) + " cannot be overridden from the command line");
  } else {
    fatal.error(path[0].loc, "unknown top-level key " + quote(head) + " in an override" +
                                 suggest(head, {"settings", "nodes", "edges"}));
  }
}

void Loader::apply_json_fragment(const Json& fragment, const std::string& origin, Layer& layer) {
  const int src = add_source(origin, current_dir(), "", "");
  const Loc here{src, 0, 0};
  YPtr root;
  try {
    root = yaml_from_json(fragment, here);
  } catch (const std::exception& e) {
    fatal.error(here, e.what());
    return;
  }
  if (!root->is_mapping()) {
    fatal.error(here, "a fragment is a JSON object {\"nodes\": {...}, \"edges\": [...]}");
    return;
  }
  for (const auto& [k, v] : root->entries) {
    if (k->text != "nodes" && k->text != "edges")
      fatal.error(here, "unknown key " + quote(k->text) + " in a fragment (allowed: nodes, edges)");
  }
  Layer frag;
  const int tag = fresh_tag();
  if (const YNode* n = root->find("nodes")) apply_nodes(frag, *n, tag);
  if (const YNode* e = root->find("edges")) apply_edges(frag, *e, tag);
  add_fragment(layer, std::move(frag), fresh_tag());
}

std::vector<std::pair<std::string, SourceLocation>> plugin_path_of(const GraphDocument& doc) {
  std::vector<std::pair<std::string, SourceLocation>> out;
  const YNode* pp = doc.settings ? doc.settings->find("plugin_path") : nullptr;
  if (!pp) return out;
  std::vector<const YNode*> items;
  if (pp->is_scalar())
    items.push_back(pp);
  else if (pp->is_sequence())
    for (const auto& i : pp->items) items.push_back(i.get());
  for (const YNode* i : items) {
    if (!i->is_scalar() || i->text.empty()) continue;
    fs::path p(i->text);
    if (!p.is_absolute()) {
      const std::string dir = i->loc.source >= 0 ? doc.sources[i->loc.source]->dir : current_dir();
      p = fs::path(dir) / p;
    }
    out.emplace_back(p.lexically_normal().string(), to_public(i->loc, doc.sources));
  }
  return out;
}

ParsedGraph finish(GraphDocument doc, Loader& loader, Layer layer) {
  doc.settings = layer.settings ? layer.settings : make_mapping({}, Loc{0, 1, 1});
  doc.nodes = std::move(layer.nodes);
  doc.edges = std::move(layer.edges);
  doc.deferred = loader.deferred.list();
  if (loader.fatal.has_errors()) {
    std::vector<Diag> all = loader.fatal.list();
    all.insert(all.end(), doc.deferred.begin(), doc.deferred.end());
    throw GraphError(to_public(all, doc.sources));
  }
  ParsedGraph parsed;
  parsed.plugin_path = plugin_path_of(doc);
  parsed.document = std::make_shared<const GraphDocument>(std::move(doc));
  return parsed;
}

ParsedGraph parse_impl(const std::string& path, const std::string* text, const std::vector<std::string>& overrides) {
  GraphDocument doc;
  Loader loader(doc);
  std::error_code ec;
  fs::path abs = fs::absolute(fs::path(path.empty() ? std::string("graph.yaml") : path), ec).lexically_normal();
  if (ec) abs = fs::path(path).lexically_normal();
  doc.file = abs.string();
  Layer layer = loader.compose_top(abs, path.empty() ? std::string("<graph>") : path, text);
  if (!loader.fatal.has_errors())
    for (const auto& o : overrides) loader.apply_override(o, layer);
  return finish(std::move(doc), loader, std::move(layer));
}

}  // namespace

ParsedGraph parse_graph_file(const std::string& path, const std::vector<std::string>& overrides) {
  return parse_impl(path, nullptr, overrides);
}

ParsedGraph parse_graph_text(const std::string& text, const std::string& virtual_path,
                             const std::vector<std::string>& overrides) {
  return parse_impl(virtual_path, &text, overrides);
}

ParsedGraph with_fragment(const ParsedGraph& parsed, const Json& fragment, const std::string& origin) {
  if (!parsed.document) throw std::invalid_argument("with_fragment: the ParsedGraph holds no document");
  GraphDocument doc = *parsed.document;
  Loader loader(doc);
  loader.deferred.append(doc.deferred);
  Layer layer{doc.settings, doc.nodes, doc.edges};
  // Tags of the parsed document must not be reused by the fragment's bookkeeping.
  int max_tag = 0;
  for (const auto& n : doc.nodes) max_tag = std::max(max_tag, n.tag);
  for (const auto& e : doc.edges) max_tag = std::max(max_tag, e.tag);
  while (loader.fresh_tag() <= max_tag) {
  }
  loader.apply_json_fragment(fragment, origin, layer);
  ParsedGraph out = finish(std::move(doc), loader, std::move(layer));
  return out;
}

}  // namespace topspin
