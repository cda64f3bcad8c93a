// `topspin calibrate-ball-model` on a seeded synthetic folder written in another frame (file z
// from the floor, x from the far end): recovers the known model, and the written fragment,
// extended by a graph, validates and sets the nodes' parameters. And: Ceres' glog output goes
// through the project's log (route_library_logging), not straight to stderr.
#include <gtest/gtest.h>
#include <spdlog/sinks/ostream_sink.h>
#include <unistd.h>

#include <ceres/ceres.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include <topspin/plugin_loader.h>
#include <topspin/runtime.h>

#include "ball_model_fit_synthetic.h"

namespace topspin::eval {
namespace {

namespace fs = std::filesystem;

constexpr double kFileTableHeight = 0.75;  // m, table surface above the file's z = 0

fs::path fresh_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("topspin_calib_ball_" + std::to_string(::getpid()) + "_" + name);
  fs::remove_all(d);
  fs::create_directories(d / "flights");
  return d;
}

TEST(CalibrateBallModel, RecoversTheModelAndTheFragmentIsPickedUp) {
  const BallModel truth = test::synthetic_truth_model();
  const auto flights = test::synthetic_flights(truth, 12, 21);
  const fs::path d = fresh_dir("cmd");
  for (std::size_t k = 0; k < flights.size(); ++k) {
    std::ofstream f(d / "flights" / ("f" + std::to_string(k) + ".csv"));
    f << "t,x,y,z\n";
    f.precision(9);
    for (const auto& s : flights[k].samples)
      f << s.t << "," << 2.74 - s.position.x() << "," << -s.position.y() << "," << s.position.z() + kFileTableHeight
        << "\n";
  }
  // One file the reader accepts but the fit cannot use: skipped with its reason.
  {
    std::ofstream f(d / "flights" / "short.csv");
    f << "t,x,y,z\n0,1,0,1\n0.01,1.05,0,1\n0.02,1.1,0,1\n";
  }
  const std::string source = "    params: {folder: flights, rotation: [-1, 0, 0, 0, -1, 0, 0, 0, 1], translation: [2.74, 0, -0.75]}\n";
  std::ofstream(d / "lab.yaml") << "settings: {clock: virtual}\nnodes:\n  flights:\n    type: eval/CsvFlightSource\n"
                                << source
                                << "  est: {type: estimation/PolyFit}\n  pred: {type: estimation/Predictor}\n"
                                   "edges:\n  - {from: flights.observations, to: est.observations}\n"
                                   "  - {from: est.state, to: pred.state}\n";
  PluginSet plugins;
  plugins.load_search_path();
  const PluginCommand* cmd = plugins.find_command("calibrate-ball-model");
  ASSERT_NE(cmd, nullptr);
  std::ostringstream out, err;
  const int rc = cmd->run({(d / "flights").string(), "--rotation", "[-1, 0, 0, 0, -1, 0, 0, 0, 1]", "--translation",
                           "[2.74, 0, -0.75]", "--position-sigma", "0.001", "--spin-prior", "200", "--graph",
                           (d / "lab.yaml").string(), "--out", (d / "model.yaml").string()},
                          out, err);
  ASSERT_EQ(rc, 0) << out.str() << err.str();
  const std::string o = out.str();
  EXPECT_NE(o.find("12 of 13 flights used"), std::string::npos) << o;
  EXPECT_NE(o.find("skipped short.csv: 3 samples, fewer than 10"), std::string::npos) << o;
  EXPECT_NE(o.find("before (defaults)"), std::string::npos) << o;
  EXPECT_NE(o.find("after (fitted)"), std::string::npos) << o;
  // The user's graph takes the fragment with one line.
  std::stringstream lab;
  lab << std::ifstream(d / "lab.yaml").rdbuf();
  std::ofstream(d / "lab_calibrated.yaml") << "extends: model.yaml\n" << lab.str();
  const ResolvedGraph g = validate_graph(parse_graph_file((d / "lab_calibrated.yaml").string()), plugins);
  std::map<std::string, const NodeDef*> by;
  for (const auto& n : g.nodes) by[n.name] = &n;
  const Params& pred = by.at("pred")->params;
  EXPECT_NEAR(pred.real("ball.k_d"), truth.k_d, 0.005);
  EXPECT_NEAR(pred.real("ball.k_m"), truth.k_m, 0.0005);
  EXPECT_NEAR(pred.real("bounce_restitution"), truth.restitution, 0.005);
  EXPECT_NEAR(pred.real("bounce_tangential"), truth.tangential, 0.01);
  EXPECT_NEAR(pred.real("bounce_spin_to_v"), truth.spin_to_v, 0.0005);
  EXPECT_FALSE(by.at("est")->params.has("ball.k_d"));  // PolyFit has no ball model: nothing written for it
  // The source's translation with the fitted table height is in the fragment, but a value the
  // extending graph sets itself wins (extends: semantics), so lab.yaml's own translation stays.
  std::stringstream frag;
  frag << std::ifstream(d / "model.yaml").rdbuf();
  EXPECT_NE(frag.str().find("translation: [2.74, 0, -0.76"), std::string::npos) << frag.str();
  // k_d, k_m are written once, as the ball group's settings, not per node.
  EXPECT_NE(frag.str().find("settings:\n  ball: {k_d: "), std::string::npos) << frag.str();
  EXPECT_EQ(frag.str().find("k_d", frag.str().find("nodes:")), std::string::npos) << frag.str();
  EXPECT_NEAR(by.at("flights")->params.reals("translation")[2], -kFileTableHeight, 1e-12);
  // Without the line the graph keeps the defaults.
  const ResolvedGraph plain = validate_graph(parse_graph_file((d / "lab.yaml").string()), plugins);
  for (const auto& n : plain.nodes)
    if (n.name == "pred") EXPECT_EQ(n.params.real("ball.k_d"), 0.0);
  // Usage errors.
  std::ostringstream o2, e2;
  EXPECT_EQ(cmd->run({(d / "flights").string(), "--fit", "drag,spin"}, o2, e2), 2);
  EXPECT_NE(e2.str().find("'spin' is not one of"), std::string::npos) << e2.str();
  EXPECT_EQ(cmd->run({(d / "flights").string(), "--no-such-option", "1"}, o2, e2), 2);
  // The source options are eval/CsvFlightSource's parameters: any other is refused while parsing.
  EXPECT_NE(e2.str().find("unknown option '--no-such-option'"), std::string::npos) << e2.str();
  EXPECT_EQ(cmd->run({(d / "flights").string(), "--min-sample", "3"}, o2, e2), 2);
  EXPECT_NE(e2.str().find("did you mean '--min-samples'?"), std::string::npos) << e2.str();
  fs::remove_all(d);
}

struct NanResidual {
  template <class T>
  bool operator()(const T* x, T* r) const {
    r[0] = x[0] / T(0.0) * T(0.0);  // deliberately non-finite
    return true;
  }
};

TEST(LibraryLogging, CeresWarningsReachTheProjectLogNotStderr) {
  route_library_logging("warn");
  std::ostringstream captured;
  auto logger = library_log();
  const auto saved = logger->sinks();
  logger->sinks() = {std::make_shared<spdlog::sinks::ostream_sink_mt>(captured)};
  auto solve = [] {
    double x = 1.0;
    ceres::Problem p;
    p.AddResidualBlock(new ceres::AutoDiffCostFunction<NanResidual, 1, 1>(new NanResidual), nullptr, &x);
    ceres::Solver::Options o;
    o.logging_type = ceres::SILENT;
    ceres::Solver::Summary s;
    ceres::Solve(o, &p, &s);
    return s.termination_type;
  };
  testing::internal::CaptureStderr();
  const auto termination = solve();
  const std::string err = testing::internal::GetCapturedStderr();
  EXPECT_EQ(termination, ceres::FAILURE);
  EXPECT_EQ(err.find("Error in evaluating the ResidualBlock"), std::string::npos) << err;
  EXPECT_NE(captured.str().find("Error in evaluating the ResidualBlock"), std::string::npos) << captured.str();
  EXPECT_NE(captured.str().find("[warning]"), std::string::npos) << captured.str();
  // At level off nothing is logged, and still nothing reaches stderr.
  captured.str("");
  route_library_logging("off");
  testing::internal::CaptureStderr();
  solve();
  EXPECT_EQ(testing::internal::GetCapturedStderr().find("ResidualBlock"), std::string::npos);
  EXPECT_EQ(captured.str(), "");
  logger->sinks() = saved;
  route_library_logging("warn");
}

}  // namespace
}  // namespace topspin::eval
