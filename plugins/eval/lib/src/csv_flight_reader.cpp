#include "topspin/eval/csv_flight_reader.h"

#include <cmath>
#include <cstdio>
#include <stdexcept>

#include <Eigen/Dense>

namespace topspin::eval {
namespace {

constexpr int kWarningsPerKind = 5;

int column_index(const std::string& column, const domain::CsvRow* header, const std::string& file, const char* what) {
  if (header) {
    for (std::size_t i = 0; i < header->fields.size(); ++i)
      if (header->fields[i] == column) return static_cast<int>(i);
    std::string names;
    for (const auto& f : header->fields) names += (names.empty() ? "" : ", ") + f;
    throw domain::CsvError(file + ":" + std::to_string(header->line) + ": no " + what + " column '" + column +
                   "' in the header (columns: " + names + ")");
  }
  const auto v = domain::parse_number(column);
  if (!v || *v < 0 || *v != std::floor(*v) || *v > 10000)
    throw std::invalid_argument(std::string("CsvFlightFormat: without a header the ") + what +
                                " column must be a 0-based index, not '" + column + "'");
  return static_cast<int>(*v);
}

}  // namespace

void CsvFlightFormat::validate() const {
  if (!(std::isfinite(time_scale) && time_scale > 0))
    throw std::invalid_argument("CsvFlightFormat: time_scale must be > 0");
  if (!(std::isfinite(position_scale) && position_scale > 0))
    throw std::invalid_argument("CsvFlightFormat: position_scale must be > 0");
  if (!rotation.allFinite() || !translation.allFinite())
    throw std::invalid_argument("CsvFlightFormat: the transform must be finite");
  const double ortho = (rotation.transpose() * rotation - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (ortho > 1e-6 || std::abs(rotation.determinant() - 1.0) > 1e-6)
    throw std::invalid_argument("CsvFlightFormat: rotation must be orthonormal with determinant +1 (a rigid transform)");
  if (time_column.empty() || x_column.empty() || y_column.empty() || z_column.empty())
    throw std::invalid_argument("CsvFlightFormat: column names must not be empty");
  if (delimiter == '"' || delimiter == '\n' || delimiter == '\r' || delimiter == '\0')
    throw std::invalid_argument("CsvFlightFormat: the delimiter cannot be a quote, a line break or NUL");
  if (min_samples < 1) throw std::invalid_argument("CsvFlightFormat: min_samples must be >= 1");
}

CsvFlight parse_flight_csv(std::string_view text, const std::string& file, const CsvFlightFormat& format) {
  format.validate();
  CsvFlight out;
  out.file = file;
  const std::vector<domain::CsvRow> rows = domain::parse_csv(text, file, format.delimiter, format.comment_prefix);
  if (rows.empty()) throw domain::CsvError(file + ":1: empty file (no header, no data rows)");
  const domain::CsvRow* header = format.header ? &rows.front() : nullptr;
  const std::size_t first_data = format.header ? 1 : 0;
  if (rows.size() <= first_data)
    throw domain::CsvError(file + ":" + std::to_string(rows.front().line) + ": no data rows after the header");
  const int ct = column_index(format.time_column, header, file, "time");
  const int cx = column_index(format.x_column, header, file, "x");
  const int cy = column_index(format.y_column, header, file, "y");
  const int cz = column_index(format.z_column, header, file, "z");
  const int needed = std::max(std::max(ct, cx), std::max(cy, cz)) + 1;
  out.samples.reserve(rows.size() - first_data);
  for (std::size_t r = first_data; r < rows.size(); ++r) {
    const domain::CsvRow& row = rows[r];
    const std::string where = file + ":" + std::to_string(row.line) + ": ";
    if (static_cast<int>(row.fields.size()) < needed)
      throw domain::CsvError(where + "expected at least " + std::to_string(needed) + " fields, found " +
                     std::to_string(row.fields.size()));
    double v[4];
    const int cols[4] = {ct, cx, cy, cz};
    const char* names[4] = {"time", "x", "y", "z"};
    for (int k = 0; k < 4; ++k) {
      const auto num = domain::parse_number(row.fields[static_cast<std::size_t>(cols[k])]);
      if (!num)
        throw domain::CsvError(where + names[k] + " field '" + row.fields[static_cast<std::size_t>(cols[k])] +
                       "' is not a number");
      v[k] = *num;
    }
    const double t = v[0] * format.time_scale;
    const Eigen::Vector3d p_file = Eigen::Vector3d(v[1], v[2], v[3]) * format.position_scale;
    const Eigen::Vector3d p = format.rotation * p_file + format.translation;
    if (!std::isfinite(t) || !p.allFinite()) {
      if (++out.skipped_non_finite <= kWarningsPerKind)
        out.warnings.push_back(where + "non-finite value; row skipped");
      continue;
    }
    if (!out.samples.empty() && !(t > out.samples.back().t)) {
      if (++out.skipped_time <= kWarningsPerKind) {
        char buf[160];
        std::snprintf(buf, sizeof(buf), "time %.9g s is not after the previous row's %.9g s (line %d); row skipped", t,
                      out.samples.back().t, out.samples.back().line);
        out.warnings.push_back(where + buf);
      }
      continue;
    }
    out.samples.push_back(FlightSample{t, p, row.line});
  }
  if (static_cast<int>(out.samples.size()) < format.min_samples)
    throw domain::CsvError(file + ":" + std::to_string(rows.back().line) + ": only " + std::to_string(out.samples.size()) +
                   " usable sample(s), need " + std::to_string(format.min_samples) + " (" +
                   std::to_string(out.skipped_non_finite) + " non-finite, " + std::to_string(out.skipped_time) +
                   " with time not increasing)");
  return out;
}

CsvFlight read_flight_csv(const std::string& path, const CsvFlightFormat& format) {
  const std::string text = domain::read_text_file(path);
  return parse_flight_csv(text, path, format);
}

CsvFlightFormat mpi_flight_format(double table_height) {
  CsvFlightFormat f;
  f.rotation = Eigen::Vector3d(-1, -1, 1).asDiagonal();
  f.translation = Eigen::Vector3d(2.74, 0.0, -table_height);
  return f;
}

}  // namespace topspin::eval
