# The spin methods side by side on the simulated ball machine (the dissertation's ch. 4.2 and
# Appendix B: Tables 4.3, 4.4 and the effect on Table 4.6): the nine settings of Table 4.4, 50
# balls each (default), seen by the observation model (2 mm, as graphs/estimators_ab.yaml) and by
# the spin camera ("overhead": 1920x400 at 380 fps, 0.25 ms, straight down over the net), which
# renders the ball's printed logo turned by the truth's orientation. ONE stream of crops feeds the
# logo methods (image processing without and with the segment fit, and the CNN), each followed
# by estimation/LogoSpin; estimation/MagnusSpin fits the trajectory; estimation/FusedSpin combines
# the logo (image processing with the segment fit) with the Magnus fit. Each spin source feeds an
# EKF + predictor; the evaluator prints per method: the logo per crop (Table 4.3 analogue), the
# spin classification by the nearest setting median (Table 4.4), the spin error against the truth
# and the hitting point (Table 4.6 analogue), and puts the figures per spin source into the
# summary (evaluator.spin_sources: vector_angle_deg_mean, geodesic_deg_mean, classification,
# spin_error_rad_s_median, time_per_crop_ms_mean).
#
#   build/bin/topspin run graphs/spin_ab.yaml --summary spin_ab.json
#   fewer balls: --set nodes.w_topspin_high.params.balls=10      (docs/spin.md)
#
# As graphs/estimators_ab.yaml: one sim/BallWorld per setting, staggered so that their flights
# never overlap, merged by eval/FlightMerge (the merged truth carries the orientation the spin
# camera draws); the last world ends the run after its N-th ball. The model constants are the
# ones calibrated to the world (graphs/estimation_calibrate_sim.yaml). Spin is classified from the
# whole pre-bounce flight, as the dissertation's Table 4.4 (spin_at: bounce), and compared with the
# true spin from the observations up to the net (spin_error_at: net). The CNN's model:
# graphs/models/logo_cnn.pt (graphs/models/README.md says how it was trained).
settings:
  clock: virtual
  seed: 7
  log_level: warn
  # The ball model calibrated to the world (as graphs/estimators_ab.yaml), for every spin source,
  # estimator and predictor.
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
  # The spin camera, the ball cropper and the logo methods.
  spincam: {type: sim/Camera, params: {camera: overhead, rig: vision_rig.yaml, logo: true, frames_without_ball: skip, robot: none, latency: 0.002}}
  crop: {type: vision/BallCropper, params: {camera: overhead, rig: vision_rig.yaml}}
  logo_bg: {type: vision/LogoDetector, params: {segment_fit: false}}
  logo_seg: {type: vision/LogoDetector, params: {segment_fit: true}}
  logo_cnn: {type: vision/LogoCnn, params: {model: models/logo_cnn.pt}}
  filter: {type: estimation/OutlierFilter}
  # Spin sources (the model calibrated to the world, as graphs/estimators_ab.yaml).
  spin_magnus:
    type: estimation/MagnusSpin
    params: &spin_params {bounce_restitution: &bounce_restitution 0.933481, bounce_tangential: &bounce_tangential 0.775456, bounce_spin_to_v: &bounce_spin_to_v 0.00175142, bounce_vy_to_wx: &bounce_vy_to_wx -24.6603, bounce_vx_to_wy: &bounce_vx_to_wy 16.4681, bounce_spin_keep: &bounce_spin_keep [0.621978, 0.906435, 1], spin_prior_stddev: 30}
  spin_bg: {type: estimation/LogoSpin, params: *spin_params}
  spin_seg: {type: estimation/LogoSpin, params: *spin_params}
  spin_cnn: {type: estimation/LogoSpin, params: *spin_params}
  spin_fused: {type: estimation/FusedSpin, params: *spin_params}
  # Each spin source with the EKF and the predictor (Table 4.6's effect), and the EKF without spin.
  est_magnus: {type: estimation/Ekf, params: {process_noise: 0.2}}
  pred_magnus: {type: estimation/Predictor, params: {sample_interval: 0, bounce_restitution: *bounce_restitution, bounce_tangential: *bounce_tangential, bounce_spin_to_v: *bounce_spin_to_v, bounce_vy_to_wx: *bounce_vy_to_wx, bounce_vx_to_wy: *bounce_vx_to_wy, bounce_spin_keep: *bounce_spin_keep}}
  est_bg: {type: estimation/Ekf, params: {process_noise: 0.2}}
  pred_bg: {type: estimation/Predictor, params: {sample_interval: 0, bounce_restitution: *bounce_restitution, bounce_tangential: *bounce_tangential, bounce_spin_to_v: *bounce_spin_to_v, bounce_vy_to_wx: *bounce_vy_to_wx, bounce_vx_to_wy: *bounce_vx_to_wy, bounce_spin_keep: *bounce_spin_keep}}
  est_seg: {type: estimation/Ekf, params: {process_noise: 0.2}}
  pred_seg: {type: estimation/Predictor, params: {sample_interval: 0, bounce_restitution: *bounce_restitution, bounce_tangential: *bounce_tangential, bounce_spin_to_v: *bounce_spin_to_v, bounce_vy_to_wx: *bounce_vy_to_wx, bounce_vx_to_wy: *bounce_vx_to_wy, bounce_spin_keep: *bounce_spin_keep}}
  est_cnn: {type: estimation/Ekf, params: {process_noise: 0.2}}
  pred_cnn: {type: estimation/Predictor, params: {sample_interval: 0, bounce_restitution: *bounce_restitution, bounce_tangential: *bounce_tangential, bounce_spin_to_v: *bounce_spin_to_v, bounce_vy_to_wx: *bounce_vy_to_wx, bounce_vx_to_wy: *bounce_vx_to_wy, bounce_spin_keep: *bounce_spin_keep}}
  est_fused: {type: estimation/Ekf, params: {process_noise: 0.2}}
  pred_fused: {type: estimation/Predictor, params: {sample_interval: 0, bounce_restitution: *bounce_restitution, bounce_tangential: *bounce_tangential, bounce_spin_to_v: *bounce_spin_to_v, bounce_vy_to_wx: *bounce_vy_to_wx, bounce_vx_to_wy: *bounce_vx_to_wy, bounce_spin_keep: *bounce_spin_keep}}
  est_nospin: {type: estimation/Ekf, params: {process_noise: 0.2}}
  pred_nospin: {type: estimation/Predictor, params: {sample_interval: 0, bounce_restitution: *bounce_restitution, bounce_tangential: *bounce_tangential, bounce_spin_to_v: *bounce_spin_to_v, bounce_vy_to_wx: *bounce_vy_to_wx, bounce_vx_to_wy: *bounce_vx_to_wy, bounce_spin_keep: *bounce_spin_keep}}
  evaluator:
    type: eval/PredictionEvaluator
    params:
      title: "Spin methods on the simulated ball machine (nine settings, spin camera at 380 fps)"
      spin_at: bounce
      spin_error_at: net
      source_order: [pred_magnus, pred_bg, pred_seg, pred_cnn, pred_fused, pred_nospin, spin_magnus, spin_bg, spin_seg, spin_cnn, spin_fused]
      goal_sources: [pred_fused]
      logo_sources: [spin_bg=logo_bg, spin_seg=logo_seg, spin_cnn=logo_cnn, spin_fused=logo_seg]
      display_names: [pred_magnus=EKF + Magnus spin, pred_bg=EKF + logo (image processing), pred_seg=EKF + logo (segment fit), pred_cnn=EKF + logo (CNN),
                      pred_fused=EKF + fused spin, pred_nospin=EKF without spin,
                      spin_magnus=Magnus fit, spin_bg=image processing, spin_seg=image processing + segment fit, spin_cnn=CNN,
                      spin_fused=fused (segment fit + Magnus), logo_bg=image processing, logo_seg=image processing + segment fit, logo_cnn=CNN]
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
  - {from: merge.merged_truth, to: spincam.truth}
  - {from: spincam.frames, to: crop.frames}
  - {from: crop.crops, to: logo_bg.crops}
  - {from: crop.crops, to: logo_seg.crops}
  - {from: crop.crops, to: logo_cnn.crops}
  - {from: merge.merged_observations, to: filter.observations}
  - {from: filter.filtered, to: spin_magnus.observations}
  - {from: filter.filtered, to: spin_bg.observations}
  - {from: logo_bg.logo, to: spin_bg.logo}
  - {from: filter.filtered, to: spin_seg.observations}
  - {from: logo_seg.logo, to: spin_seg.logo}
  - {from: filter.filtered, to: spin_cnn.observations}
  - {from: logo_cnn.logo, to: spin_cnn.logo}
  - {from: filter.filtered, to: spin_fused.observations}
  - {from: logo_seg.logo, to: spin_fused.logo}
  - {from: filter.filtered, to: est_magnus.observations}
  - {from: spin_magnus.spin, to: est_magnus.spin}
  - {from: spin_magnus.spin, to: pred_magnus.spin}
  - {from: spin_magnus.spin, to: evaluator.spin}
  - {from: est_magnus.state, to: pred_magnus.state}
  - {from: pred_magnus.trajectory, to: evaluator.predictions}
  - {from: filter.filtered, to: est_bg.observations}
  - {from: spin_bg.spin, to: est_bg.spin}
  - {from: spin_bg.spin, to: pred_bg.spin}
  - {from: spin_bg.spin, to: evaluator.spin}
  - {from: est_bg.state, to: pred_bg.state}
  - {from: pred_bg.trajectory, to: evaluator.predictions}
  - {from: filter.filtered, to: est_seg.observations}
  - {from: spin_seg.spin, to: est_seg.spin}
  - {from: spin_seg.spin, to: pred_seg.spin}
  - {from: spin_seg.spin, to: evaluator.spin}
  - {from: est_seg.state, to: pred_seg.state}
  - {from: pred_seg.trajectory, to: evaluator.predictions}
  - {from: filter.filtered, to: est_cnn.observations}
  - {from: spin_cnn.spin, to: est_cnn.spin}
  - {from: spin_cnn.spin, to: pred_cnn.spin}
  - {from: spin_cnn.spin, to: evaluator.spin}
  - {from: est_cnn.state, to: pred_cnn.state}
  - {from: pred_cnn.trajectory, to: evaluator.predictions}
  - {from: filter.filtered, to: est_fused.observations}
  - {from: spin_fused.spin, to: est_fused.spin}
  - {from: spin_fused.spin, to: pred_fused.spin}
  - {from: spin_fused.spin, to: evaluator.spin}
  - {from: est_fused.state, to: pred_fused.state}
  - {from: pred_fused.trajectory, to: evaluator.predictions}
  - {from: filter.filtered, to: est_nospin.observations}
  - {from: est_nospin.state, to: pred_nospin.state}
  - {from: pred_nospin.trajectory, to: evaluator.predictions}
  - {from: merge.merged_flight_labels, to: evaluator.flight_labels}
  - {from: merge.merged_truth, to: evaluator.truth}
  - {from: logo_bg.logo, to: evaluator.logo}
  - {from: logo_seg.logo, to: evaluator.logo}
  - {from: logo_cnn.logo, to: evaluator.logo}
  - {from: logo_bg.timing, to: evaluator.timing}
  - {from: logo_seg.timing, to: evaluator.timing}
  - {from: logo_cnn.timing, to: evaluator.timing}
  - {from: crop.timing, to: evaluator.timing}
  - {from: spin_magnus.timing, to: evaluator.timing}
  - {from: spin_fused.timing, to: evaluator.timing}
