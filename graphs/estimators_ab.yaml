# A/B evaluation of the four state estimators (Table 4.6, Table III, Table 4.4 and
# Appendix A Tables 1-2 analogues): the simulated ball machine with the nine settings of Table
# 4.4, N balls each (default 50), seen by the observation model with 2 mm noise (and its default
# dropouts, random outliers, timestamp jitter and 12 ms latency). ONE stream of observations
# feeds the outlier filter, the Magnus spin fit and all four estimators side by side, each with
# the fitted spin and without spin, each followed by a predictor; the evaluator prints the
# comparison table and writes it, with per-flight CSVs, into the run folder (scripts/refresh_results.sh
# copies them to docs/results/).
#
#   build/bin/topspin run graphs/estimators_ab.yaml --summary ab_summary.json
#   N balls per setting: --set nodes.w_topspin_high.params.balls=N
#
# Nine settings in one run: one sim/BallWorld per setting (it has one machine setting), each
# launching every 13.5 s, staggered by 1.5 s so that their flights never overlap; eval/FlightMerge
# joins their streams with unique flight ids (setting k: id + k * 1000000). Only the LAST world
# (topspin_high) has `balls: N`: when its N-th ball is dead it ends the run (sim/BallWorld
# stops the whole run), and by then every other world has launched exactly N balls too.
# The world's truth physics is not the estimators' model (docs/sim.md): drag depends on the
# Reynolds number and the spin, the Magnus lift saturates, the spin decays, buoyancy, and the
# table contact has friction (sliding/rolling) instead of the linear bounce matrix.
# Values that differ from the node defaults (docs/estimation.md, "Tuning", has the why):
#   settings.ball (k_d, k_m, gravity) and the bounce rows: calibrated to the world by
#     graphs/estimation_calibrate_sim.yaml (another seed), used by every node;
#   spin.spin_prior_stddev = 30 rad/s (the corkscrew spin along the flight is not observable);
#   est_poly*.window = 30 (dissertation: 10); est_ekf*.process_noise = 0.2 (default 0.5).
# Tuning used seed 11 and 8 balls per setting; this graph's seed 7 was not used for tuning.
settings:
  clock: virtual
  seed: 7
  log_level: warn
  # The ball model calibrated to the world (graphs/estimation_calibrate_sim.yaml ->
  # docs/results/calibration_sim.txt), for every node that models the ball's flight.
  ball: {k_d: 0.131837, k_m: 0.00259503, gravity: 9.56353}
nodes:
  w_backspin_low:
    type: sim/BallWorld
    params: {source: ball_machine, machine_setting: backspin_low, first_ball_time: 0.5, machine_period: 13.5}
  o_backspin_low: {type: sim/ObservationModel, params: {noise_sigma: [0.002, 0.002, 0.002]}}
  w_backspin_medium:
    type: sim/BallWorld
    params: {source: ball_machine, machine_setting: backspin_medium, first_ball_time: 2, machine_period: 13.5}
  o_backspin_medium: {type: sim/ObservationModel, params: {noise_sigma: [0.002, 0.002, 0.002]}}
  w_backspin_high:
    type: sim/BallWorld
    params: {source: ball_machine, machine_setting: backspin_high, first_ball_time: 3.5, machine_period: 13.5}
  o_backspin_high: {type: sim/ObservationModel, params: {noise_sigma: [0.002, 0.002, 0.002]}}
  w_sidespin_low:
    type: sim/BallWorld
    params: {source: ball_machine, machine_setting: sidespin_low, first_ball_time: 5, machine_period: 13.5}
  o_sidespin_low: {type: sim/ObservationModel, params: {noise_sigma: [0.002, 0.002, 0.002]}}
  w_sidespin_medium:
    type: sim/BallWorld
    params: {source: ball_machine, machine_setting: sidespin_medium, first_ball_time: 6.5, machine_period: 13.5}
  o_sidespin_medium: {type: sim/ObservationModel, params: {noise_sigma: [0.002, 0.002, 0.002]}}
  w_sidespin_high:
    type: sim/BallWorld
    params: {source: ball_machine, machine_setting: sidespin_high, first_ball_time: 8, machine_period: 13.5}
  o_sidespin_high: {type: sim/ObservationModel, params: {noise_sigma: [0.002, 0.002, 0.002]}}
  w_topspin_low:
    type: sim/BallWorld
    params: {source: ball_machine, machine_setting: topspin_low, first_ball_time: 9.5, machine_period: 13.5}
  o_topspin_low: {type: sim/ObservationModel, params: {noise_sigma: [0.002, 0.002, 0.002]}}
  w_topspin_medium:
    type: sim/BallWorld
    params: {source: ball_machine, machine_setting: topspin_medium, first_ball_time: 11, machine_period: 13.5}
  o_topspin_medium: {type: sim/ObservationModel, params: {noise_sigma: [0.002, 0.002, 0.002]}}
  w_topspin_high:
    type: sim/BallWorld
    params: {source: ball_machine, machine_setting: topspin_high, balls: 50, first_ball_time: 12.5, machine_period: 13.5}
  o_topspin_high: {type: sim/ObservationModel, params: {noise_sigma: [0.002, 0.002, 0.002]}}
  merge:
    type: eval/FlightMerge
    params:
      sessions: [o_backspin_low, o_backspin_medium, o_backspin_high, o_sidespin_low, o_sidespin_medium, o_sidespin_high, o_topspin_low, o_topspin_medium, o_topspin_high]
      session_aliases: [w_backspin_low=o_backspin_low, w_backspin_medium=o_backspin_medium, w_backspin_high=o_backspin_high, w_sidespin_low=o_sidespin_low, w_sidespin_medium=o_sidespin_medium, w_sidespin_high=o_sidespin_high, w_topspin_low=o_topspin_low, w_topspin_medium=o_topspin_medium, w_topspin_high=o_topspin_high]
  filter: {type: estimation/OutlierFilter}
  # The bounce rows calibrated to the world (the same fit), written here once as YAML anchors and
  # used by every node that bounces the ball.
  spin:
    type: estimation/MagnusSpin
    params: {bounce_restitution: &bounce_restitution 0.933481, bounce_tangential: &bounce_tangential 0.775456, bounce_spin_to_v: &bounce_spin_to_v 0.00175142, bounce_vy_to_wx: &bounce_vy_to_wx -24.6603, bounce_vx_to_wy: &bounce_vx_to_wy 16.4681, bounce_spin_keep: &bounce_spin_keep [0.621978, 0.906435, 1], spin_prior_stddev: 30}
  # With the fitted spin (estimator model and prediction) ...
  est_ekf: {type: estimation/Ekf, params: {process_noise: 0.2}}
  est_poly: {type: estimation/PolyFit, params: {window: 30}}
  est_lm: {type: estimation/LmOptimizer}
  est_cf: {type: estimation/CurveFit, params: {bounce_restitution: *bounce_restitution, bounce_tangential: *bounce_tangential, bounce_spin_to_v: *bounce_spin_to_v, bounce_vy_to_wx: *bounce_vy_to_wx, bounce_vx_to_wy: *bounce_vx_to_wy, bounce_spin_keep: *bounce_spin_keep}}
  pred_ekf: {type: estimation/Predictor, params: {sample_interval: 0, bounce_restitution: *bounce_restitution, bounce_tangential: *bounce_tangential, bounce_spin_to_v: *bounce_spin_to_v, bounce_vy_to_wx: *bounce_vy_to_wx, bounce_vx_to_wy: *bounce_vx_to_wy, bounce_spin_keep: *bounce_spin_keep}}
  pred_poly: {type: estimation/Predictor, params: {sample_interval: 0, bounce_restitution: *bounce_restitution, bounce_tangential: *bounce_tangential, bounce_spin_to_v: *bounce_spin_to_v, bounce_vy_to_wx: *bounce_vy_to_wx, bounce_vx_to_wy: *bounce_vx_to_wy, bounce_spin_keep: *bounce_spin_keep}}
  pred_lm: {type: estimation/Predictor, params: {sample_interval: 0, bounce_restitution: *bounce_restitution, bounce_tangential: *bounce_tangential, bounce_spin_to_v: *bounce_spin_to_v, bounce_vy_to_wx: *bounce_vy_to_wx, bounce_vx_to_wy: *bounce_vx_to_wy, bounce_spin_keep: *bounce_spin_keep}}
  pred_cf: {type: estimation/Predictor, params: {sample_interval: 0, bounce_restitution: *bounce_restitution, bounce_tangential: *bounce_tangential, bounce_spin_to_v: *bounce_spin_to_v, bounce_vy_to_wx: *bounce_vy_to_wx, bounce_vx_to_wy: *bounce_vx_to_wy, bounce_spin_keep: *bounce_spin_keep}}
  # ... and without spin (Table III's "without spin value").
  est_ekf_nospin: {type: estimation/Ekf, params: {process_noise: 0.2}}
  est_poly_nospin: {type: estimation/PolyFit, params: {window: 30}}
  est_lm_nospin: {type: estimation/LmOptimizer}
  est_cf_nospin: {type: estimation/CurveFit, params: {bounce_restitution: *bounce_restitution, bounce_tangential: *bounce_tangential, bounce_spin_to_v: *bounce_spin_to_v, bounce_vy_to_wx: *bounce_vy_to_wx, bounce_vx_to_wy: *bounce_vx_to_wy, bounce_spin_keep: *bounce_spin_keep}}
  pred_ekf_nospin: {type: estimation/Predictor, params: {sample_interval: 0, bounce_restitution: *bounce_restitution, bounce_tangential: *bounce_tangential, bounce_spin_to_v: *bounce_spin_to_v, bounce_vy_to_wx: *bounce_vy_to_wx, bounce_vx_to_wy: *bounce_vx_to_wy, bounce_spin_keep: *bounce_spin_keep}}
  pred_poly_nospin: {type: estimation/Predictor, params: {sample_interval: 0, bounce_restitution: *bounce_restitution, bounce_tangential: *bounce_tangential, bounce_spin_to_v: *bounce_spin_to_v, bounce_vy_to_wx: *bounce_vy_to_wx, bounce_vx_to_wy: *bounce_vx_to_wy, bounce_spin_keep: *bounce_spin_keep}}
  pred_lm_nospin: {type: estimation/Predictor, params: {sample_interval: 0, bounce_restitution: *bounce_restitution, bounce_tangential: *bounce_tangential, bounce_spin_to_v: *bounce_spin_to_v, bounce_vy_to_wx: *bounce_vy_to_wx, bounce_vx_to_wy: *bounce_vx_to_wy, bounce_spin_keep: *bounce_spin_keep}}
  pred_cf_nospin: {type: estimation/Predictor, params: {sample_interval: 0, bounce_restitution: *bounce_restitution, bounce_tangential: *bounce_tangential, bounce_spin_to_v: *bounce_spin_to_v, bounce_vy_to_wx: *bounce_vy_to_wx, bounce_vx_to_wy: *bounce_vx_to_wy, bounce_spin_keep: *bounce_spin_keep}}
  # Reference: the TRUE state (and spin) of the world at each truth sample, predicted with the same
  # calibrated model: the model's own error (what a perfect estimator would get).
  pred_truth: {type: estimation/Predictor, params: {sample_interval: 0, bounce_restitution: *bounce_restitution, bounce_tangential: *bounce_tangential, bounce_spin_to_v: *bounce_spin_to_v, bounce_vy_to_wx: *bounce_vy_to_wx, bounce_vx_to_wy: *bounce_vx_to_wy, bounce_spin_keep: *bounce_spin_keep}}
  evaluator:
    type: eval/PredictionEvaluator
    params:
      title: "A/B evaluation: four estimators on the simulated ball machine (nine settings, 2 mm noise)"
      table_file: estimators_ab.md
      flights_csv: estimators_ab_flights.csv
      spin_csv: estimators_ab_spin.csv
      source_order: [pred_ekf, pred_poly, pred_lm, pred_cf, est_cf.polynomial_prediction, pred_ekf_nospin, pred_poly_nospin, pred_lm_nospin, pred_cf_nospin, pred_truth]
      goal_sources: [pred_ekf, pred_poly, pred_lm, pred_cf]
      display_names: [pred_ekf=EKF + spin, pred_poly=Poly + spin, pred_lm=LM + spin, pred_cf=CurveFit + spin,
                      est_cf.polynomial_prediction=CurveFit polynomials (App. A),
                      pred_ekf_nospin=EKF, pred_poly_nospin=Poly, pred_lm_nospin=LM, pred_cf_nospin=CurveFit,
                      pred_truth=truth state (model floor), spin=Magnus fit]
      spin_pairs: [pred_ekf=pred_ekf_nospin, pred_poly=pred_poly_nospin, pred_lm=pred_lm_nospin, pred_cf=pred_cf_nospin]
edges:
  - {from: w_backspin_low.truth, to: o_backspin_low.truth}
  - {from: o_backspin_low.observations, to: merge.observations}
  - {from: w_backspin_low.truth, to: merge.truth}
  - {from: w_backspin_low.labels, to: merge.flight_labels}
  - {from: w_backspin_medium.truth, to: o_backspin_medium.truth}
  - {from: o_backspin_medium.observations, to: merge.observations}
  - {from: w_backspin_medium.truth, to: merge.truth}
  - {from: w_backspin_medium.labels, to: merge.flight_labels}
  - {from: w_backspin_high.truth, to: o_backspin_high.truth}
  - {from: o_backspin_high.observations, to: merge.observations}
  - {from: w_backspin_high.truth, to: merge.truth}
  - {from: w_backspin_high.labels, to: merge.flight_labels}
  - {from: w_sidespin_low.truth, to: o_sidespin_low.truth}
  - {from: o_sidespin_low.observations, to: merge.observations}
  - {from: w_sidespin_low.truth, to: merge.truth}
  - {from: w_sidespin_low.labels, to: merge.flight_labels}
  - {from: w_sidespin_medium.truth, to: o_sidespin_medium.truth}
  - {from: o_sidespin_medium.observations, to: merge.observations}
  - {from: w_sidespin_medium.truth, to: merge.truth}
  - {from: w_sidespin_medium.labels, to: merge.flight_labels}
  - {from: w_sidespin_high.truth, to: o_sidespin_high.truth}
  - {from: o_sidespin_high.observations, to: merge.observations}
  - {from: w_sidespin_high.truth, to: merge.truth}
  - {from: w_sidespin_high.labels, to: merge.flight_labels}
  - {from: w_topspin_low.truth, to: o_topspin_low.truth}
  - {from: o_topspin_low.observations, to: merge.observations}
  - {from: w_topspin_low.truth, to: merge.truth}
  - {from: w_topspin_low.labels, to: merge.flight_labels}
  - {from: w_topspin_medium.truth, to: o_topspin_medium.truth}
  - {from: o_topspin_medium.observations, to: merge.observations}
  - {from: w_topspin_medium.truth, to: merge.truth}
  - {from: w_topspin_medium.labels, to: merge.flight_labels}
  - {from: w_topspin_high.truth, to: o_topspin_high.truth}
  - {from: o_topspin_high.observations, to: merge.observations}
  - {from: w_topspin_high.truth, to: merge.truth}
  - {from: w_topspin_high.labels, to: merge.flight_labels}
  - {from: merge.merged_observations, to: filter.observations}
  - {from: filter.filtered, to: spin.observations}
  - {from: filter.filtered, to: est_ekf.observations}
  - {from: spin.spin, to: est_ekf.spin}
  - {from: est_ekf.state, to: pred_ekf.state}
  - {from: filter.filtered, to: est_ekf_nospin.observations}
  - {from: est_ekf_nospin.state, to: pred_ekf_nospin.state}
  - {from: filter.filtered, to: est_poly.observations}
  - {from: spin.spin, to: est_poly.spin}
  - {from: est_poly.state, to: pred_poly.state}
  - {from: filter.filtered, to: est_poly_nospin.observations}
  - {from: est_poly_nospin.state, to: pred_poly_nospin.state}
  - {from: filter.filtered, to: est_lm.observations}
  - {from: spin.spin, to: est_lm.spin}
  - {from: est_lm.state, to: pred_lm.state}
  - {from: filter.filtered, to: est_lm_nospin.observations}
  - {from: est_lm_nospin.state, to: pred_lm_nospin.state}
  - {from: filter.filtered, to: est_cf.observations}
  - {from: spin.spin, to: est_cf.spin}
  - {from: est_cf.state, to: pred_cf.state}
  - {from: filter.filtered, to: est_cf_nospin.observations}
  - {from: est_cf_nospin.state, to: pred_cf_nospin.state}
  - {from: pred_ekf.trajectory, to: evaluator.predictions}
  - {from: pred_poly.trajectory, to: evaluator.predictions}
  - {from: pred_lm.trajectory, to: evaluator.predictions}
  - {from: pred_cf.trajectory, to: evaluator.predictions}
  - {from: est_cf.polynomial_prediction, to: evaluator.predictions}
  - {from: pred_ekf_nospin.trajectory, to: evaluator.predictions}
  - {from: pred_poly_nospin.trajectory, to: evaluator.predictions}
  - {from: pred_lm_nospin.trajectory, to: evaluator.predictions}
  - {from: pred_cf_nospin.trajectory, to: evaluator.predictions}
  - {from: merge.merged_flight_labels, to: evaluator.flight_labels}
  - {from: merge.merged_truth, to: evaluator.truth}
  - {from: spin.spin, to: evaluator.spin}
  - {from: filter.timing, to: evaluator.timing}
  - {from: spin.timing, to: evaluator.timing}
  - {from: est_ekf.timing, to: evaluator.timing}
  - {from: est_poly.timing, to: evaluator.timing}
  - {from: est_lm.timing, to: evaluator.timing}
  - {from: est_cf.timing, to: evaluator.timing}
  - {from: pred_lm.timing, to: evaluator.timing}
  - {from: merge.merged_truth, to: pred_truth.state}
  - {from: pred_truth.trajectory, to: evaluator.predictions}
