# The main job: the simulated rally, the whole chain in a closed loop. A human
# opponent plays I-play with topspin and backspin mixed; the robot sees the ball only through the
# observation model (150 Hz, 2.5 mm noise, dropouts, outliers, 12 ms latency), estimates and
# predicts it, chooses the stroke (the face angle that lands the return on the target by the
# racket rebound + flight model), plans it, sends it over RSI (real UDP on loopback)
# to the simulated KR C4, whose racket hits the ball in the world; the referee scores.
#
#   world (sim/BallWorld) --truth--> observe (sim/ObservationModel) --> filter (OutlierFilter)
#   filter --> spin (MagnusSpin) and estimator (Ekf, with the fitted spin) --> predictor
#   predictor (plane x = 0.3 m) --trajectory--> stroke (policy/ModelStroke) --target-->
#   planner (robot/MotionPlanner) --setpoints--> robot (robot/KukaRsi) <--UDP 4 ms--> controller
#   (robot/KukaSimulator); robot.state --(0.1 ms)--> planner.robot_state
#   controller.state (actual joints, racket pose) --(0.1 ms: closes the loop)--> world.robot_state
#   world.outcomes --> stroke.outcome (learned policy) and outcomes (CSV, one row per stroke)
#
#   build/bin/topspin run graphs/sim_rally.yaml   (scripts/run_main.sh; outputs in runs/sim_rally-<UTC>/)
#
# One line each (docs/rally.md has the measured effect of each):
#   EKI instead of RSI:        --set nodes.robot.type=robot/KukaEki
#   Cartesian generation:      --set nodes.planner.params.space=cartesian
#   learned stroke (APRG):     --set 'nodes.stroke={type: policy/LearnedStroke, params: ~}'
#   heuristic of App. B VI:    graphs/sim_rally_heuristic.yaml (extends this one; its re-fitted angles)
#     (params: ~ drops the heuristic's parameters; the drills graphs/drill_*.yaml set its goals)
#   rendered cameras:          graphs/sim_rally_cameras.yaml (a second file that extends this one)
#
# Values that differ from the node defaults, and why (measured, docs/rally.md):
#   world.depth = 0.6 m (default 0.45): the cooperative opponent places its rally strokes 0.6 m
#     from the robot's end line; at 0.45 m the ball crosses the hitting plane only 0.15 m after
#     its bounce, 2-7 cm above the table, where the racket (radius 76 mm + 20 mm margin) collides
#     with the table.
#   predictor.plane_x = 0.3 m (default 0.1): with the robot base 0.55 m behind the table end
#     (robot model default) targets at x = 0.1 m sit at the edge of the KR6's reach (wrist centre
#     unreachable, axis 3 limit); at 0.3 m the robot reaches every hitting height above 0.1 m.
#   predictor.bounce_model = spin.bounce_model = friction: the world's table contact slides and
#     rolls; the linear bounce matrix mispredicts the spin after the bounce, which the stroke's
#     pitch depends on. The spin source puts its fit through the same model at a bounce and keeps
#     that spin until a post-bounce fit is as confident (carry_until, docs/estimation.md).
#   stroke = policy/ModelStroke (Appendix B VI's heuristic: graphs/sim_rally_heuristic.yaml): the
#     heuristic sets the face angle from the ball's y spin alone; a backspin ball that rises fast
#     off the table needs another angle than one that falls on the racket. The model's rubber is
#     the simulated rubber's (a calibrated racket), its flight constants the estimator's.
#     min_hit_height = 0.14 m (default 0: off): a rising ball lower than that at the plane is met
#     later along its flight, where it is higher (0.12 / 0.13 / 0.14 / 0.15 / 0.16 m measured).
#     speeds = [1.2, 1.6] m/s (default [1.2]): the faster stroke reaches the target with the
#     backspin balls that 1.2 m/s leaves short (300 s, seeds 1-4: 97.5 % returned against 93.0 %;
#     [1.6] 96.0, [1.2, 1.4, 1.6] 97.6, [1.2, 1.5, 1.8] 95.8, [1.4, 1.8] 93.9, [1.2, 1.6, 2.0] 89.7).
#     speed_choice = first_on_target (default nearest): 1.2 m/s whenever it lands on the target,
#     1.6 only where it does not; with nearest the stroke flipped between the two from one
#     prediction to the next, and over EKI each flip was a new preparation pose (4 x 600 s: EKI
#     54.4 -> 64.3 % returns, joint RSI 96.9 -> 97.5 %, Cartesian 94.9 -> 94.8 %; docs/rally.md).
#   tool_offset (&adapter) = (0.15, 0, -0.10) m on planner, RSI client and controller (default
#     (0.15, 0, 0)): an adapter that holds the blade centre 0.10 m below the flange axis, so the
#     forearm stays above low balls (with the default the forearm or the racket rim meets the
#     table for balls 10-15 cm above it and the planner refuses those strokes).
#   settings.ball (k_d, k_m, gravity) and the bounce rows of spin and predictor: the model
#     calibrated to the world (graphs/estimation_calibrate_sim.yaml, the same values as
#     graphs/estimators_ab.yaml); settings.ball is the flight model of every node that models the
#     ball (spin, estimator, predictor, stroke), not the world's true physics.
# The summary: "world" (strokes, hits, returns, hit_rate, return_rate, error_to_target_mean_mm,
# error_to_target_median_mm, longest_rally, stroke_results), "robot" (cycles, missed_cycles,
# reply_time_p99_us, refused_setpoints), "controller" (violations), "planner" (late_targets,
# refused, ...).
settings:
  clock: virtual
  seed: 1
  duration: 120.0
  log_level: warn
  ball: {k_d: 0.131837, k_m: 0.00259503, gravity: 9.56353}
nodes:
  world:
    type: sim/BallWorld
    params:
      source: human
      drill: i_play
      topspin_probability: 0.5
      depth: 0.6
      hitting_plane_x: 0.3   # the flight labels' plane = the predictor's
  observe:
    type: sim/ObservationModel
  filter: {type: estimation/OutlierFilter}
  spin:
    type: estimation/MagnusSpin
    params: {bounce_restitution: &bounce_restitution 0.933481, bounce_tangential: &bounce_tangential 0.775456, bounce_spin_to_v: &bounce_spin_to_v 0.00175142, bounce_vy_to_wx: &bounce_vy_to_wx -24.6603, bounce_vx_to_wy: &bounce_vx_to_wy 16.4681, bounce_spin_keep: &bounce_spin_keep [0.621978, 0.906435, 1], spin_prior_stddev: 30,
             bounce_model: &bounce_model friction}
  estimator: {type: estimation/Ekf, params: {process_noise: 0.2}}
  predictor:
    type: estimation/Predictor
    params: {plane_x: 0.3, bounce_model: *bounce_model, sample_interval: 0,
             bounce_restitution: *bounce_restitution, bounce_tangential: *bounce_tangential, bounce_spin_to_v: *bounce_spin_to_v,
             bounce_vy_to_wx: *bounce_vy_to_wx, bounce_vx_to_wy: *bounce_vx_to_wy, bounce_spin_keep: *bounce_spin_keep}
  stroke:
    type: policy/ModelStroke
    params: {target: [2.4, 0.0], speeds: [1.2, 1.6], speed_choice: first_on_target, min_hit_height: 0.14}
  planner:
    type: robot/MotionPlanner
    params:
      space: joint
      latency_compensation: 0.012
      tool_offset: &adapter [0.15, 0.0, -0.1]
  robot: {type: robot/KukaRsi, params: {tool_offset: *adapter}}
  controller: {type: robot/KukaSimulator, params: {tool_offset: *adapter}}
  outcomes:
    type: core/CsvSink
    params:
      file: outcomes.csv   # in the run folder (topspin run --out)
  count: {type: core/Counter}
  viz: {type: viz/FoxgloveScene, params: {tool_offset: *adapter}}   # the rally in Foxglove's 3D panel (docs/recording.md)
edges:
  - {from: world.truth, to: observe.truth, name: truth_to_cameras}
  - {from: observe.observations, to: filter.observations, name: observations}
  - {from: filter.filtered, to: spin.observations}
  - {from: filter.filtered, to: estimator.observations}
  - {from: spin.spin, to: estimator.spin, name: spin_to_estimator}
  - {from: estimator.state, to: predictor.state, name: state_to_predictor}
  - {from: spin.spin, to: predictor.spin, name: spin_to_predictor}
  - {from: predictor.trajectory, to: stroke.trajectory, name: prediction_to_stroke}
  - {from: world.outcomes, to: stroke.outcome, name: outcomes_to_stroke}
  - {from: stroke.target, to: planner.targets, name: targets_to_planner}
  - {from: stroke.target, to: robot.targets, name: targets_to_robot}
  - {from: planner.setpoints, to: robot.setpoints, name: setpoints}
  - {from: robot.state, to: planner.robot_state, delay: 0.0001, name: robot_state_loop}
  - {from: robot.link, to: controller.link, name: link}
  - {from: controller.state, to: world.robot_state, delay: 0.0001, name: racket_loop}
  - {from: world.outcomes, to: outcomes.in, name: outcomes_csv}
  - {from: planner.events, to: count.in}
  - {from: controller.events, to: count.in}
  - {from: robot.events, to: count.in}
  - {from: world.config, to: viz.config}
  - {from: world.truth, to: viz.truth}
  - {from: estimator.state, to: viz.estimate}
  - {from: filter.filtered, to: viz.observations}
  - {from: predictor.trajectory, to: viz.prediction}
  - {from: controller.state, to: viz.robot_state}
  - {from: stroke.target, to: viz.target}
