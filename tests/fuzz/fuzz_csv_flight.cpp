// libFuzzer target: the CSV reading of recorded flights (plugins/eval/lib: csv_table.h,
// csv_flight_reader.h) on arbitrary bytes. The first byte picks the format (delimiter, header
// or column indices, units, a rotation), the rest is the file. Every outcome must be a parsed
// flight whose samples are finite and strictly increasing in time, or a CsvError /
// std::invalid_argument with a message; nothing else (no crash, no other exception, no NaN).
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <stdexcept>
#include <string>

#include "topspin/eval/csv_flight_reader.h"
#include "topspin/domain/csv_table.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace topspin::eval;
  if (size == 0) return 0;
  const std::uint8_t mode = data[0];
  const std::string text(reinterpret_cast<const char*>(data + 1), size - 1);
  CsvFlightFormat f;
  const char delimiters[4] = {',', ';', '\t', ' '};
  f.delimiter = delimiters[mode & 3];
  f.header = (mode & 4) == 0;
  if (!f.header) {
    f.time_column = "0";
    f.x_column = "1";
    f.y_column = "2";
    f.z_column = (mode & 8) ? "7" : "3";
  }
  if (mode & 16) {
    f.time_scale = 1e-3;
    f.position_scale = 1e-3;
  }
  if (mode & 32) f = mpi_flight_format();
  if (mode & 64) f.comment_prefix = "";
  try {
    const auto rows = topspin::domain::parse_csv(text, "fuzz.csv", f.delimiter, f.comment_prefix);
    for (const auto& r : rows)
      if (r.line < 1) std::abort();
  } catch (const topspin::domain::CsvError&) {
  }
  try {
    const CsvFlight flight = parse_flight_csv(text, "fuzz.csv", f);
    if (static_cast<int>(flight.samples.size()) < f.min_samples) std::abort();
    for (std::size_t i = 0; i < flight.samples.size(); ++i) {
      const auto& s = flight.samples[i];
      if (!std::isfinite(s.t) || !s.position.allFinite()) std::abort();
      if (i > 0 && !(s.t > flight.samples[i - 1].t)) std::abort();
    }
  } catch (const topspin::domain::CsvError& e) {
    if (std::string(e.what()).rfind("fuzz.csv:", 0) != 0) std::abort();  // must name the file and line
  } catch (const std::invalid_argument&) {
  }
  return 0;
}
