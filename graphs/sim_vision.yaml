# The ball-flight estimators on observations that came through image processing:
#
#   world (sim/BallWorld: ball machine, topspin medium, 10 balls, one every 1.5 s)
#     -> cam0..cam3 (sim/Camera, Embree) -> det0..det3 (vision/DetectorUpdated, ROI tracking)
#     -> sync (core/Synchronizer) -> triangulate (vision/Triangulation, iterative)
#     -> tag (vision/FlightFromTruth: true flight ids, as sim/ObservationModel gives them)
#        [these eleven nodes: the fragment graphs/vision_cameras.yaml]
#     -> filter (estimation/OutlierFilter) -> est (estimation/Ekf) -> pred (estimation/Predictor)
#     -> evaluator (eval/PredictionEvaluator: hitting-point and bounce errors against the truth,
#        per cutoff; the per-frame cost of every stage on its timing input: render time per
#        frame of each camera, detector time per frame, triangulation time per bundle, filter,
#        estimator and predictor time per update)
#
# The same pipeline with sim/ObservationModel instead of the cameras (the one switch):
# graphs/sim_vision_observation_model.yaml. Results of both: docs/vision-nodes.md.
#   build/bin/topspin run graphs/sim_vision.yaml
#   fewer balls: --set nodes.world.params.balls=3
# The estimator and predictor use the model calibrated to the world (settings.ball and the
# predictor's bounce rows; graphs/estimation_calibrate_sim.yaml -> docs/results/calibration_sim.txt,
# as in graphs/estimators_ab.yaml).
include: [vision_cameras.yaml]
settings:
  clock: virtual
  seed: 3
  log_level: warn
  ball: {k_d: 0.131837, k_m: 0.00259503, gravity: 9.56353}
nodes:
  world:
    type: sim/BallWorld
    params: {source: ball_machine, machine_setting: topspin_medium, balls: 10, first_ball_time: 0.5}
  filter: {type: estimation/OutlierFilter}
  est: {type: estimation/Ekf, params: {process_noise: 0.2}}
  pred:
    type: estimation/Predictor
    params: {sample_interval: 0,
             bounce_restitution: 0.933481, bounce_tangential: 0.775456, bounce_spin_to_v: 0.00175142,
             bounce_vy_to_wx: -24.6603, bounce_vx_to_wy: 16.4681, bounce_spin_keep: [0.621978, 0.906435, 1]}
  evaluator:
    type: eval/PredictionEvaluator
    params:
      title: "End to end: EKF on observations from rendered cameras (graphs/sim_vision.yaml)"
      table_file: sim_vision.md
      display_names: [pred=EKF (rendered cameras)]
edges:
  - {name: observations, from: tag.tagged, to: filter.observations}
  - {from: filter.filtered, to: est.observations}
  - {from: est.state, to: pred.state}
  - {from: pred.trajectory, to: evaluator.predictions}
  - {from: world.labels, to: evaluator.flight_labels}
  - {from: world.truth, to: evaluator.truth}
  - {from: cam0.timing, to: evaluator.timing}
  - {from: cam1.timing, to: evaluator.timing}
  - {from: cam2.timing, to: evaluator.timing}
  - {from: cam3.timing, to: evaluator.timing}
  - {from: det0.timing, to: evaluator.timing}
  - {from: det1.timing, to: evaluator.timing}
  - {from: det2.timing, to: evaluator.timing}
  - {from: det3.timing, to: evaluator.timing}
  - {from: triangulate.timing, to: evaluator.timing}
  - {from: filter.timing, to: evaluator.timing}
  - {from: est.timing, to: evaluator.timing}
  - {from: pred.timing, to: evaluator.timing}
