// The CSV reading of eval (csv_table.h, csv_flight_reader.h): quoting, line ends, comments,
// units, column names and indices, the rigid transform into the table frame, skipped rows, and
// errors that name the file and the line.
#include <cmath>
#include <fstream>

#include <gtest/gtest.h>

#include "topspin/eval/csv_flight_reader.h"
#include "topspin/domain/csv_table.h"

namespace topspin::eval {
namespace {

std::string error_of(const std::string& text, const CsvFlightFormat& f = {}) {
  try {
    (void)parse_flight_csv(text, "f.csv", f);
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

TEST(CsvTable, QuotingLineEndsCommentsAndLineNumbers) {
  const std::string text = "\xEF\xBB\xBF# a comment\r\na, b ,\"c,d\"\r\n\r\n1,\"x\"\"y\",\"multi\nline\"\n  # indented comment\n2,,3";
  const auto rows = domain::parse_csv(text, "t.csv");
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_EQ(rows[0].line, 2);
  EXPECT_EQ(rows[0].fields, (std::vector<std::string>{"a", "b", "c,d"}));
  EXPECT_EQ(rows[1].line, 4);
  EXPECT_EQ(rows[1].fields, (std::vector<std::string>{"1", "x\"y", "multi\nline"}));
  EXPECT_EQ(rows[2].line, 7);  // the quoted line break counts
  EXPECT_EQ(rows[2].fields, (std::vector<std::string>{"2", "", "3"}));
  EXPECT_EQ(domain::parse_csv("a;b\t;c", "s.csv", ';')[0].fields, (std::vector<std::string>{"a", "b", "c"}));
  EXPECT_EQ(domain::parse_csv("a\t b\t", "t.tsv", '\t')[0].fields, (std::vector<std::string>{"a", "b", ""}));
}

TEST(CsvTable, MalformedTextNamesFileAndLine) {
  auto err = [](const std::string& t) {
    try {
      (void)domain::parse_csv(t, "bad.csv");
    } catch (const domain::CsvError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_EQ(err("a,b\n1,\"open\n2,3\n"), "bad.csv:2: a quoted field is never closed");
  EXPECT_EQ(err("a,b\n1,\"x\"y\n"), "bad.csv:2: unexpected text after a closing quote");
  EXPECT_EQ(err("a,b\n\n\n1,x\"y\n"), "bad.csv:4: a quote inside an unquoted field");
  EXPECT_EQ(err(std::string("a,b\n1,\0\n", 8)), "bad.csv:2: NUL byte");
}

TEST(CsvTable, StrictNumbers) {
  EXPECT_EQ(domain::parse_number(" 1.5 "), 1.5);
  EXPECT_EQ(domain::parse_number("+2e-3"), 2e-3);
  EXPECT_EQ(domain::parse_number("-7"), -7.0);
  EXPECT_FALSE(domain::parse_number(""));
  EXPECT_FALSE(domain::parse_number("1.5x"));
  EXPECT_FALSE(domain::parse_number("1,5"));
  EXPECT_FALSE(domain::parse_number("0x10"));
  EXPECT_FALSE(domain::parse_number("1e999"));  // out of range
  EXPECT_TRUE(std::isnan(*domain::parse_number("nan")));
  EXPECT_TRUE(std::isinf(*domain::parse_number("-inf")));
}

TEST(CsvFlightReader, UnitsColumnsAndTheMpiFrame) {
  // The MPI dataset's frame: x' = 2.74 - x, y' = -y, z' = z - 0.7395.
  const CsvFlight f = parse_flight_csv("t,x,y,z\n0.0,0.5,0.1,1.0\n0.01,0.55,0.12,1.01\n", "m.csv", mpi_flight_format());
  ASSERT_EQ(f.samples.size(), 2u);
  EXPECT_NEAR(f.samples[0].position.x(), 2.24, 1e-12);
  EXPECT_NEAR(f.samples[0].position.y(), -0.1, 1e-12);
  EXPECT_NEAR(f.samples[0].position.z(), 0.2605, 1e-12);
  EXPECT_EQ(f.samples[1].line, 3);
  // Another dataset: semicolons, millimetres and milliseconds, other column names and order.
  CsvFlightFormat g;
  g.delimiter = ';';
  g.time_column = "time_ms";
  g.x_column = "X";
  g.y_column = "Y";
  g.z_column = "Z";
  g.time_scale = 1e-3;
  g.position_scale = 1e-3;
  g.rotation << 0, -1, 0, 1, 0, 0, 0, 0, 1;  // 90 degrees about z
  g.translation = Eigen::Vector3d(1.0, 0.0, -0.76);
  const CsvFlight h = parse_flight_csv("Z;X;time_ms;Y;extra\n1000;200;5;100;a\n1010;210;10;100;b\n", "o.csv", g);
  ASSERT_EQ(h.samples.size(), 2u);
  EXPECT_DOUBLE_EQ(h.samples[0].t, 0.005);
  EXPECT_NEAR(h.samples[0].position.x(), 1.0 - 0.1, 1e-12);
  EXPECT_NEAR(h.samples[0].position.y(), 0.2, 1e-12);
  EXPECT_NEAR(h.samples[0].position.z(), 0.24, 1e-12);
  // No header: columns by index.
  CsvFlightFormat n;
  n.header = false;
  n.time_column = "3";
  n.x_column = "0";
  n.y_column = "1";
  n.z_column = "2";
  const CsvFlight k = parse_flight_csv("1,2,3,0.5\n1,2,3,0.6\n", "n.csv", n);
  ASSERT_EQ(k.samples.size(), 2u);
  EXPECT_DOUBLE_EQ(k.samples[1].t, 0.6);
  EXPECT_EQ(k.samples[1].position, Eigen::Vector3d(1, 2, 3));
}

TEST(CsvFlightReader, NonFiniteRowsAndTimeGoingBackOrRepeatedAreSkippedWithLineNumbers) {
  const CsvFlight f = parse_flight_csv(
      "t,x,y,z\n0,1,0,0\n0.01,nan,0,0\n0.02,1,0,inf\n0.03,1,0,0\n0.015,1,0,0\n0.03,2,0,0\n0.04,1,0,0\n", "s.csv", {});
  ASSERT_EQ(f.samples.size(), 3u);
  EXPECT_EQ(f.samples[1].line, 5);
  EXPECT_EQ(f.samples[2].line, 8);
  EXPECT_EQ(f.skipped_non_finite, 2);
  EXPECT_EQ(f.skipped_time, 2);
  ASSERT_EQ(f.warnings.size(), 4u);
  EXPECT_EQ(f.warnings[0], "s.csv:3: non-finite value; row skipped");
  EXPECT_EQ(f.warnings[1], "s.csv:4: non-finite value; row skipped");
  EXPECT_EQ(f.warnings[2], "s.csv:6: time 0.015 s is not after the previous row's 0.03 s (line 5); row skipped");
  EXPECT_EQ(f.warnings[3], "s.csv:7: time 0.03 s is not after the previous row's 0.03 s (line 5); row skipped");
}

TEST(CsvFlightReader, EmptyAndMalformedFilesNameFileAndLine) {
  EXPECT_EQ(error_of(""), "f.csv:1: empty file (no header, no data rows)");
  EXPECT_EQ(error_of("# only a comment\n\n"), "f.csv:1: empty file (no header, no data rows)");
  EXPECT_EQ(error_of("t,x,y,z\n"), "f.csv:1: no data rows after the header");
  EXPECT_EQ(error_of("t,x,y\n0,1,2\n"), "f.csv:1: no z column 'z' in the header (columns: t, x, y)");
  EXPECT_EQ(error_of("t,x,y,z\n0,1,2,3\n0.1,1,2\n"), "f.csv:3: expected at least 4 fields, found 3");
  EXPECT_EQ(error_of("t,x,y,z\n0,1,2,3\n\n0.1,1,abc,3\n"), "f.csv:4: y field 'abc' is not a number");
  EXPECT_EQ(error_of("t,x,y,z\n0,1,2,3\n0,1,2,3\n"),
            "f.csv:3: only 1 usable sample(s), need 2 (0 non-finite, 1 with time not increasing)");
  CsvFlightFormat bad;
  bad.rotation(0, 0) = 2;
  EXPECT_NE(error_of("t,x,y,z\n0,1,2,3\n", bad).find("rigid transform"), std::string::npos);
  bad = {};
  bad.header = false;
  EXPECT_NE(error_of("0,1,2,3\n", bad).find("0-based index, not 't'"), std::string::npos);
  EXPECT_THROW((void)read_flight_csv("/nonexistent/flight.csv", {}), domain::CsvError);
}

}  // namespace
}  // namespace topspin::eval
