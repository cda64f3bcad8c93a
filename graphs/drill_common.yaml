# The drills' shared graph (dissertation Appendix C): the closed-loop simulator
# (graphs/sim_rally.yaml: observation model, EKF + spin, predictor, motion planner, RSI, KR C4
# simulator, racket contact) with the stroke learned online by policy/LearnedStroke (APRG) from
# the referee's outcomes; 200 robot strokes, then the run stops. Each graphs/drill_<name>.yaml
# extends this file with its world (who plays which balls), its goals and its outcomes file; run
# those, not this one (it plays I-play's world and writes no outcomes).
extends: sim_rally_heuristic.yaml
settings:
  duration: ~
nodes:
  world:
    params: {strokes: 200}
  stroke:
    type: policy/LearnedStroke
    # Starts from policy/ModelStroke's stroke for the mean goal (the main job's: the face angles
    # that land the return on the goal by the racket rebound + flight model, 1.2 or 1.6 m/s; the
    # flight model is the graph's settings.ball, the estimator's) and learns a residual on it, within +-3 deg yaw,
    # +-4 deg pitch, +-0.2 m/s. A rising ball lower than 0.14 m at the hitting plane is met later,
    # where it is that high (as the main job's); within a flight that choice stands until the
    # predicted height at the plane leaves a 2 cm band around 0.14 m (min_hit_height_band: balls
    # near their apex flipped between the plane and 0.12 m nearer the robot, and the robot came
    # late; the main job's ModelStroke keeps 0: no gain there). The action is held from 0.25 s before the hit and
    # learned with the state it was computed from (what the robot executes is what is learned);
    # goals follow the referee's. A stroke the planner would refuse (out of reach, joints too
    # fast) is met later along the flight, where it passes the planner's checks: reach_check,
    # with the planner's robot model (tool_offset = sim_rally.yaml's &adapter). A ball the racket
    # missed although the stroke passed the planner's check (the robot came late) is not learned
    # from (late_miss_is_failure: false); a refused stroke stays a failure. docs/learning.md,
    # "Drills".
    params: {target: ~, referee_goals: true, base: model, safe_action: [0, 0, 0],
             model_speeds: [1.2, 1.6],
             min_hit_height: 0.14, min_hit_height_band: 0.02,
             box_lower: [-3, -4, -0.2], box_upper: [3, 4, 0.2], warmup_noise: [1, 1, 0.04],
             absolute_box_lower: [-40, -50, 0.4], absolute_box_upper: [40, 35, 2.5],
             critic_hidden: [32, 32], train_steps: 20, height_weight: 0,
             commit_before_hit: 0.25, state_clip_sigma: 3,
             reach_check: true, tool_offset: [0.15, 0.0, -0.1], late_miss_is_failure: false}
