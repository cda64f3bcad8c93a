# Drill (issue 7 item 5, dissertation Appendix C): V-play: the opponent alternates its placements between the robot's two sides, goal (2.4, 0), in the closed-loop simulator
# (graphs/sim_rally.yaml: observation model, EKF + spin, predictor, motion planner, RSI, KR C4
# simulator, racket contact), the stroke learned online from scratch by policy/LearnedStroke
# (APRG) from the referee's outcomes; 200 robot strokes, then the run stops.
#   build/bin/topspin run graphs/drill_v_play.yaml --summary /tmp/drill_v_play.json
# The per-stroke outcomes (error to the goal, landing point, reward) are the learning curve:
# docs/results/drill_v_play_outcomes.csv (running averages over 30 and 50 strokes: docs/rally.md).
extends: sim_rally_heuristic.yaml
settings:
  duration: ~
nodes:
  world:
    params: {strokes: 200, goals: [2.4, 0.0], drill: v_play}
  stroke:
    type: policy/LearnedStroke
    # Starts from the heuristic stroke of graphs/sim_rally_heuristic.yaml (its parameters are inherited:
    # spin -160 rad/s -> 8 deg, 0 -> -30 deg, 1.2 m/s; yaw aimed at the mean goal) and learns a
    # residual on it; the action is held from 0.25 s before the hit (what the robot executes is
    # what is learned), goals follow the referee's; docs/learning.md, "Drills".
    params: {target: ~, goals: [2.4, 0.0], referee_goals: true, base: heuristic, safe_action: [0, 0, 0],
             box_lower: [-8, -10, -0.4], box_upper: [8, 10, 0.4], warmup_noise: [2, 2, 0.08],
             absolute_box_lower: [-40, -50, 0.4], absolute_box_upper: [40, 35, 2.5],
             critic_hidden: [32, 32], train_steps: 20, height_weight: 0,
             commit_before_hit: 0.25, state_clip_sigma: 3}
  outcomes:
    params: {file: ../docs/results/drill_v_play_outcomes.csv}
