# Drill (issue 7 item 5, dissertation Appendix C): X-play: crossing, the robot's goals alternate (2.2, -0.3) and (2.2, 0.3), in the closed-loop simulator
# (graphs/sim_rally.yaml: observation model, EKF + spin, predictor, motion planner, RSI, KR C4
# simulator, racket contact), the stroke learned online from scratch by policy/LearnedStroke
# (APRG) from the referee's outcomes; 200 robot strokes, then the run stops.
#   build/bin/topspin run graphs/drill_x_play.yaml --summary /tmp/drill_x_play.json
# The per-stroke outcomes (error to the goal, landing point, reward) are the learning curve:
# docs/results/drill_x_play_outcomes.csv (running averages over 30 and 50 strokes: docs/rally.md).
extends: sim_rally_heuristic.yaml
settings:
  duration: ~
nodes:
  world:
    params: {strokes: 200, goals: [2.2, -0.3, 2.2, 0.3], drill: x_play}
  stroke:
    type: policy/LearnedStroke
    # Starts from policy/ModelStroke's stroke for the mean goal (the main job's: the face angles
    # that land the return on the goal by the racket rebound + flight model, 1.2 or 1.6 m/s; the
    # flight constants are the estimator's) and learns a residual on it, within +-3 deg yaw,
    # +-4 deg pitch, +-0.2 m/s; the action is held from 0.25 s before the hit (what the robot
    # executes is what is learned), goals follow the referee's; docs/learning.md, "Drills".
    params: {target: ~, goals: [2.2, -0.3, 2.2, 0.3], referee_goals: true, base: model, safe_action: [0, 0, 0],
             model_speeds: [1.2, 1.6], model_k_d: 0.131837, model_k_m: 0.00259503, model_gravity: 9.56353,
             box_lower: [-3, -4, -0.2], box_upper: [3, 4, 0.2], warmup_noise: [1, 1, 0.04],
             absolute_box_lower: [-40, -50, 0.4], absolute_box_upper: [40, 35, 2.5],
             critic_hidden: [32, 32], train_steps: 20, height_weight: 0,
             commit_before_hit: 0.25, state_clip_sigma: 3}
  outcomes:
    params: {file: ../docs/results/drill_x_play_outcomes.csv}
