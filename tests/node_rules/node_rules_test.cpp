// Every rule over several parameters or over the connections of a shipped node type is checked by
// validation (NodeSpec::rule), not at configure: for each, a graph that breaks it is refused with
// one error that names the node, its type and the parameters, and the same graph with the rule
// kept validates (so the refusal is the rule's, not another mistake of the graph).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "topspin/graph.h"
#include "topspin/plugin_loader.h"

namespace topspin {
namespace {

using ::testing::HasSubstr;

class InertNode final : public Node {
 public:
  void configure(NodeContext&) override {}
};
class SpecFactory final : public NodeFactory {
 public:
  explicit SpecFactory(NodeSpec spec) : spec_(std::move(spec)) {}
  const NodeSpec& spec() const override { return spec_; }
  std::unique_ptr<Node> create() const override { return std::make_unique<InertNode>(); }

 private:
  NodeSpec spec_;
};

// The built plugins, plus test/Any: a source of any message type to feed required inputs.
class Types final : public NodeTypeRegistry {
 public:
  Types() : any_(NodeSpec("test/Any", "Publishes anything.").add_output(PortSpec{"out", "*", "", false, false})) {
    for (const char* name : {"core", "sim", "policy", "estimation", "eval", "robot", "vision"}) {
      const std::string file = std::string(TOPSPIN_TEST_PLUGIN_DIR) + "/libtopspin-" + name + ".so";
      if (std::filesystem::exists(file)) plugins_.load_file(file);
      else missing_.push_back(name);
    }
  }
  const NodeFactory* find(std::string_view type) const override {
    if (type == "test/Any") return &any_;
    return plugins_.find(type);
  }
  std::vector<std::string> type_names() const override {
    auto names = plugins_.type_names();
    names.push_back("test/Any");
    return names;
  }
  bool has(std::string_view type) const { return plugins_.find(type) != nullptr; }

 private:
  PluginSet plugins_;
  SpecFactory any_;
  std::vector<std::string> missing_;
};

const Types& types() {
  static const Types t;
  return t;
}

std::vector<Diagnostic> errors_of(const std::string& yaml) {
  try {
    validate_graph(parse_graph_text(yaml, "g.yaml"), types());
  } catch (const GraphError& e) {
    std::vector<Diagnostic> out;
    for (const auto& d : e.diagnostics())
      if (d.severity == Diagnostic::Severity::kError) out.push_back(d);
    return out;
  }
  return {};
}

// A node `n` of `type` with `params` (a YAML flow mapping body), fed on `inputs` by test/Any and,
// for `extra`, more nodes and edges (YAML lines).
std::string graph(const std::string& type, const std::string& params, const std::vector<std::string>& inputs = {},
                  const std::string& extra_nodes = "", const std::string& extra_edges = "") {
  std::string g = "nodes:\n  src: {type: test/Any}\n  n: {type: " + type + ", params: {" + params + "}}\n" + extra_nodes;
  g += "edges:\n";
  for (const auto& in : inputs) g += "  - {from: src.out, to: n." + in + "}\n";
  g += extra_edges;
  if (inputs.empty() && extra_edges.empty()) g += "  []\n";
  return g;
}

// `bad` breaks the rule, `good` keeps it: one error naming the node and `text`, then none.
// `good_inputs`: the inputs fed in the graph that keeps the rule (default: `inputs`).
void expect_rule(const std::string& type, const std::string& bad, const std::string& good, const std::string& text,
                 const std::vector<std::string>& inputs = {},
                 const std::optional<std::vector<std::string>>& good_inputs = std::nullopt) {
  if (!types().has(type)) GTEST_SKIP() << type << ": its plugin is not built";
  const auto refused = errors_of(graph(type, bad, inputs));
  ASSERT_EQ(refused.size(), 1u) << type << " {" << bad << "}: "
                                << (refused.empty() ? std::string("validated") : GraphError(refused).format());
  EXPECT_THAT(refused[0].message, HasSubstr("node 'n' (" + type + "): ")) << refused[0].format();
  EXPECT_THAT(refused[0].message, HasSubstr(text)) << refused[0].format();
  EXPECT_EQ(refused[0].where.line, 3) << refused[0].format();  // at the node's params
  const auto kept = errors_of(graph(type, good, good_inputs.value_or(inputs)));
  EXPECT_TRUE(kept.empty()) << type << " {" << good << "}: " << (kept.empty() ? "" : GraphError(kept).format());
}

// ---- sim ----------------------------------------------------------------------------------------

TEST(NodeRulesSim, BallWorldTruthRateIsAWholeNumberOfSteps) {
  expect_rule("sim/BallWorld", "truth_rate: 3000", "truth_rate: 2000",
              "parameter 'truth_rate' = 3000 Hz: its period must be a whole number of world steps (parameter 'step'");
  expect_rule("sim/BallWorld", "truth_rate: 1000, step: 0.0003", "truth_rate: 1000, step: 0.0005",
              "parameter 'truth_rate' = 1000 Hz: its period must be a whole number of world steps (parameter 'step' = 3e-04 s)");
}

TEST(NodeRulesSim, BallWorldGoalsArePairsOnTheOpponentsHalf) {
  expect_rule("sim/BallWorld", "goals: [1.0, 0.0]", "goals: [2.0, 0.0]",
              "parameter 'goals': (1, 0) is not on the opponent's half");
  expect_rule("sim/BallWorld", "goals: [2.0, 0.0, 2.2]", "goals: [2.0, 0.0, 2.2, 0.3]", "parameter 'goals'");
  // The opponent's half follows the table.
  expect_rule("sim/BallWorld", "goals: [2.9, 0.0]", "goals: [2.9, 0.0], table.length: 3.0",
              "parameter 'goals': (2.9, 0) is not on the opponent's half");
}

TEST(NodeRulesSim, BallWorldTakesRobotStateOrRacketNotBoth) {
  expect_rule("sim/BallWorld", "", "", "connect either robot_state or racket, not both", {"robot_state", "racket"},
              std::vector<std::string>{"racket"});
}

TEST(NodeRulesSim, BallWorldLauncherOptions) {
  expect_rule("sim/BallWorld", "source: human, topspin_spin_min: 500, topspin_spin_max: 100", "source: human",
              "source human: HumanOpponentOptions: topspin range");
  expect_rule("sim/BallWorld", "machine_target: [2.0, 0.0]", "machine_target: [0.6, 0.0]",
              "source ball_machine: BallMachineOptions: target must lie on the robot's half");
  expect_rule("sim/BallWorld", "source: dataset", "source: ball_machine",
              "source dataset needs parameter 'dataset_file'");
  expect_rule("sim/BallWorld", "dataset_ids: [1.5]", "dataset_ids: [1]", "parameter 'dataset_ids': 1.5 is not an integer id");
}

TEST(NodeRulesSim, CameraTakesRobotStateOrRacketNotBoth) {
  expect_rule("sim/Camera", "", "", "connect either robot_state or racket, not both", {"robot_state", "racket"},
              std::vector<std::string>{"robot_state"});
  expect_rule("sim/Camera", "player_racket_normal: [0, 0, 0]", "player_racket_normal: [-1, 0, 0]",
              "parameter 'player_racket_normal' must not be zero");
  // The shared logo group's rule (ball_logo_params.h).
  expect_rule("sim/Camera", "logo_angular_radius: 0.3, logo_key_half_width: 0.5",
              "logo_angular_radius: 0.6, logo_key_half_width: 0.5",
              "parameters 'logo_angular_radius' and 'logo_key_half_width': logo key_half_width must be in");
}

TEST(NodeRulesSim, ObservationModelRanges) {
  expect_rule("sim/ObservationModel", "hand_offset_min: 0.3, hand_offset_max: 0.2",
              "hand_offset_min: 0.2, hand_offset_max: 0.3", "parameter 'hand_offset_max' must be >= 'hand_offset_min'",
              {"truth"});
  expect_rule("sim/ObservationModel", "visible_min: [0, 0, 0], visible_max: [1, 0, 1]",
              "visible_min: [0, 0, 0], visible_max: [1, 1, 1]", "parameters 'visible_min' and 'visible_max'", {"truth"});
}

TEST(NodeRulesSim, ScriptedRacketRanges) {
  expect_rule("sim/ScriptedRacket", "racket_speeds: []", "racket_speeds: [2]", "parameter 'racket_speeds' must not be empty",
              {"truth"});
  expect_rule("sim/ScriptedRacket", "min_pitch: 0.5, max_pitch: 0.5", "min_pitch: 0.4, max_pitch: 0.5",
              "parameter 'min_pitch' must be below 'max_pitch'", {"truth"});
  expect_rule("sim/ScriptedRacket", "goals: [2.4]", "goals: [2.4, 0]", "parameter 'goals'", {"truth"});
}

// ---- policy -------------------------------------------------------------------------------------

TEST(NodeRulesPolicy, GoalsArePairsOnTheOpponentsHalf) {
  expect_rule("policy/OneStepWorld", "goals: [1.2, 0]", "goals: [2.2, 0]",
              "parameter 'goals': (1.2, 0) is not on the opponent's half", {"target"});
  expect_rule("policy/OneStepWorld", "goals: [2.2]", "goals: [2.2, 0.1]", "parameter 'goals' must hold pairs x, y",
              {"target"});
  expect_rule("policy/LearnedStroke", "goals: [2.2, 0.9]", "goals: [2.2, 0.7]",
              "parameter 'goals': (2.2, 0.9) is not on the opponent's half", {"trajectory"});
}

TEST(NodeRulesPolicy, LearnedStrokeParameters) {
  const std::vector<std::string> in{"trajectory"};
  expect_rule("policy/LearnedStroke", "mode: frozen", "mode: learn", "parameter 'mode' = frozen needs parameter 'load_path'", in);
  expect_rule("policy/LearnedStroke", "state_components: [1, 1, 1, 1, 1, 1, 1, 1, 2]",
              "state_components: [1, 1, 1, 1, 1, 1, 1, 1, 0]", "parameter 'state_components': each is 0 or 1", in);
  expect_rule("policy/LearnedStroke", "critic_hidden: [64, 0.5]", "critic_hidden: [64, 32]",
              "parameter 'critic_hidden': layer widths are integers 1-4096", in);
  expect_rule("policy/LearnedStroke", "base: none, box_lower: [-30, -30, -1]", "base: none, box_lower: [-30, -30, 0.5]",
              "parameter 'box_lower': the racket speed bound must be >= 0", in);
}

TEST(NodeRulesPolicy, RuleStrokesCheckTheirOptions) {
  expect_rule("policy/HeuristicStroke", "target: [1.0, 0]", "target: [2.0, 0]", "heuristic stroke: ", {"trajectory"});
  expect_rule("policy/ModelStroke", "target: [1.0, 0]", "target: [2.0, 0]", "ModelStrokeOptions: ", {"trajectory"});
}

// ---- estimation ---------------------------------------------------------------------------------

TEST(NodeRulesEstimation, WhatTheLibraryEstimatorsRefuse) {
  const std::vector<std::string> in{"observations"};
  expect_rule("estimation/PolyFit", "degree: 3, min_observations: 3", "degree: 3, min_observations: 4",
              "min_observations must exceed degree", in);
  expect_rule("estimation/PolyFit", "window: 5, min_observations: 6", "window: 6, min_observations: 6",
              "window must be >= min_observations", in);
  expect_rule("estimation/LmOptimizer", "window: 5, min_observations: 6", "window: 6, min_observations: 6",
              "window must be >= min_observations", in);
  expect_rule("estimation/CurveFit", "min_observations: 8, max_observations: 6",
              "min_observations: 6, max_observations: 6", "max_observations must be >= min_observations", in);
  expect_rule("estimation/OutlierFilter", "degree: 3, queue_size: 3", "degree: 3, queue_size: 4",
              "queue_size must be >= degree + 1", in);
  expect_rule("estimation/MagnusSpin", "min_observations: 30, max_observations: 20",
              "min_observations: 20, max_observations: 20", "max_observations must be >= min_observations", in);
  expect_rule("estimation/MagnusSpin", "prior_weight: cross_validation, cv_row_weights: []",
              "prior_weight: cross_validation, cv_row_weights: [0.1]", "cv_row_weights must name at least one row weight",
              in);
  expect_rule("estimation/MagnusSpin", "prior_weight: cross_validation, cv_row_weights: [0.1, 0]",
              "prior_weight: cross_validation, cv_row_weights: [0.1, 0.001]", "cv_row_weights", in);
  expect_rule("estimation/MagnusSpin", "prior_weight: cross_validation, cv_holdout_fraction: 0.7",
              "prior_weight: cross_validation, cv_holdout_fraction: 0.5", "cv_holdout_fraction", in);
}

// ---- eval ---------------------------------------------------------------------------------------

TEST(NodeRulesEval, PredictionEvaluatorCutoffsAndPairs) {
  expect_rule("eval/PredictionEvaluator", "cutoff_names: [a, b], cutoff_x: [1.0], main_cutoff: a",
              "cutoff_names: [a], cutoff_x: [1.0], main_cutoff: a",
              "parameters 'cutoff_names' and 'cutoff_x' must have the same length", {"predictions"});
  expect_rule("eval/PredictionEvaluator", "cutoff_names: [a], cutoff_x: [1.0], main_cutoff: b",
              "cutoff_names: [a], cutoff_x: [1.0], main_cutoff: a", "parameter 'main_cutoff' = 'b' is not one of", {"predictions"});
  expect_rule("eval/PredictionEvaluator", "display_names: [ekf]", "display_names: [ekf=EKF]",
              "parameter 'display_names': entries are 'a=b', not 'ekf'", {"predictions"});
}

TEST(NodeRulesEval, CsvFlightSourceFormatAndLabels) {
  expect_rule("eval/CsvFlightSource", "folder: ., delimiter: ab", "folder: ., delimiter: semicolon",
              "parameter 'delimiter' must be one character");
  expect_rule("eval/CsvFlightSource", "folder: ., label: index_column", "folder: ., label: parent_folder",
              "label: index_column needs an index file (index)");
}

TEST(NodeRulesEval, FlightMergeAliasesNameASession) {
  expect_rule("eval/FlightMerge", "sessions: [a], session_aliases: [x=b]", "sessions: [a], session_aliases: [x=a]",
              "parameter 'session_aliases': entries are 'node=session' with a session of parameter 'sessions', not 'x=b'",
              {"observations"});
}

// ---- robot --------------------------------------------------------------------------------------

TEST(NodeRulesRobot, RangesBetweenTwoParameters) {
  expect_rule("robot/StrokeSweep", "lead: 0.3, stop_before: 0.3", "lead: 0.3, stop_before: 0.2",
              "parameter 'stop_before' must be below 'lead'");
  expect_rule("robot/MotionPlanner", "correction_window_deg: 1, window_margin_deg: 2",
              "correction_window_deg: 3, window_margin_deg: 2", "parameter 'correction_window_deg' must exceed");
  expect_rule("robot/MotionPlanner", "start_joints: [0, 0, 0]", "start_joints: []",
              "parameter 'start_joints' needs 6 values (or none)");
  expect_rule("robot/KukaSimulator", "start_joints: [0, 0, 0]", "start_joints: []",
              "parameter 'start_joints' needs 6 values (or none)");
}

// The ready pose is solved by inverse kinematics and the planner core checks its options (the
// ready pose against the limits, margins and the collision model) while the graph is validated.
TEST(NodeRulesRobot, MotionPlannerReadyPoseAndOptions) {
  expect_rule("robot/MotionPlanner", "ready_position: [2.5, 0.0, 0.25]", "ready_position: [0.05, 0.05, 0.25]",
              "parameters 'ready_position'/'ready_rpy_deg': the ready pose is ");
  expect_rule("robot/MotionPlanner", "collision_margin: 0.2", "collision_margin: 0.1",
              "parameters 'ready_position', 'ready_rpy_deg', 'position_margin_deg', 'correction_window_deg', "
              "'window_margin_deg', 'collision_margin', 'floor_z', 'cycle', the limit fractions and the robot model: "
              "MotionPlannerOptions: ready pose in collision: racket_rim_5 within 0.1580 m of table (margin 0.200 m)");
}

TEST(NodeRulesRobot, KukaEkiStrategyAndReadyPose) {
  expect_rule("robot/KukaEki", "first_guess_lead: 0.1, stroke_lead: 0.2", "first_guess_lead: 0.3, stroke_lead: 0.2",
              "parameters 'first_guess_lead', 'stroke_lead', 'max_corrections', 'min_correction', 'preparation_time', "
              "'before_time', 'after_time', 'min_offset': ApproxPtpOptions: first_guess_lead_s must exceed stroke_lead_s");
  expect_rule("robot/KukaEki", "ready_position: [2.5, 0.0, 0.25]", "ready_position: [0.05, 0.05, 0.25]",
              "parameter 'ready_position': the ready pose is ");
}

TEST(NodeRulesRobot, KukaRsiProtocolOptions) {
  expect_rule("robot/KukaRsi", "sen_type: \"\"", "sen_type: ImFree",
              "parameters 'sen_type', 'correction', 'precision': RsiProtocolOptions: sen_type must have 1..64 characters");
  expect_rule("robot/KukaRsi", "ethernet_config: /nonexistent/TopspinRsiEthernet.xml", "ethernet_config: \"\"",
              "parameter 'ethernet_config': cannot open '/nonexistent/TopspinRsiEthernet.xml'");
}

// ---- vision -------------------------------------------------------------------------------------

TEST(NodeRulesVision, DetectorRankRangesAndLogoOptions) {
  expect_rule("vision/DetectorUpdated", "rank_area: [10, 5, 20, 30]", "rank_area: [5, 10, 20, 30]",
              "parameter 'rank_area': needs zero_low <= ideal_low <= ideal_high <= zero_high", {"frames"});
  expect_rule("vision/LogoDetector", "reference_crops: 5, min_reference_crops: 6",
              "reference_crops: 6, min_reference_crops: 6", "min_reference_crops must be in 1..reference_crops",
              {"crops"});
}

}  // namespace
}  // namespace topspin
