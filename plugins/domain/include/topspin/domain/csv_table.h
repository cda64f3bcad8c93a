// CsvTable: a small, strict reader of delimiter-separated text (RFC 4180 quoting), the first
// stage of reading recorded ball flights and their index files.
//
// Consumes: the text of one file and the name to use in messages, a one-character delimiter,
//           a comment prefix (lines whose first non-blank characters are it are skipped).
// Produces: rows of fields, each with its 1-based line number; blank lines are skipped. Fields
//           are trimmed of spaces and tabs (except a tab that is the delimiter) and unquoted ("a""b"
//           is a"b; a quoted field may hold the delimiter and line breaks). CRLF and LF line
//           ends; a UTF-8 byte-order mark at the start is ignored.
// Errors: CsvError (std::runtime_error) whose message starts with "file:line: " — a quote that
//         is never closed, text after a closing quote, a NUL byte.
// Also: parse_number(), a locale-independent strict text -> double conversion (the whole field
// must be a number; "nan"/"inf" parse to non-finite values, which callers reject or skip).
#pragma once

#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace topspin::domain {

class CsvError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct CsvRow {
  int line = 0;                     // 1-based line number where the row starts
  std::vector<std::string> fields;
};

// Throws CsvError ("<name>:<line>: ...") on malformed text.
std::vector<CsvRow> parse_csv(std::string_view text, const std::string& name, char delimiter = ',',
                              std::string_view comment_prefix = "#");

// The whole field as a number (surrounding blanks allowed), or nullopt.
std::optional<double> parse_number(std::string_view field);

// Reads a whole file; throws CsvError("cannot read <path>: <reason>").
std::string read_text_file(const std::string& path, std::size_t max_bytes = 256u << 20);

}  // namespace topspin::domain
