#include "topspin/domain/csv_table.h"

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>
#include <sstream>

namespace topspin::domain {
namespace {

bool is_blank(char c, char delimiter) { return (c == ' ' || c == '\t') && c != delimiter; }

std::string trim(std::string_view s, char delimiter) {
  std::size_t b = 0, e = s.size();
  while (b < e && is_blank(s[b], delimiter)) ++b;
  while (e > b && is_blank(s[e - 1], delimiter)) --e;
  return std::string(s.substr(b, e - b));
}

[[noreturn]] void fail(const std::string& name, int line, const std::string& what) {
  throw CsvError(name + ":" + std::to_string(line) + ": " + what);
}

}  // namespace

std::vector<CsvRow> parse_csv(std::string_view text, const std::string& name, char delimiter,
                              std::string_view comment_prefix) {
  if (delimiter == '"' || delimiter == '\n' || delimiter == '\r' || delimiter == '\0')
    throw std::invalid_argument("parse_csv: the delimiter cannot be a quote, a line break or NUL");
  if (text.size() >= 3 && static_cast<unsigned char>(text[0]) == 0xEF &&
      static_cast<unsigned char>(text[1]) == 0xBB && static_cast<unsigned char>(text[2]) == 0xBF)
    text.remove_prefix(3);
  std::vector<CsvRow> rows;
  std::size_t i = 0;
  int line = 1;
  const std::size_t n = text.size();
  while (i < n) {
    // One record starting at i.
    const int row_line = line;
    // Blank line or comment?
    {
      std::size_t j = i;
      while (j < n && is_blank(text[j], delimiter)) ++j;
      if (j == n) break;
      if (text[j] == '\n' || text[j] == '\r') {
        if (text[j] == '\r' && j + 1 < n && text[j + 1] == '\n') ++j;
        i = j + 1;
        ++line;
        continue;
      }
      if (!comment_prefix.empty() && text.substr(j, comment_prefix.size()) == comment_prefix) {
        while (j < n && text[j] != '\n') ++j;
        i = j < n ? j + 1 : n;
        ++line;
        continue;
      }
    }
    CsvRow row;
    row.line = row_line;
    bool end_of_record = false;
    while (!end_of_record) {
      // One field.
      std::size_t j = i;
      while (j < n && is_blank(text[j], delimiter)) ++j;
      std::string field;
      if (j < n && text[j] == '"') {
        ++j;
        bool closed = false;
        while (j < n) {
          const char c = text[j];
          if (c == '\0') fail(name, line, "NUL byte in a quoted field");
          if (c == '"') {
            if (j + 1 < n && text[j + 1] == '"') {
              field += '"';
              j += 2;
              continue;
            }
            closed = true;
            ++j;
            break;
          }
          if (c == '\n') ++line;
          field += c;
          ++j;
        }
        if (!closed) fail(name, row_line, "a quoted field is never closed");
        while (j < n && is_blank(text[j], delimiter)) ++j;
        if (j < n && text[j] != delimiter && text[j] != '\n' && text[j] != '\r')
          fail(name, line, "unexpected text after a closing quote");
      } else {
        const std::size_t start = j;
        while (j < n && text[j] != delimiter && text[j] != '\n' && text[j] != '\r') {
          if (text[j] == '\0') fail(name, line, "NUL byte");
          if (text[j] == '"') fail(name, line, "a quote inside an unquoted field");
          ++j;
        }
        field = trim(text.substr(start, j - start), delimiter);
      }
      row.fields.push_back(std::move(field));
      if (j >= n) {
        end_of_record = true;
        i = n;
      } else if (text[j] == delimiter) {
        i = j + 1;
        if (i >= n) {  // a trailing delimiter: one more, empty field
          row.fields.emplace_back();
          end_of_record = true;
        }
      } else {  // line break
        if (text[j] == '\r' && j + 1 < n && text[j + 1] == '\n') ++j;
        i = j + 1;
        ++line;
        end_of_record = true;
      }
    }
    rows.push_back(std::move(row));
  }
  return rows;
}

std::optional<double> parse_number(std::string_view field) {
  std::size_t b = 0, e = field.size();
  while (b < e && (field[b] == ' ' || field[b] == '\t')) ++b;
  while (e > b && (field[e - 1] == ' ' || field[e - 1] == '\t')) --e;
  if (b == e) return std::nullopt;
  const char* first = field.data() + b;
  const char* last = field.data() + e;
  if (*first == '+') ++first;  // from_chars does not accept a leading plus
  if (first == last) return std::nullopt;
  double v = 0;
  const auto r = std::from_chars(first, last, v);
  if (r.ec == std::errc::result_out_of_range) return std::nullopt;
  if (r.ec != std::errc() || r.ptr != last) return std::nullopt;
  return v;
}

std::string read_text_file(const std::string& path, std::size_t max_bytes) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw CsvError("cannot read " + path + ": " + std::strerror(errno));
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) throw CsvError("cannot read " + path + ": read error");
  std::string s = ss.str();
  if (s.size() > max_bytes) throw CsvError(path + ": larger than " + std::to_string(max_bytes) + " bytes");
  return s;
}

}  // namespace topspin::domain
