// CsvFlightReader: one recorded ball flight from a CSV file, converted into the table frame.
//
// Consumes: the text of a flight file (one sample per row: a time column and x, y, z columns)
//           and a CsvFlightFormat: delimiter, header or not, the column names (with a header)
//           or 0-based column indices (without), the time and position units, and a rigid
//           transform from the file's frame into the table frame.
// Produces: CsvFlight: the samples (t [s], position [m, table frame], source line), plus counts
//           and warnings for rows that were skipped: rows with a non-finite value (a missed
//           detection written as nan) and rows whose time is not later than the previous row's
//           (time going backwards or repeated: a stamp cannot go back in a stream).
// Conversion: p_table = R (position_scale * p_file) + translation, t = time_scale * t_file.
//   MPI launcher flights (../shared/data/mpi-ball-trajectories, README): R = diag(-1, -1, 1),
//   translation = (2.74, 0, -0.7395), i.e. x' = 2.74 - x, y' = -y, z' = z - 0.7395 (0.7395 m is
//   the table height fitted to the bounces, between the README's 0.745 and the 0.740 of
//   tests/ball/test_support.h).
// Errors (CsvError, "file:line: what"): an empty file or one without data rows, a header
//   without a configured column, a row with too few fields, a field that is not a number,
//   fewer than `min_samples` usable rows. Every message names the file and the line.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "topspin/domain/csv_table.h"

namespace topspin::eval {

struct CsvFlightFormat {
  // Field delimiter. Default ','.
  char delimiter = ',';
  // The first non-comment row names the columns. Default true.
  bool header = true;
  // Columns: names (header = true) or 0-based indices written as text (header = false).
  // Defaults "t", "x", "y", "z".
  std::string time_column = "t";
  std::string x_column = "x";
  std::string y_column = "y";
  std::string z_column = "z";
  // Seconds per time unit (1 for s, 1e-3 for ms, 1e-6 for us, 1e-9 for ns). Default 1.
  double time_scale = 1.0;
  // Metres per position unit (1 for m, 1e-3 for mm, 1e-2 for cm). Default 1.
  double position_scale = 1.0;
  // Rigid transform into the table frame: rotation (orthonormal, det +1) and translation [m].
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();
  // Lines starting with this are comments. Default "#".
  std::string comment_prefix = "#";
  // Fewest usable samples for a flight. Default 2.
  int min_samples = 2;

  // Throws std::invalid_argument when the format itself is unusable (non-positive scales, a
  // rotation that is not a rotation, empty column names, min_samples < 1).
  void validate() const;
};

struct FlightSample {
  double t = 0;                                        // s, as in the file (scaled)
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  // m, table frame
  int line = 0;                                        // source line
};

struct CsvFlight {
  std::string file;
  std::vector<FlightSample> samples;  // time strictly increasing
  int skipped_non_finite = 0;
  int skipped_time = 0;
  std::vector<std::string> warnings;  // "file:line: ..." for the first skipped rows of each kind
};

// Parses `text` (named `file` in messages). Throws CsvError or std::invalid_argument (format).
CsvFlight parse_flight_csv(std::string_view text, const std::string& file, const CsvFlightFormat& format);
// Reads and parses a file.
CsvFlight read_flight_csv(const std::string& path, const CsvFlightFormat& format);

// The MPI launcher dataset's format and frame conversion (see above).
CsvFlightFormat mpi_flight_format(double table_height = 0.7395);

}  // namespace topspin::eval
