// A small, strict XML reader for the KUKA protocols (RSI datagrams, EKI messages and the
// controller-side configuration files). Written for this project; no XML library is used.
//
// Consumes: one complete XML document in memory (a UDP datagram, a framed TCP message, a file).
// Produces: a read-only element tree (names, attributes and character data, entities decoded)
//           or an error that names the problem and the byte offset where it was found.
//
// Supported subset (everything the RSI and EthernetKRL formats use):
//   - an optional UTF-8 byte order mark and `<?xml ...?>` declaration at the very start,
//   - elements, attributes in single or double quotes, self-closing tags,
//   - character data and CDATA sections (at most one non-blank text run per element),
//   - comments, the five predefined entities and numeric character references.
// Refused on purpose: DOCTYPE and any other `<!` declaration (no DTD, so no entity expansion
// attacks), processing instructions after the start, duplicate attributes, mismatched or
// unclosed tags, control characters, text outside the root element.
//
// Hard limits (XmlLimits) bound the work and memory per document: input size, depth, element
// and attribute counts, name and value lengths. The parser never recurses, never allocates
// per node once its buffers have grown to a document's size (reuse one XmlDocument per socket),
// and its cost is linear in the input.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace topspin::kuka::xml {

// Hard limits for one document. The defaults fit RSI datagrams and EKI messages with a wide
// margin; configuration files are parsed with `XmlLimits::for_files()`.
struct XmlLimits {
  // Maximum document size in bytes (a full Ethernet frame holds 1472 UDP payload bytes; KUKA's
  // EKI buffer default is a few kB). Larger input is refused before any parsing.
  std::size_t max_input_bytes = 8192;
  // Maximum element nesting depth (the root has depth 1). RSI needs 2, EKI messages 3-4.
  int max_depth = 8;
  // Maximum number of elements in the document.
  std::size_t max_elements = 256;
  // Maximum number of attributes in the document, and on one element.
  std::size_t max_attributes = 1024;
  std::size_t max_attributes_per_element = 32;
  // Maximum length of an element or attribute name, in bytes.
  std::size_t max_name_bytes = 64;
  // Maximum length of one attribute value or text run after entity decoding, in bytes.
  std::size_t max_value_bytes = 1024;
  // Accept NUL bytes after the root element (EthernetKRL's SENDFLAG appends a NUL to every
  // message; some RSI senders pad datagrams). NULs anywhere else are always an error.
  bool allow_trailing_nul = true;

  // Limits for configuration files (RSI Ethernet config, RSI context, EKI config): 1 MiB.
  static XmlLimits for_files();
};

struct XmlAttribute {
  std::string_view name;
  std::string_view value;  // entity-decoded
};

struct XmlElement {
  std::string_view name;
  std::string_view text;  // decoded character data with leading/trailing white space removed
  int parent = -1;        // index of the parent element, -1 for the root
  int first_child = -1;   // index of the first child element, -1 if none
  int next_sibling = -1;  // index of the next sibling element, -1 if none
  std::uint32_t first_attribute = 0;
  std::uint32_t attribute_count = 0;
  int depth = 1;
};

// One parsed document. Views returned by the accessors stay valid until the next parse().
class XmlDocument {
 public:
  XmlDocument();

  // Parses `input`. Returns true on success; on failure error() says what is wrong and
  // error_offset() where (byte offset into `input`), and the document is empty.
  bool parse(std::string_view input, const XmlLimits& limits = XmlLimits{});

  const std::string& error() const { return error_; }
  std::size_t error_offset() const { return error_offset_; }

  // The root element's index (0), or -1 when no document is loaded.
  int root() const { return elements_.empty() ? -1 : 0; }
  std::size_t element_count() const { return elements_.size(); }
  const XmlElement& element(int index) const { return elements_[static_cast<std::size_t>(index)]; }

  // First child of `parent` named `name`, or -1.
  int child(int parent, std::string_view name) const;
  // Number of children of `parent` named `name`.
  int count_children(int parent, std::string_view name) const;
  // Value of the attribute `name` of `element`, or nullopt.
  std::optional<std::string_view> attribute(int element, std::string_view name) const;
  std::span<const XmlAttribute> attributes(int element) const;

 private:
  class Parser;  // one pass over the input (xml.cpp)
  friend class Parser;
  bool fail(std::size_t offset, std::string message);

  std::vector<XmlElement> elements_;
  std::vector<XmlAttribute> attributes_;
  std::string arena_;  // names and decoded values; capacity >= input size, so views are stable
  std::string error_;
  std::size_t error_offset_ = 0;
};

// True if `name` is a valid element/attribute name of this subset ([A-Za-z_:][A-Za-z0-9_.:-]*).
bool is_valid_name(std::string_view name);

// Appends `text` to `out`, escaping &, <, >, " and ' so it can stand in an attribute value or
// character data.
void append_escaped(std::string& out, std::string_view text);

}  // namespace topspin::kuka::xml
