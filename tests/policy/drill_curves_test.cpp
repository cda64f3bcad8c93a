// learn-curves: the referee's outcome CSV in, running averages, the Table I analogue and the
// plot out; malformed files are refused naming the file and line.
#include "topspin/policy/drill_curves.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace topspin::policy {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

struct TempFolder {
  fs::path path = fs::temp_directory_path() / ("topspin_drill_curves_" + std::to_string(::getpid()));
  TempFolder() { fs::create_directories(path); }
  ~TempFolder() { fs::remove_all(path); }
};

// 60 strokes: the first 30 miss every other ball, the last 30 return all with 0.1 m error;
// strokes 31..60 alternate 0.1 and 0.3 m so the last-50 mean is checkable.
std::string outcomes_csv() {
  std::ostringstream s;
  s << "stamp_s,flight,hit,returned,error_to_target,result,note\n";
  for (int i = 0; i < 60; ++i) {
    const bool hit = i >= 30 || i % 2 == 0;
    const bool ret = hit;
    const double err = i < 30 ? 0.5 : (i % 2 == 0 ? 0.1 : 0.3);
    // The note (for people) says otherwise: the typed result column is what counts.
    s << i << ',' << i << ',' << hit << ',' << ret << ',' << err << ',' << (ret ? 0 : 1) << ",\"{\"\"result\"\":\"\"net\"\"}\"\n";
  }
  return s.str();
}

TEST(DrillCurves, WindowsAndTableFromARefereeCsv) {
  TempFolder tmp;
  const fs::path file = tmp.path / "drill_test_outcomes.csv";
  std::ofstream(file) << outcomes_csv();
  const auto strokes = read_drill_outcomes(file.string());
  ASSERT_EQ(strokes.size(), 60u);
  EXPECT_EQ(strokes[1].result, "missed");
  EXPECT_EQ(strokes[0].result, "returned");
  const DrillWindow warm = drill_window(strokes, 0, 30);
  EXPECT_DOUBLE_EQ(warm.return_rate, 0.5);
  EXPECT_NEAR(warm.error_mm, 500, 1e-9);
  // Last 50 = strokes 10..59: 10 of the first 20 returned (0.5 m), then 30 returned (15 x 0.1, 15 x 0.3).
  const DrillWindow last = drill_window(strokes, 10, 60);
  EXPECT_NEAR(last.return_rate, 40.0 / 50.0, 1e-12);
  EXPECT_NEAR(last.error_mm, 1e3 * (10 * 0.5 + 15 * 0.1 + 15 * 0.3) / 40.0, 1e-9);

  std::ostringstream out, err;
  ASSERT_EQ(learn_curves_command({file.string()}, out, err), 0) << err.str();
  EXPECT_THAT(out.str(), HasSubstr("| drill_test | 60 | 80 % | 80 % | 275 | 50 %, 500 |"));
  EXPECT_TRUE(fs::exists(tmp.path / "drill_test_curve.png"));
  std::ifstream curve(tmp.path / "drill_test_curve.csv");
  std::string header, line, last_line;
  std::getline(curve, header);
  EXPECT_THAT(header, HasSubstr("return_rate_50"));
  int rows = 0;
  while (std::getline(curve, line)) last_line = line, ++rows;
  EXPECT_EQ(rows, 60);
  EXPECT_THAT(last_line, HasSubstr("60,1,1,returned,0.3000,1.000,1.000,0.2000,0.800,0.800,0.2750"));
}

TEST(DrillCurves, MalformedFilesNameTheLine) {
  TempFolder tmp;
  const fs::path file = tmp.path / "bad_outcomes.csv";
  std::ofstream(file) << "hit,returned,error_to_target\n1,1,0.2\n1,yes,0.1\n";
  std::ostringstream out, err;
  EXPECT_EQ(learn_curves_command({file.string()}, out, err), 1);
  EXPECT_THAT(err.str(), HasSubstr(file.string() + ":3: expected 0 or 1, got 'yes'"));
  std::ofstream(file) << "hit,error_to_target\n1,0.2\n";
  err.str("");
  EXPECT_EQ(learn_curves_command({file.string()}, out, err), 1);
  EXPECT_THAT(err.str(), HasSubstr("no column 'returned'"));
  std::ofstream(file) << "hit,returned,error_to_target,result\n1,1,0.2,0\n0,0,0,7\n";
  err.str("");
  EXPECT_EQ(learn_curves_command({file.string()}, out, err), 1);
  EXPECT_THAT(err.str(), HasSubstr(file.string() + ":3: result 7 is not a stroke result"));
  std::ofstream(file) << "hit,returned,error_to_target,result\n1,1,0.2,returned\n";
  err.str("");
  EXPECT_EQ(learn_curves_command({file.string()}, out, err), 1);
  EXPECT_THAT(err.str(), HasSubstr(file.string() + ":2: result is not an integer"));
  EXPECT_EQ(learn_curves_command({}, out, err), 2);
  EXPECT_EQ(learn_curves_command({"--bogus"}, out, err), 2);
}

}  // namespace
}  // namespace topspin::policy
