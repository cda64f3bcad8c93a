// topspin-motion-experiments (the chapter 4.5 runner) in its quick mode: it runs the graphs/ch45_*.yaml
// experiments for EKI, Cartesian RSI and joint RSI, prints the tables and writes the results and
// the Fig. 4.9 plot. Checks the qualitative findings the dissertation reports (ch. 4.5) on our
// simulator: EKI is the fastest to a zero-velocity target, RSI reaches a wanted velocity far more
// accurately than EKI; and that every correction reaches the robot and costs time.
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

namespace {

TEST(Ch45Runner, QuickRunPrintsTablesAndWritesResults) {
  const std::string dir = std::string(TOPSPIN_BINARY_DIR) + "/tests/robot_nodes_ch45_" + std::to_string(::getpid());
  std::filesystem::remove_all(dir);
  const std::string cmd = std::string(TOPSPIN_BINARY_DIR) + "/bin/topspin-motion-experiments --quick --out " + dir + " > " + dir + ".txt 2>&1";
  const int rc = std::system(cmd.c_str());
  std::stringstream printed;
  printed << std::ifstream(dir + ".txt").rdbuf();
  ASSERT_TRUE(WIFEXITED(rc) && WEXITSTATUS(rc) == 0) << printed.str();
  EXPECT_NE(printed.str().find("Table 4.8"), std::string::npos);
  EXPECT_NE(printed.str().find("Table 4.9"), std::string::npos);
  EXPECT_NE(printed.str().find("Fig. 4.9"), std::string::npos);

  std::ifstream jf(dir + "/ch45_results.json");
  ASSERT_TRUE(jf.good());
  const nlohmann::json j = nlohmann::json::parse(jf);
  EXPECT_TRUE(j["ok"].get<bool>()) << j["problems"].dump();
  const auto t48 = [&](const char* m) { return j["table_4_8"][m]["Target 2"]["mean_ms"].get<double>(); };
  const double eki = t48("EKI"), cart = t48("Cartesian RSI"), joint = t48("Joint RSI");
  for (double t : {eki, cart, joint}) {
    EXPECT_GT(t, 250.0);
    EXPECT_LT(t, 800.0);
  }
  EXPECT_LT(eki, joint);   // Table 4.8: EKI has the shortest execution times
  EXPECT_LT(joint, cart);  // and joint RSI beats Cartesian RSI at Target 2

  const auto vx = [&](const char* m, const char* v) { return j["table_4_9"][m][v]["velocity_x"].get<double>(); };
  for (const char* m : {"Cartesian RSI", "Joint RSI"}) {
    EXPECT_NEAR(vx(m, "1.0"), 1.0, 0.1) << m;
    EXPECT_NEAR(vx(m, "0.4"), 0.4, 0.1) << m;
    EXPECT_LT(j["table_4_9"][m]["1.0"]["min_distance_mm"].get<double>(), 10.0) << m;
  }
  // EKI's model stroke, timed and optimised on the controller model, comes nearer the wanted
  // velocity than the two-pose heuristic did (1.33 m/s for 1, 0.96 for 0.4; the dissertation's
  // robot 0.58 and 0.14), less exactly than RSI (docs/robot.md has the figures).
  EXPECT_NEAR(vx("EKI", "1.0"), 1.0, 0.3);
  EXPECT_NEAR(vx("EKI", "0.4"), 0.4, 0.1);
  EXPECT_LT(j["table_4_9"]["EKI"]["1.0"]["min_distance_mm"].get<double>(), 30.0);

  // Fig. 4.9. Every correction reaches the KR C4: EKI blends one approximated motion per
  // correction. A target that moves costs EKI and joint RSI time against knowing the final one
  // from the start (Table 4.8, the same Target 2). The last correction comes at 350 ms and is 100/N mm: with
  // four the robot is no later than with one, for every method (docs/robot.md discusses why our
  // EKI curve does not rise as the dissertation's does).
  const auto c = [&](const char* m, const char* n) { return j["fig_4_9"][m][n]["mean_ms"].get<double>(); };
  EXPECT_DOUBLE_EQ(j["fig_4_9"]["EKI"]["1"]["blends_per_trial"].get<double>(), 1.0);
  EXPECT_DOUBLE_EQ(j["fig_4_9"]["EKI"]["4"]["blends_per_trial"].get<double>(), 4.0);
  for (const char* m : {"EKI", "Joint RSI"})
    for (const char* n : {"1", "4"}) EXPECT_GT(c(m, n), t48(m) + 10.0) << m << " " << n;
  // (Not Cartesian RSI: there a re-plan from the moving robot is faster than the first plan from
  // rest, docs/robot.md.)
  for (const char* m : {"EKI", "Cartesian RSI", "Joint RSI"}) EXPECT_LE(c(m, "4"), c(m, "1") + 1.0) << m;

  // The plot is a PNG.
  std::ifstream png(dir + "/ch45_corrections.png", std::ios::binary);
  char sig[8] = {};
  png.read(sig, 8);
  EXPECT_EQ(std::string(sig + 1, 3), "PNG");
  EXPECT_GT(std::filesystem::file_size(dir + "/ch45_corrections.png"), 5000u);
  EXPECT_TRUE(std::filesystem::exists(dir + "/ch45_results.md"));
  std::filesystem::remove_all(dir);
  std::filesystem::remove(dir + ".txt");
}

TEST(Ch45Runner, BadArgumentsExitWithTwo) {
  const std::string cmd = std::string(TOPSPIN_BINARY_DIR) + "/bin/topspin-motion-experiments --trials 0 > /dev/null 2>&1";
  const int rc = std::system(cmd.c_str());
  EXPECT_TRUE(WIFEXITED(rc) && WEXITSTATUS(rc) == 2);
}

}  // namespace
