// Strict XML subset reader; see xml.h for the grammar and the limits.
#include "topspin/kuka/xml.h"

#include <cstdio>

namespace topspin::kuka::xml {
namespace {

bool is_name_start(unsigned char c) {
  return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || c == '_' || c == ':';
}
bool is_name_char(unsigned char c) {
  return is_name_start(c) || (c >= '0' && c <= '9') || c == '.' || c == '-';
}
bool is_space(unsigned char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r'; }
// Bytes that may never appear in a document (C0 controls except tab, LF, CR; DEL).
bool is_forbidden(unsigned char c) { return (c < 0x20 && !is_space(c)) || c == 0x7F; }

std::string describe_byte(unsigned char c) {
  char buf[32];
  if (c >= 0x20 && c < 0x7F) {
    std::snprintf(buf, sizeof buf, "'%c'", static_cast<char>(c));
  } else {
    std::snprintf(buf, sizeof buf, "byte 0x%02X", static_cast<unsigned>(c));
  }
  return buf;
}

void append_utf8(std::string& out, std::uint32_t cp) {
  if (cp < 0x80) {
    out.push_back(static_cast<char>(cp));
  } else if (cp < 0x800) {
    out.push_back(static_cast<char>(0xC0 | (cp >> 6)));
    out.push_back(static_cast<char>(0x80 | (cp & 0x3F)));
  } else if (cp < 0x10000) {
    out.push_back(static_cast<char>(0xE0 | (cp >> 12)));
    out.push_back(static_cast<char>(0x80 | ((cp >> 6) & 0x3F)));
    out.push_back(static_cast<char>(0x80 | (cp & 0x3F)));
  } else {
    out.push_back(static_cast<char>(0xF0 | (cp >> 18)));
    out.push_back(static_cast<char>(0x80 | ((cp >> 12) & 0x3F)));
    out.push_back(static_cast<char>(0x80 | ((cp >> 6) & 0x3F)));
    out.push_back(static_cast<char>(0x80 | (cp & 0x3F)));
  }
}

}  // namespace

XmlLimits XmlLimits::for_files() {
  XmlLimits limits;
  limits.max_input_bytes = 1u << 20;
  limits.max_depth = 16;
  limits.max_elements = 20000;
  limits.max_attributes = 100000;
  limits.max_attributes_per_element = 64;
  limits.max_name_bytes = 128;
  limits.max_value_bytes = 16384;
  return limits;
}

bool is_valid_name(std::string_view name) {
  if (name.empty() || !is_name_start(static_cast<unsigned char>(name[0]))) return false;
  for (char c : name) {
    if (!is_name_char(static_cast<unsigned char>(c))) return false;
  }
  return true;
}

void append_escaped(std::string& out, std::string_view text) {
  for (char c : text) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&apos;"; break;
      default: out.push_back(c);
    }
  }
}

XmlDocument::XmlDocument() {
  elements_.reserve(32);
  attributes_.reserve(64);
  arena_.reserve(2048);
}

bool XmlDocument::fail(std::size_t offset, std::string message) {
  elements_.clear();
  attributes_.clear();
  error_offset_ = offset;
  error_ = std::move(message);
  error_ += " (at byte ";
  error_ += std::to_string(offset);
  error_ += ")";
  return false;
}

int XmlDocument::child(int parent, std::string_view name) const {
  if (parent < 0 || static_cast<std::size_t>(parent) >= elements_.size()) return -1;
  for (int c = elements_[static_cast<std::size_t>(parent)].first_child; c >= 0;
       c = elements_[static_cast<std::size_t>(c)].next_sibling) {
    if (elements_[static_cast<std::size_t>(c)].name == name) return c;
  }
  return -1;
}

int XmlDocument::count_children(int parent, std::string_view name) const {
  int n = 0;
  if (parent < 0 || static_cast<std::size_t>(parent) >= elements_.size()) return 0;
  for (int c = elements_[static_cast<std::size_t>(parent)].first_child; c >= 0;
       c = elements_[static_cast<std::size_t>(c)].next_sibling) {
    if (elements_[static_cast<std::size_t>(c)].name == name) ++n;
  }
  return n;
}

std::span<const XmlAttribute> XmlDocument::attributes(int element) const {
  if (element < 0 || static_cast<std::size_t>(element) >= elements_.size()) return {};
  const XmlElement& e = elements_[static_cast<std::size_t>(element)];
  return std::span<const XmlAttribute>(attributes_.data() + e.first_attribute, e.attribute_count);
}

std::optional<std::string_view> XmlDocument::attribute(int element, std::string_view name) const {
  for (const XmlAttribute& a : attributes(element)) {
    if (a.name == name) return a.value;
  }
  return std::nullopt;
}

// One pass over the input, building the document's elements, attributes and arena. Every
// reader below starts at `pos`, advances it past what it consumed, and on bad input returns false
// after XmlDocument::fail() recorded the byte offset and what is wrong.
class XmlDocument::Parser {
 public:
  Parser(XmlDocument& doc, std::string_view in, const XmlLimits& limits)
      : doc_(doc), in_(in), n_(in.size()), limits_(limits) {
    last_child_stack_.reserve(static_cast<std::size_t>(limits.max_depth) + 1);
  }

  bool run() {
    if (!prolog()) return false;
    while (pos_ < n_ && !root_closed_) {
      if (at(pos_) != '<') {
        if (!character_data()) return false;
      } else if (starts(pos_, "<!--")) {
        if (!comment()) return false;
      } else if (starts(pos_, "<![CDATA[")) {
        if (!cdata()) return false;
      } else if (starts(pos_, "<!")) {
        return fail(pos_, "DOCTYPE and other declarations are not accepted");
      } else if (starts(pos_, "<?")) {
        return fail(pos_, "processing instructions are not accepted here");
      } else if (starts(pos_, "</")) {
        if (!end_tag()) return false;
      } else if (!start_tag()) {
        return false;
      }
    }
    if (!root_closed_) {
      if (doc_.elements_.empty()) return fail(pos_, "truncated: no complete root element");
      return fail(pos_, "truncated: " + std::to_string(open_count_) + " element(s) still open, innermost <" +
                            std::string(doc_.elements_[static_cast<std::size_t>(open_)].name) + ">");
    }
    return epilogue();
  }

 private:
  unsigned char at(std::size_t i) const { return static_cast<unsigned char>(in_[i]); }
  bool starts(std::size_t i, std::string_view s) const { return in_.substr(i, s.size()) == s; }
  bool fail(std::size_t offset, std::string message) { return doc_.fail(offset, std::move(message)); }
  void skip_space() {
    while (pos_ < n_ && is_space(at(pos_))) ++pos_;
  }

  // Copies `s` into the arena and returns a stable view.
  std::string_view store(std::string_view s) {
    const std::size_t begin = doc_.arena_.size();
    doc_.arena_.append(s);
    return std::string_view(doc_.arena_.data() + begin, s.size());
  }

  bool read_name(const char* what, std::string_view& out) {
    const std::size_t begin = pos_;
    if (pos_ >= n_) return fail(pos_, std::string("truncated: expected ") + what + " name");
    if (!is_name_start(at(pos_))) {
      return fail(pos_, std::string("expected ") + what + " name, found " + describe_byte(at(pos_)));
    }
    while (pos_ < n_ && is_name_char(at(pos_))) ++pos_;
    if (pos_ - begin > limits_.max_name_bytes) {
      return fail(begin, std::string(what) + " name longer than " + std::to_string(limits_.max_name_bytes) + " bytes");
    }
    out = store(in_.substr(begin, pos_ - begin));
    return true;
  }

  // One reference at pos ('&'), decoded and appended to the arena.
  bool read_reference() {
    const std::size_t begin = pos_;
    ++pos_;  // '&'
    const std::size_t semi = in_.find(';', pos_);
    if (semi == std::string_view::npos || semi - pos_ > 10) return fail(begin, "unterminated or unknown entity reference");
    const std::string_view ref = in_.substr(pos_, semi - pos_);
    pos_ = semi + 1;
    std::string& arena = doc_.arena_;
    if (ref == "lt") { arena.push_back('<'); return true; }
    if (ref == "gt") { arena.push_back('>'); return true; }
    if (ref == "amp") { arena.push_back('&'); return true; }
    if (ref == "quot") { arena.push_back('"'); return true; }
    if (ref == "apos") { arena.push_back('\''); return true; }
    if (ref.size() >= 2 && ref[0] == '#') {
      std::uint32_t cp = 0;
      const bool hex = ref[1] == 'x';
      const std::string_view digits = ref.substr(hex ? 2 : 1);
      if (digits.empty() || digits.size() > 7) return fail(begin, "malformed character reference");
      for (char c : digits) {
        std::uint32_t d;
        if (c >= '0' && c <= '9') d = static_cast<std::uint32_t>(c - '0');
        else if (hex && c >= 'a' && c <= 'f') d = static_cast<std::uint32_t>(c - 'a' + 10);
        else if (hex && c >= 'A' && c <= 'F') d = static_cast<std::uint32_t>(c - 'A' + 10);
        else return fail(begin, "malformed character reference");
        cp = cp * (hex ? 16u : 10u) + d;
      }
      if (cp > 0x10FFFF || (cp >= 0xD800 && cp <= 0xDFFF) || (cp < 0x20 && cp != 0x9 && cp != 0xA && cp != 0xD) ||
          cp == 0x7F) {
        return fail(begin, "character reference to a forbidden code point");
      }
      append_utf8(arena, cp);
      return true;
    }
    return fail(begin, "unknown entity '&" + std::string(ref) + ";' (no DTD entities are supported)");
  }

  bool comment() {
    const std::size_t end = in_.find("-->", pos_ + 4);
    if (end == std::string_view::npos) return fail(pos_, "truncated: unterminated comment");
    pos_ = end + 3;
    return true;
  }

  // White space and comments.
  bool skip_misc() {
    for (;;) {
      skip_space();
      if (!starts(pos_, "<!--")) return true;
      if (!comment()) return false;
    }
  }

  // Byte order mark, XML declaration, white space and comments up to the root element.
  bool prolog() {
    if (starts(pos_, "\xEF\xBB\xBF")) pos_ += 3;
    if (starts(pos_, "<?xml")) {
      const std::size_t end = in_.find("?>", pos_);
      if (end == std::string_view::npos) return fail(pos_, "truncated: unterminated XML declaration");
      for (std::size_t i = pos_; i < end; ++i) {
        if (is_forbidden(at(i))) return fail(i, "forbidden " + describe_byte(at(i)) + " in XML declaration");
      }
      pos_ = end + 2;
    }
    if (!skip_misc()) return false;
    if (pos_ >= n_) return fail(pos_, "no root element");
    if (at(pos_) != '<') return fail(pos_, "expected the root element, found " + describe_byte(at(pos_)));
    return true;
  }

  // After the root element: white space, comments and (where allowed) NUL padding only.
  bool epilogue() {
    for (;;) {
      if (!skip_misc()) return false;
      if (pos_ < n_ && at(pos_) == 0 && limits_.allow_trailing_nul) {
        while (pos_ < n_ && at(pos_) == 0) ++pos_;
        continue;
      }
      break;
    }
    if (pos_ < n_) return fail(pos_, "content after the root element, found " + describe_byte(at(pos_)));
    return true;
  }

  // An element has at most one text run (character data or CDATA).
  bool open_element_has_no_text(std::size_t begin) {
    const XmlElement& e = doc_.elements_[static_cast<std::size_t>(open_)];
    if (!e.text.empty()) return fail(begin, "mixed content: <" + std::string(e.name) + "> has more than one text run");
    return true;
  }
  void set_text(std::string_view text) { doc_.elements_[static_cast<std::size_t>(open_)].text = text; }

  bool cdata() {
    if (open_ < 0) return fail(pos_, "CDATA outside the root element");
    const std::size_t begin = pos_;
    const std::size_t end = in_.find("]]>", pos_ + 9);
    if (end == std::string_view::npos) return fail(pos_, "truncated: unterminated CDATA section");
    const std::string_view raw = in_.substr(pos_ + 9, end - pos_ - 9);
    for (std::size_t i = 0; i < raw.size(); ++i) {
      const auto c = static_cast<unsigned char>(raw[i]);
      if (is_forbidden(c)) return fail(pos_ + 9 + i, "forbidden " + describe_byte(c) + " in CDATA");
    }
    pos_ = end + 3;
    if (raw.empty()) return true;
    if (!open_element_has_no_text(begin)) return false;
    if (raw.size() > limits_.max_value_bytes) return fail(begin, "text longer than " + std::to_string(limits_.max_value_bytes) + " bytes");
    set_text(store(raw));
    return true;
  }

  bool end_tag() {
    const std::size_t begin = pos_;
    pos_ += 2;
    // End-tag names are compared against the input and need no storage.
    const std::size_t name_begin = pos_;
    if (pos_ >= n_) return fail(pos_, "truncated: expected end tag name");
    if (!is_name_start(at(pos_))) return fail(pos_, "expected end tag name, found " + describe_byte(at(pos_)));
    while (pos_ < n_ && is_name_char(at(pos_))) ++pos_;
    const std::string_view name = in_.substr(name_begin, pos_ - name_begin);
    skip_space();
    if (pos_ >= n_) return fail(pos_, "truncated: unterminated end tag </" + std::string(name));
    if (at(pos_) != '>') return fail(pos_, "expected '>' in end tag, found " + describe_byte(at(pos_)));
    ++pos_;
    if (open_ < 0) return fail(begin, "end tag </" + std::string(name) + "> without a start tag");
    const XmlElement& e = doc_.elements_[static_cast<std::size_t>(open_)];
    if (e.name != name) {
      return fail(begin, "end tag </" + std::string(name) + "> does not match <" + std::string(e.name) + ">");
    }
    open_ = e.parent;
    last_child_stack_.pop_back();
    --open_count_;
    if (open_ < 0) root_closed_ = true;
    return true;
  }

  // One name="value" of the start tag of `e` (named `element`), at pos.
  bool attribute(const XmlElement& e, std::string_view element) {
    std::string_view name;
    if (!read_name("attribute", name)) return false;
    skip_space();
    if (pos_ >= n_) return fail(pos_, "truncated: attribute " + std::string(name) + " without a value");
    if (at(pos_) != '=') return fail(pos_, "expected '=' after attribute " + std::string(name) + ", found " + describe_byte(at(pos_)));
    ++pos_;
    skip_space();
    if (pos_ >= n_) return fail(pos_, "truncated: attribute " + std::string(name) + " without a value");
    const unsigned char quote = at(pos_);
    if (quote != '"' && quote != '\'') return fail(pos_, "attribute value of " + std::string(name) + " must be quoted");
    ++pos_;
    std::string& arena = doc_.arena_;
    const std::size_t value_begin = arena.size();
    const std::size_t raw_begin = pos_;
    for (;;) {
      if (pos_ >= n_) return fail(raw_begin, "truncated: unterminated value of attribute " + std::string(name));
      const unsigned char v = at(pos_);
      if (v == quote) {
        ++pos_;
        break;
      }
      if (v == '<') return fail(pos_, "'<' in the value of attribute " + std::string(name));
      if (is_forbidden(v)) return fail(pos_, "forbidden " + describe_byte(v) + " in the value of attribute " + std::string(name));
      if (v == '&') {
        if (!read_reference()) return false;
      } else {
        arena.push_back(static_cast<char>(v));
        ++pos_;
      }
      if (arena.size() - value_begin > limits_.max_value_bytes) {
        return fail(raw_begin, "value of attribute " + std::string(name) + " longer than " +
                                   std::to_string(limits_.max_value_bytes) + " bytes");
      }
    }
    const std::string_view value(arena.data() + value_begin, arena.size() - value_begin);
    auto& attributes = doc_.attributes_;
    for (std::uint32_t i = e.first_attribute; i < attributes.size(); ++i) {
      if (attributes[i].name == name) return fail(raw_begin, "duplicate attribute " + std::string(name) + " in <" + std::string(element) + ">");
    }
    if (attributes.size() - e.first_attribute >= limits_.max_attributes_per_element) {
      return fail(raw_begin, "more than " + std::to_string(limits_.max_attributes_per_element) + " attributes in <" +
                                 std::string(element) + ">");
    }
    if (attributes.size() >= limits_.max_attributes) {
      return fail(raw_begin, "more than " + std::to_string(limits_.max_attributes) + " attributes");
    }
    attributes.push_back(XmlAttribute{name, value});
    return true;
  }

  bool start_tag() {
    const std::size_t begin = pos_;
    auto& elements = doc_.elements_;
    if (open_ < 0 && !elements.empty()) return fail(pos_, "more than one root element");
    ++pos_;
    std::string_view name;
    if (!read_name("element", name)) return false;
    if (elements.size() >= limits_.max_elements) {
      return fail(begin, "more than " + std::to_string(limits_.max_elements) + " elements");
    }
    const int depth = open_ < 0 ? 1 : elements[static_cast<std::size_t>(open_)].depth + 1;
    if (depth > limits_.max_depth) return fail(begin, "nesting deeper than " + std::to_string(limits_.max_depth) + " levels");
    XmlElement e;
    e.name = name;
    e.parent = open_;
    e.depth = depth;
    e.first_attribute = static_cast<std::uint32_t>(doc_.attributes_.size());
    bool self_closing = false;
    for (;;) {
      const std::size_t ws_begin = pos_;
      skip_space();
      if (pos_ >= n_) return fail(pos_, "truncated: unterminated start tag <" + std::string(name));
      if (at(pos_) == '>') {
        ++pos_;
        break;
      }
      if (at(pos_) == '/') {
        if (pos_ + 1 >= n_) return fail(pos_, "truncated: unterminated start tag <" + std::string(name));
        if (at(pos_ + 1) != '>') return fail(pos_ + 1, "expected '>' after '/' in <" + std::string(name) + ">");
        pos_ += 2;
        self_closing = true;
        break;
      }
      if (pos_ == ws_begin) {
        return fail(pos_, "expected white space, '>' or '/>' in <" + std::string(name) + ">, found " + describe_byte(at(pos_)));
      }
      if (!attribute(e, name)) return false;
    }
    e.attribute_count = static_cast<std::uint32_t>(doc_.attributes_.size()) - e.first_attribute;
    const int index = static_cast<int>(elements.size());
    elements.push_back(e);
    if (open_ >= 0) {
      int& last = last_child_stack_.back();
      if (last < 0) elements[static_cast<std::size_t>(open_)].first_child = index;
      else elements[static_cast<std::size_t>(last)].next_sibling = index;
      last = index;
    }
    if (self_closing) {
      if (open_ < 0) root_closed_ = true;
    } else {
      open_ = index;
      last_child_stack_.push_back(-1);
      ++open_count_;
    }
    return true;
  }

  // Text up to the next '<': kept (decoded, trimmed) unless it is white space only.
  bool character_data() {
    if (open_ < 0) return fail(pos_, "text outside the root element, found " + describe_byte(at(pos_)));
    std::string& arena = doc_.arena_;
    const std::size_t text_begin = arena.size();
    const std::size_t raw_begin = pos_;
    while (pos_ < n_ && at(pos_) != '<') {
      const unsigned char v = at(pos_);
      if (is_forbidden(v)) return fail(pos_, "forbidden " + describe_byte(v) + " in character data");
      if (v == '&') {
        if (!read_reference()) return false;
      } else {
        arena.push_back(static_cast<char>(v));
        ++pos_;
      }
      if (arena.size() - text_begin > limits_.max_value_bytes) {
        return fail(raw_begin, "text longer than " + std::to_string(limits_.max_value_bytes) + " bytes");
      }
    }
    const std::string_view text(arena.data() + text_begin, arena.size() - text_begin);
    std::size_t a = 0, b = text.size();
    while (a < b && is_space(static_cast<unsigned char>(text[a]))) ++a;
    while (b > a && is_space(static_cast<unsigned char>(text[b - 1]))) --b;
    if (a == b) {
      arena.resize(text_begin);
      return true;
    }
    if (!open_element_has_no_text(raw_begin)) return false;
    set_text(text.substr(a, b - a));
    return true;
  }

  XmlDocument& doc_;
  const std::string_view in_;
  const std::size_t n_;
  const XmlLimits& limits_;
  std::size_t pos_ = 0;
  int open_ = -1;  // innermost open element
  std::size_t open_count_ = 0;
  // The last child of every open element, to append its next sibling.
  std::vector<int> last_child_stack_;
  bool root_closed_ = false;
};

bool XmlDocument::parse(std::string_view in, const XmlLimits& limits) {
  elements_.clear();
  attributes_.clear();
  arena_.clear();
  error_.clear();
  error_offset_ = 0;
  if (in.size() > limits.max_input_bytes) {
    return fail(0, "document of " + std::to_string(in.size()) + " bytes exceeds the limit of " +
                       std::to_string(limits.max_input_bytes) + " bytes");
  }
  if (in.empty()) return fail(0, "empty document");
  // Every stored string (names, decoded values) is at most as long as its source text, so an
  // arena with the input's capacity never reallocates and the views into it stay valid.
  if (arena_.capacity() < in.size() + 16) arena_.reserve(in.size() + 16);
  return Parser(*this, in, limits).run();
}

}  // namespace topspin::kuka::xml
