// policy/LearnedStroke — the stroke policy that learns online from the referee
// (dissertation Appendix C: APRG, with PRG, DDPG and TD3 selectable).
//   consumes  trajectory : topspin.PredictedTrajectory   predictions, refined during each flight
//             outcome    : topspin.StrokeOutcome          the referee's verdict (optional input)
//   produces  target     : topspin.StrokeTarget           one per prediction (same stamp)
//   params    mode (learn | frozen), training (auto | synchronous | background), algorithm,
//             goals (the goal schedule, cycled per stroke), load_path / save_path, the network
//             and training hyperparameters, the safe action box, the warm-up and exploration
//             noise; for the closed loop: base (the heuristic stroke as the policy's origin, the
//             learner's actions residuals on it), commit_before_hit (hold the action the robot
//             executes), referee_goals, state_clip_sigma, state_components, extrapolate_out,
//             min_hit_height / max_hit_delay / min_hit_height_band (policy/ModelStroke's later hit
//             of a low rising ball, for every base, kept steady within a flight), reach_check /
//             reach_step / max_reach_delay with the robot model parameters (the planner's: a
//             stroke robot/MotionPlanner would refuse is met later along the flight where it
//             passes), late_miss_is_failure (a miss of a stroke that passed that check is the
//             robot's lateness: learned or not); the ball physics group of the return model and
//             the later hit (domain_params/ball_physics_params.h: ball.k_d, ball.k_m, ball.gravity,
//             ball.radius, ...: the estimators' group, the graph's settings.ball) (docs/learning.md section 11).
// A drill is "the rally graph with policy/LearnedStroke and a goal schedule": goals [2.0, 0]
// for serve, [2.4, 0] for I-/V-play and the ball machine, [2.2, -0.3, 2.2, 0.3] for X-play.
// Training: synchronous in virtual time (deterministic; the clock stands still meanwhile),
// on a worker thread in real time (the callbacks never wait for it); see online_learner.h.
// Saving: at stop(), when save_path is set (networks, Adam states, buffer, normalisation,
// hyperparameters, format version, checksum); loading at configure() from load_path, refusing
// a corrupt file or one whose algorithm, layer sizes, activation or action box differ.
#include <topspin/domain_params/ball_physics_params.h>
#include <topspin/domain_params/table_params.h>
#include <topspin/domain_params/torch_params.h>
#include <topspin/plugin.h>

#include <algorithm>
#include <chrono>
#include <deque>

#include "policy_nodes.h"
#include "stroke_messages.h"
#include "topspin/policy/heuristic_stroke.h"
#include "topspin/policy/model_stroke.h"
#include "topspin/policy/online_learner.h"
#include "topspin/robot/motion_planner.h"
#include "topspin/robot/racket_frames.h"
#include "topspin/domain_params/robot_model_params.h"

namespace topspin::policy {
namespace {

std::vector<int> layers_from(const std::vector<double>& v, const std::string& what) {
  std::vector<int> out;
  for (double x : v) {
    if (x != std::floor(x) || x < 1 || x > 4096) throw std::invalid_argument(what + ": layer widths are integers 1-4096");
    out.push_back(static_cast<int>(x));
  }
  if (out.empty()) throw std::invalid_argument(what + ": at least one hidden layer");
  return out;
}

class LearnedStrokeNode final : public Node {
 public:
  static constexpr Input<msg::PredictedTrajectory> kTrajectory{"trajectory", "Predicted flight to the hitting plane."};
  static constexpr Input<msg::StrokeOutcome> kOutcome{"outcome", "The referee's verdict on each stroke.", true};
  static constexpr Output<msg::StrokeTarget> kTarget{"target", "Racket pose and velocity at hitting time."};

  static NodeSpec spec() {
    const LearnerOptions d = default_options(Algorithm::kAprg);
    auto deg3 = [](const ActionVector& a) {
      return std::vector<double>{rad_to_deg(a(0)), rad_to_deg(a(1)), a(2)};
    };
    NodeSpec spec = NodeSpec("policy/LearnedStroke",
                    "Stroke policy learned online from the referee's outcomes (APRG, PRG, DDPG or TD3).")
        .input(kTrajectory)
        .input(kOutcome)
        .output(kTarget)
        .param(ParamSpec::choice("mode", "learn", {"learn", "frozen"})
                   .doc("learn: explore and train; frozen: play the loaded policy unchanged (needs load_path)."))
        .param(ParamSpec::choice("training", "auto", {"auto", "synchronous", "background"})
                   .doc("auto: synchronous in virtual time (deterministic), background thread in real time."))
        .param(ParamSpec::choice("algorithm", "aprg", {"aprg", "prg", "ddpg", "td3"}).doc("Learning algorithm."))
        .param(ParamSpec::reals("goals", {2.4, 0.0}).unit("m")
                   .doc("Goal schedule x0, y0, x1, y1, ... on the opponent's half, cycled per stroke."))
        .param(ParamSpec::path("load_path", "").doc("Saved policy to start from (empty: learn from scratch)."))
        .param(ParamSpec::path("save_path", "").output().doc("Where to save the policy at the end of the run (empty: not saved)."))
        .param(ParamSpec::reals("critic_hidden", {64, 64}).doc("Hidden layer widths of the critic(s)."))
        .param(ParamSpec::reals("actor_hidden", {64, 64}).doc("Hidden layer widths of the actor."))
        .param(ParamSpec::integer("critic_ensemble", d.critic_ensemble).min(1).max(16)
                   .doc("APRG/PRG: critics in the ensemble (their mean prediction is used)."))
        .param(ParamSpec::boolean("normalize_actions", d.normalize_actions)
                   .doc("The critics see the action standardised with the warm-up actions' statistics."))
        .param(ParamSpec::choice("activation", to_string(d.activation), {"tanh", "relu", "elu"}).doc("Hidden activation."))
        .param(ParamSpec::real("critic_lr", d.critic_lr).range(1e-6, 1).doc("Adam learning rate of the critic(s)."))
        .param(ParamSpec::real("actor_lr", d.actor_lr).range(1e-6, 1).doc("Adam learning rate of the actor."))
        .param(ParamSpec::integer("batch_size", d.batch_size).min(1).max(65536).doc("Minibatch size."))
        .param(ParamSpec::integer("train_steps", d.train_steps).min(0).max(100000).doc("Minibatch updates between strokes."))
        .param(ParamSpec::integer("warmup_strokes", d.warmup_episodes).min(1).doc("Strokes of the warm-up (safe action + noise)."))
        .param(ParamSpec::reals("safe_action", deg3(d.safe_action)).size(3).doc("Safe action: yaw deg, pitch deg, speed m/s."))
        .param(ParamSpec::reals("box_lower", deg3(d.box.lower)).size(3).doc("Safe box lower corner: yaw deg, pitch deg, speed m/s."))
        .param(ParamSpec::reals("box_upper", deg3(d.box.upper)).size(3).doc("Safe box upper corner: yaw deg, pitch deg, speed m/s."))
        .param(ParamSpec::reals("warmup_noise", deg3(d.warmup_noise)).size(3).min(0)
                   .doc("Standard deviation of the warm-up noise: yaw deg, pitch deg, speed m/s."))
        .param(ParamSpec::reals("explore_noise", deg3(d.explore_noise)).size(3).min(0)
                   .doc("Standard deviation of the exploration noise after the warm-up."))
        .param(ParamSpec::integer("post_opt_steps", d.post_opt_steps).min(0).max(1000).doc("APRG post-optimisation steps."))
        .param(ParamSpec::real("post_opt_step", d.post_opt_step).positive().doc("APRG post-optimisation step size (box units per m)."))
        .param(ParamSpec::real("height_weight", d.height_weight).min(0).doc("alpha of the reward -|g - g_a| - alpha h."))
        .param(ParamSpec::reals("goal_region", {d.goal_region.lower.x(), d.goal_region.lower.y(), d.goal_region.upper.x(),
                                                d.goal_region.upper.y()})
                   .size(4).unit("m").doc("x_min, y_min, x_max, y_max of the goals the actor is trained for."))
        .param(ParamSpec::real("goal_resample", d.goal_resample).range(0, 1)
                   .doc("APRG/PRG: share of actor training samples with a goal drawn from goal_region."))
        .param(ParamSpec::integer("policy_delay", d.policy_delay).min(1).max(100).doc("TD3: critic updates per actor update."))
        .param(ParamSpec::choice("base", "none", {"none", "heuristic", "model"})
                   .doc("none: the learner's actions are absolute strokes (safe_action, box in absolute units). heuristic: "
                        "they are residuals on the heuristic stroke of Appendix B VI (topspin_spin_y ... speed below, yaw "
                        "aimed at the mean goal of the schedule): safe_action 0 = the heuristic's stroke, the warm-up is "
                        "the heuristic plus noise, box bounds the residual and absolute_box the executed stroke. model: "
                        "the same with policy/ModelStroke's stroke for the mean goal (model_speeds, the ball physics k_d, "
                        "k_m, gravity, radius; the rubber of domain/racket_rebound.h) as the base."))
        .param(ParamSpec::reals("model_speeds", ModelStrokeOptions{}.speeds).unit("m/s").range(0.05, 5.0)
                   .doc("base model: racket speeds to try (policy/ModelStroke's speeds)."))
        .param(ParamSpec::real("topspin_spin_y", HeuristicOptions{}.topspin_spin_y).unit("rad/s").max(0)
                   .doc("base heuristic: topspin end point (w_y at the hitting plane)."))
        .param(ParamSpec::real("topspin_pitch_deg", 28.0).unit("deg").range(-80, 80).doc("base heuristic: pitch at the topspin end point."))
        .param(ParamSpec::real("backspin_spin_y", HeuristicOptions{}.backspin_spin_y).unit("rad/s").min(0)
                   .doc("base heuristic: backspin end point."))
        .param(ParamSpec::real("backspin_pitch_deg", -40.0).unit("deg").range(-80, 80).doc("base heuristic: pitch at the backspin end point."))
        .param(ParamSpec::real("yaw_gain", HeuristicOptions{}.yaw_gain).range(-2, 2).doc("base heuristic: yaw gain."))
        .param(ParamSpec::real("speed", HeuristicOptions{}.speed).unit("m/s").range(0.05, 5.0).doc("base heuristic: racket speed."))
        .param(ParamSpec::reals("absolute_box_lower", deg3(d.box.lower)).size(3)
                   .doc("base heuristic: executed strokes are clamped into this box: yaw deg, pitch deg, speed m/s."))
        .param(ParamSpec::reals("absolute_box_upper", deg3(d.box.upper)).size(3).doc("base heuristic: upper corner."))
        .param(ParamSpec::real("commit_before_hit", 0.0).unit("s").range(0, 2)
                   .doc("Once the predicted hitting time is closer than this, the flight's stroke action is kept (the robot "
                        "is executing it; the motion planner refuses late changes) and only the state is refined: the "
                        "action learned from is the one executed. 0: every prediction may change the action."))
        .param(ParamSpec::real("state_clip_sigma", 0.0).min(0)
                   .doc("The policy sees the state clipped to the warm-up's mean +- this many standard deviations (early, "
                        "noisy predictions); 0: unclipped."))
        .param(ParamSpec::reals("state_components", std::vector<double>(9, 1.0)).size(9)
                   .doc("1: the learner sees this state component (position x y z, velocity x y z, spin x y z), 0: it "
                        "does not (for estimates that are mostly noise)."))
        .param(ParamSpec::boolean("referee_goals", false)
                   .doc("The goal schedule advances per referee outcome (the referee cycles its goals per robot stroke) "
                        "and each transition is learned with the outcome's target; false: per new flight, scheduled goal."))
        .param(ParamSpec::boolean("extrapolate_out", true)
                   .doc("A hit that never touched the table is learned with its landing extrapolated from the velocity "
                        "after the hit (drag-free) instead of as a failure."))
        .param(ParamSpec::boolean("miss_is_failure", true)
                   .doc("Learn from strokes without racket contact (missed or refused by the robot layer) as failures."))
        .param(ParamSpec::boolean("late_miss_is_failure", true)
                   .doc("With reach_check: a miss whose last stroke passed the planner's hitting-state check (the robot "
                        "came late: not the action's doing) is learned as a failure too; false: it is not learned. A "
                        "stroke the check refused stays a failure."))
        .param(ParamSpec::real("min_hit_height", 0.0).unit("m").range(0, 1)
                   .doc("As policy/ModelStroke's: a rising ball lower than this above the table at the hitting plane is met "
                        "later along its flight (by the ball physics group's flight model: ball.k_d, ball.k_m, ball.gravity), where it is "
                        "this high; the learner sees the state there (0: off)."))
        .param(ParamSpec::real("max_hit_delay", ModelStrokeOptions{}.max_hit_delay).unit("s").range(0, 0.3)
                   .doc("At most this long after the plane crossing."))
        .param(ParamSpec::real("min_hit_height_band", ModelStrokeOptions{}.min_hit_height_band).unit("m").range(0, 0.2)
                   .doc("Hysteresis of min_hit_height within a flight (ModelStrokeOptions::min_hit_height_band): a ball "
                        "met later stays met later until it is this much higher at the plane, and the other way round."))
        .param(ParamSpec::boolean("reach_check", false)
                   .doc("Check each stroke as robot/MotionPlanner will (inverse kinematics, joint bounds, collisions, joint "
                        "velocities at the hit; the robot model parameters below must be the planner's). A stroke it would "
                        "refuse is moved later along the ball's flight (nearer the robot), in steps of reach_step up to "
                        "max_reach_delay, to the first point where it passes; the action is recomputed for the ball "
                        "there and the learner sees that state. None passes: the original stroke (refused, learned as "
                        "a failure)."))
        .param(ParamSpec::real("reach_step", 0.02).unit("s").range(0.004, 0.1).doc("Step of the reach search."))
        .param(ParamSpec::real("max_reach_delay", 0.1).unit("s").range(0, 0.3)
                   .doc("The reach search goes at most this far past the hitting point."))
        .param(ParamSpec::real("roll_deg", 0.0).unit("deg").range(-180, 180).doc("Racket roll (x angle) at y = 0."))
        .param(ParamSpec::real("roll_per_m_deg", 0.0).unit("deg/m").range(-360, 360).doc("Roll change per metre of hitting y."))
        .param(ParamSpec::integer("seed", 0).min(0).doc("Seed of the networks and the exploration; 0: the node's graph seed."));
    // The return model's and the later hit's flight; its radius is also the rubber's contact
    // radius and the racket centre's offset behind the ball centre.
    domain_params::add_ball_physics_params(spec);
    domain_params::add_torch_params(spec);
    domain_params::add_robot_model_params(spec);
    domain_params::add_table_params(spec, /*surface_z_supported=*/false);  // the model base's return flight
    spec.rule(check_params);
    return spec;
  }

  // The learner's options for validated parameters (`graph_seed`: the node's seed, used when the
  // parameter seed is 0), checked (LearnerOptions::validate).
  static LearnerOptions learner_options_from(const Params& p, std::uint64_t graph_seed) {
    LearnerOptions o = default_options(algorithm_from_string(p.text("algorithm")));
    o.critic_hidden = layers_from(p.reals("critic_hidden"), "parameter 'critic_hidden'");
    o.actor_hidden = layers_from(p.reals("actor_hidden"), "parameter 'actor_hidden'");
    o.activation = activation_from_string(p.text("activation"));
    o.critic_ensemble = static_cast<int>(p.integer("critic_ensemble"));
    o.normalize_actions = p.boolean("normalize_actions");
    o.critic_lr = p.real("critic_lr");
    o.actor_lr = p.real("actor_lr");
    o.batch_size = static_cast<int>(p.integer("batch_size"));
    o.train_steps = static_cast<int>(p.integer("train_steps"));
    o.warmup_episodes = static_cast<int>(p.integer("warmup_strokes"));
    o.safe_action = action_from_degrees(p.reals("safe_action"));
    o.box.lower = action_from_degrees(p.reals("box_lower"));
    o.box.upper = action_from_degrees(p.reals("box_upper"));
    o.warmup_noise = action_from_degrees(p.reals("warmup_noise"));
    o.explore_noise = action_from_degrees(p.reals("explore_noise"));
    o.post_opt_steps = o.algorithm == Algorithm::kAprg ? static_cast<int>(p.integer("post_opt_steps")) : 0;
    o.post_opt_step = p.real("post_opt_step");
    o.height_weight = p.real("height_weight");
    const auto& gr = p.reals("goal_region");
    o.goal_region.lower = GoalVector(gr[0], gr[1]);
    o.goal_region.upper = GoalVector(gr[2], gr[3]);
    o.goal_resample = parametrized_reward(o.algorithm) ? p.real("goal_resample") : 0.0;
    o.policy_delay = static_cast<int>(p.integer("policy_delay"));
    const std::int64_t seed = p.integer("seed");
    o.seed = seed > 0 ? static_cast<std::uint64_t>(seed) : graph_seed;
    o.validate();
    return o;
  }

  // The model of the return (the model base's stroke, the later hit) for validated parameters,
  // aiming at the mean of `goals`.
  static ModelStrokeOptions return_model_from(const Params& p, const std::vector<GoalVector>& goals) {
    ModelStrokeOptions model;
    model.speeds = p.reals("model_speeds");
    model.table = domain_params::table_from_params(p);
    model.flight = domain_params::ball_physics_from_params(p);
    model.rubber.radius = model.flight.radius;
    model.min_hit_height = p.real("min_hit_height");
    model.max_hit_delay = p.real("max_hit_delay");
    model.min_hit_height_band = p.real("min_hit_height_band");
    GoalVector mean = GoalVector::Zero();
    for (const auto& g : goals) mean += g;
    model.target = mean / static_cast<double>(goals.size());
    return model;
  }

  // The base heuristic's options for validated parameters, aiming at `target`.
  static HeuristicOptions base_heuristic_from(const Params& p, const GoalVector& target) {
    HeuristicOptions h;
    h.target = target;
    h.topspin_spin_y = p.real("topspin_spin_y");
    h.topspin_pitch = deg_to_rad(p.real("topspin_pitch_deg"));
    h.backspin_spin_y = p.real("backspin_spin_y");
    h.backspin_pitch = deg_to_rad(p.real("backspin_pitch_deg"));
    h.yaw_gain = p.real("yaw_gain");
    h.speed = p.real("speed");
    return h;
  }

  // Every rule over the parameters that configure() relies on: validation runs it, so a graph
  // that validates builds this node.
  static void check_params(const Params& p) {
    const LearnerOptions o = learner_options_from(p, 1);
    const std::vector<GoalVector> goals = goals_from_param(p.reals("goals"));
    for (double m : p.reals("state_components"))
      if (m != 0.0 && m != 1.0) throw std::invalid_argument("parameter 'state_components': each is 0 or 1");
    const ModelStrokeOptions model = return_model_from(p, goals);
    model.validate();
    if (p.boolean("reach_check")) {
      try {
        const domain::RobotModel robot = domain_params::robot_model_from_params(p);
        (void)robot::MotionPlanner(robot, robot::default_motion_planner_options(robot));
      } catch (const std::invalid_argument& e) {
        throw std::invalid_argument(std::string("reach_check: ") + e.what());
      }
    }
    if (const std::string base = p.text("base"); base != "none") {
      if (base == "heuristic") base_heuristic_from(p, model.target).validate();
      ActionBox box;
      box.lower = action_from_degrees(p.reals("absolute_box_lower"));
      box.upper = action_from_degrees(p.reals("absolute_box_upper"));
      box.validate();
      if (box.lower(kSpeed) < 0) throw std::invalid_argument("parameter 'absolute_box_lower': the speed bound must be >= 0");
    } else if (o.box.lower(kSpeed) < 0) {
      throw std::invalid_argument("parameter 'box_lower': the racket speed bound must be >= 0 (base none: absolute actions)");
    }
    if (p.text("mode") == "frozen" && p.text("load_path").empty())
      throw std::invalid_argument("parameter 'mode' = frozen needs parameter 'load_path'");
  }

  void configure(NodeContext& ctx) override {
    const Params& p = ctx.params();
    const LearnerOptions o = learner_options_from(p, ctx.seed());  // valid: check_params, a rule of the spec
    miss_is_failure_ = p.boolean("miss_is_failure");
    late_miss_is_failure_ = p.boolean("late_miss_is_failure");
    roll_.offset = deg_to_rad(p.real("roll_deg"));
    roll_.per_metre = deg_to_rad(p.real("roll_per_m_deg"));
    radius_ = domain_params::ball_physics_from_params(p).radius;
    save_path_ = p.text("save_path");
    set_torch_threads(domain_params::torch_threads_from_params(p));

    OnlineLearnerOptions ol;
    ol.goals = goals_from_param(p.reals("goals"));
    commit_ = p.real("commit_before_hit");
    referee_goals_ = p.boolean("referee_goals");
    ol.goal_per_outcome = referee_goals_;
    extrapolate_out_ = p.boolean("extrapolate_out");
    ol.state_clip_sigma = p.real("state_clip_sigma");
    {
      const auto& m = p.reals("state_components");  // each 0 or 1: check_params
      for (int i = 0; i < kStateDim; ++i) ol.state_mask(i) = m[static_cast<std::size_t>(i)];
    }
    // The physical model of the return: the model base's stroke and the later hit.
    const ModelStrokeOptions model = return_model_from(p, ol.goals);
    later_ = model;
    if (p.boolean("reach_check")) {
      reach_step_ = p.real("reach_step");
      max_reach_delay_ = p.real("max_reach_delay");
      robot_ = std::make_unique<domain::RobotModel>(domain_params::robot_model_from_params(p));
      const robot::MotionPlannerOptions po = robot::default_motion_planner_options(*robot_);
      ready_q_ = po.ready_q;
      reach_ = std::make_unique<robot::MotionPlanner>(*robot_, po);
    }
    if (const std::string base = p.text("base"); base != "none") {
      // The base stroke aims at the mean goal of the schedule; executed strokes are clamped
      // into absolute_box.
      ol.absolute_box.lower = action_from_degrees(p.reals("absolute_box_lower"));
      ol.absolute_box.upper = action_from_degrees(p.reals("absolute_box_upper"));
      if (base == "heuristic") {
        const HeuristicOptions h = base_heuristic_from(p, model.target);
        ol.base_policy = [h](const StateVector& s) { return heuristic_stroke(s, h).action; };
      } else {
        ol.base_policy = [model](const StateVector& s) { return model_stroke(s, model).action; };
      }
    }
    ol.exploration_seed = o.seed ^ 0xE5A1ull;
    const std::string mode = p.text("mode"), training = p.text("training");
    if (mode == "frozen") ol.mode = OnlineLearnerOptions::Mode::kFrozen;
    else if (training == "synchronous" || (training == "auto" && !ctx.realtime())) ol.mode = OnlineLearnerOptions::Mode::kSynchronous;
    else ol.mode = OnlineLearnerOptions::Mode::kBackground;
    mode_text_ = mode == "frozen" ? "frozen" : (ol.mode == OnlineLearnerOptions::Mode::kSynchronous ? "synchronous" : "background");

    const std::string& load = p.text("load_path");
    std::unique_ptr<Learner> learner;
    if (!load.empty()) {
      learner = Learner::load(load, &o);  // a refusal names the file
      ctx.log().info("loaded policy {} ({} episodes, {} updates)", load, learner->episodes(), learner->updates());
    } else {
      learner = std::make_unique<Learner>(o);
    }
    online_ = std::make_unique<OnlineLearner>(std::move(learner), ol);

    ctx.on(kTrajectory, [this, &ctx](const msg::PredictedTrajectory& pred, Time stamp) { on_prediction(ctx, pred, stamp); });
    ctx.on(kOutcome, [this, &ctx](const msg::StrokeOutcome& out, Time) { on_outcome(ctx, out); });
  }

  void stop(NodeContext& ctx) override {
    if (!online_) return;
    online_->stop();
    const OnlineStats s = online_->stats();
    ctx.report("mode", mode_text_);
    ctx.report("strokes", s.strokes);
    ctx.report("outcomes", s.outcomes);
    ctx.report("failures", s.failures);
    ctx.report("outs_extrapolated", extrapolated_);
    ctx.report("later_hits", later_hits_);
    if (reach_) {
      ctx.report("reach_moved", reach_moved_);
      ctx.report("reach_unreachable", reach_unreachable_);
      ctx.report("late_misses_not_learned", late_misses_discarded_);
    }
    ctx.report("unknown_outcomes", s.unknown_outcomes);
    ctx.report("dropped_transitions", s.dropped);
    ctx.report("train_rounds", s.train_calls);
    ctx.report("updates", s.updates);
    ctx.report("update_ms_mean", s.train_calls ? 1000.0 * s.train_seconds_total / static_cast<double>(s.train_calls) : 0.0);
    ctx.report("update_ms_max", 1000.0 * s.train_seconds_max);
    ctx.report("buffer", static_cast<std::int64_t>(online_->learner().buffer_size()));
    if (!suggest_us_.empty()) {
      std::vector<double> v = suggest_us_;
      std::sort(v.begin(), v.end());
      ctx.report("suggest_us_p50", v[v.size() / 2]);
      ctx.report("suggest_us_max", v.back());
    }
    auto mean_mm = [](const std::vector<double>& e, std::size_t last) {
      if (e.empty()) return 0.0;
      const std::size_t from = e.size() > last ? e.size() - last : 0;
      double s = 0;
      for (std::size_t i = from; i < e.size(); ++i) s += e[i];
      return 1000.0 * s / static_cast<double>(e.size() - from);
    };
    ctx.report("goal_error_mean_mm", mean_mm(errors_, errors_.size()));
    ctx.report("goal_error_last50_mm", mean_mm(errors_, 50));
    ctx.report("goal_error_warmup_mm", mean_mm(warmup_errors_, warmup_errors_.size()));
    if (!save_path_.empty() && mode_text_ != "frozen") {
      online_->learner().save(save_path_);
      ctx.log().info("saved policy to {}", save_path_);
      ctx.report("saved", save_path_);
    }
  }

 private:
  void on_prediction(NodeContext& ctx, const msg::PredictedTrajectory& pred, Time stamp) {
    std::string why;
    const auto plane_state = state_from_prediction(pred, &why);
    if (!plane_state) {
      ctx.publish(kTarget, stamp, invalid_stroke_target(pred, why));
      return;
    }
    std::int64_t flight = pred.flight;
    if (flight < 0) {
      // Without a flight id, a new stroke starts when the hitting time moves by more than 0.2 s.
      if (!have_synthetic_ || std::abs((pred.hitting_time - last_synthetic_time_).to_seconds()) > 0.2) {
        --synthetic_flight_;
        have_synthetic_ = true;
      }
      last_synthetic_time_ = pred.hitting_time;
      flight = synthetic_flight_;
    }
    const LaterHit later = steady_later_hit(flight, *plane_state);
    const msg::PredictedTrajectory at = moved_to_later_hit(pred, later);
    if (later.delay > 0) ++later_hits_;
    const StateVector& state = later.state;
    const auto t0 = std::chrono::steady_clock::now();
    const bool hold = commit_ > 0 && (at.hitting_time - stamp).to_seconds() < commit_;
    Suggestion s = online_->suggest(flight, state, hold);
    msg::PredictedTrajectory hit_at = at;
    if (reach_) choose_hitting_point(flight, hold, pred, later, &hit_at, &s);
    suggest_us_.push_back(std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count());
    if (suggest_us_.size() > 100000) suggest_us_.erase(suggest_us_.begin(), suggest_us_.begin() + 50000);
    const ActionVector a = s.action;  // clamped by the online learner (box, or absolute_box with a base)
    goals_[flight] = FlightInfo{s.goal, hit_at.hitting_point.head<2>(), s.warmup};
    char note[160];
    std::snprintf(note, sizeof(note), "%s: %s, goal (%.2f, %.2f)", s.warmup ? "warm-up" : "policy", format_action(a).c_str(),
                  s.goal.x(), s.goal.y());
    ctx.publish(kTarget, stamp, make_stroke_target(hit_at, a, roll_.at(hit_at.hitting_point.y()), radius_, note));
  }

  // The min_hit_height rule, kept steady within the flight (min_hit_height_band).
  LaterHit steady_later_hit(std::int64_t flight, const StateVector& plane_state) {
    std::optional<double>& previous = flight_choices(flight).later_delay;
    const LaterHit later = later_hit(plane_state, later_, previous);
    previous = later.delay;
    return later;
  }

  // Would robot/MotionPlanner accept the stroke `action` at the prediction's hitting point? Its
  // time-independent checks (inverse kinematics from the ready pose, bounds, collisions, joint
  // velocities); whether the robot gets there in time is the planner's to say.
  bool reachable(const msg::PredictedTrajectory& at, const ActionVector& action) const {
    const RacketState r = racket_state_for(action, at.hitting_point, roll_.at(at.hitting_point.y()), radius_);
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    pose.linear() = robot::tool_rotation_from_message(r.orientation);
    pose.translation() = r.position;
    return reach_->check_hitting_state(pose, r.velocity, ready_q_).ok;
  }

  // reach_check: the hitting point of the flight's stroke. Before the action is held: the first
  // point along the flight, reach_step apart from the min_hit_height point `from` up to
  // max_reach_delay after it, where the stroke passes reachable(). Once held: the point chosen
  // last before the hold (the robot is on its way there) or a later one. A point is tried with
  // the current action (cheap), then the action is suggested again for the ball there (the
  // learner sees that state) and checked again; at most three suggestions. No point passes: the
  // stroke of the last one tried (refused by the planner, learned as a failure) or of `from`.
  void choose_hitting_point(std::int64_t flight, bool hold, const msg::PredictedTrajectory& pred, const LaterHit& from,
                            msg::PredictedTrajectory* at, Suggestion* s) {
    const auto known = choices_.find(flight);
    const double start = hold && known != choices_.end() && known->second.reach_delay ? *known->second.reach_delay : 0.0;
    int suggestions = 0;
    for (double d = start; d <= max_reach_delay_ + 1e-9 && suggestions < 3; d += reach_step_) {
      const LaterHit candidate = d > 0 ? LaterHit{flight_state_after(from.state, d, later_), from.delay + d} : from;
      if (!candidate.state.allFinite() || candidate.state(2) < radius_) break;  // down at the table
      const msg::PredictedTrajectory there = moved_to_later_hit(pred, candidate);
      if (!reachable(there, s->action)) continue;
      if (d > 0) {
        *s = online_->suggest(flight, candidate.state, hold);
        *at = there;
        ++suggestions;
        if (!reachable(there, s->action)) continue;
        ++reach_moved_;
      }
      if (!hold) flight_choices(flight).reach_delay = d;
      flight_choices(flight).passed = true;
      return;
    }
    ++reach_unreachable_;
    flight_choices(flight).passed = false;
  }

  // Per flight: the min_hit_height delay chosen last; with reach_check, the delay chosen before
  // the hold and whether the last published stroke passed the planner's check.
  struct FlightChoices {
    std::optional<double> later_delay;
    std::optional<double> reach_delay;
    bool passed = false;
  };
  FlightChoices& flight_choices(std::int64_t flight) {
    while (choices_.size() > 256) choices_.erase(choices_.begin());
    return choices_[flight];
  }

  void on_outcome(NodeContext& ctx, const msg::StrokeOutcome& o) {
    StrokeResult r = result_from_outcome(o);
    if (!r.landed() && extrapolate_out_) {
      if (auto x = extrapolated_out(o, radius_)) {
        r = *x;
        ++extrapolated_;
      }
    }
    if (!o.hit) {
      // A miss of a stroke the planner's check passed is the robot's lateness, not the action's.
      const auto verdict = choices_.find(o.flight);
      const bool late_miss = reach_ && verdict != choices_.end() && verdict->second.passed;
      if (!miss_is_failure_ || (late_miss && !late_miss_is_failure_)) {
        online_->discard(o.flight);  // counted, not learned
        goals_.erase(o.flight);
        if (late_miss) ++late_misses_discarded_;
        return;
      }
    }
    const GoalVector referee_goal = o.target;
    const bool use_goal = referee_goals_ && referee_goal.allFinite() && referee_goal.x() > later_.table.net_x;
    if (!online_->report(o.flight, r, use_goal ? &referee_goal : nullptr)) {
      ctx.log().debug("outcome for flight {} without a stroke of this node", o.flight);
      return;
    }
    auto it = goals_.find(o.flight);
    if (it != goals_.end()) {
      // A failure counts as the distance from the goal to the hitting point (learner.h).
      const OutcomeVector q = r.landed() ? r.outcome : OutcomeVector(it->second.hit.x(), it->second.hit.y(), 0.0);
      errors_.push_back(goal_error(q, use_goal ? referee_goal : it->second.goal));
      if (it->second.warmup) warmup_errors_.push_back(errors_.back());
      goals_.erase(it);
    }
    while (goals_.size() > 256) goals_.erase(goals_.begin());
  }

  std::unique_ptr<OnlineLearner> online_;
  RollFromY roll_;
  double radius_ = 0.02;
  bool miss_is_failure_ = true;
  bool extrapolate_out_ = true;
  bool referee_goals_ = false;
  double commit_ = 0.0;
  std::int64_t extrapolated_ = 0, later_hits_ = 0;
  ModelStrokeOptions later_;  // the flight model and the min_hit_height rule of the later hit
  // reach_check: the robot model and the planner whose hitting-state checks are asked.
  std::unique_ptr<domain::RobotModel> robot_;
  std::unique_ptr<robot::MotionPlanner> reach_;
  domain::JointVector ready_q_ = domain::JointVector::Zero();
  double reach_step_ = 0.02, max_reach_delay_ = 0.1;
  std::map<std::int64_t, FlightChoices> choices_;
  std::int64_t reach_moved_ = 0, reach_unreachable_ = 0, late_misses_discarded_ = 0;
  bool late_miss_is_failure_ = true;
  std::string save_path_, mode_text_;
  struct FlightInfo {
    GoalVector goal;
    Eigen::Vector2d hit;
    bool warmup = false;
  };
  std::map<std::int64_t, FlightInfo> goals_;
  std::vector<double> errors_, warmup_errors_, suggest_us_;
  std::int64_t synthetic_flight_ = -1;
  bool have_synthetic_ = false;
  Time last_synthetic_time_;
};

TOPSPIN_REGISTER_NODE(LearnedStrokeNode);

}  // namespace

}  // namespace topspin::policy
