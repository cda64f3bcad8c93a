# Fragment: the rendered camera chain that replaces sim/ObservationModel.
#
#   world.truth (any sim/BallWorld node named `world`)
#     -> cam0..cam3 (sim/Camera: the four ceiling cameras of graphs/vision_rig.yaml, Embree,
#        1280x1024 at 150 fps, 2 ms exposure with motion blur, sensor noise; each node renders
#        on its own worker thread, so the four render in parallel)
#     -> det0..det3 (vision/DetectorUpdated: red difference, blob ranking, 160x160 ROI tracking;
#        one node per camera so they run in parallel in real time; one detection per frame,
#        found or not, so the synchroniser never waits for a missing ball)
#     -> sync (core/Synchronizer: the four detections of one trigger, 1 ms tolerance; a camera
#        that stops sending is closed out after 50 ms)
#     -> triangulate (vision/Triangulation: undistortion, iterative N-view method of Appendix A
#        3.1, 3 px reprojection gate, any >= 2 cameras)
#     -> tag (vision/FlightFromTruth: the true flight id on each observation, as
#        sim/ObservationModel sets it, so the estimators and the evaluator treat both alike)
#   output: tag.tagged (topspin.BallObservation, same type, frame and flight ids as
#   sim/ObservationModel.observations)
#
# Use it from a graph that has `world: {type: sim/BallWorld}`:
#   include: [vision_cameras.yaml]
# and take the observations from tag.tagged instead of observe.observations
# (graphs/sim_vision.yaml does; graphs/sim_vision_observation_model.yaml is the same pipeline
# with sim/ObservationModel). Per-frame cost: the cameras report render_ms_mean / render_ms_max
# in the run summary, the detectors publish their compute time on det*.timing
# (eval/PredictionEvaluator.timing prints it). docs/vision-nodes.md has the numbers.
# Faster variants for experiments: --set nodes.camN.params.rig=<smaller rig> (all nodes), or
# sim/PixelCamera instead of camera + detector.
nodes:
  cam0: {type: sim/Camera, params: {camera: cam0, rig: vision_rig.yaml}}
  cam1: {type: sim/Camera, params: {camera: cam1, rig: vision_rig.yaml}}
  cam2: {type: sim/Camera, params: {camera: cam2, rig: vision_rig.yaml}}
  cam3: {type: sim/Camera, params: {camera: cam3, rig: vision_rig.yaml}}
  det0: {type: vision/DetectorUpdated, params: {rig: vision_rig.yaml}}
  det1: {type: vision/DetectorUpdated, params: {rig: vision_rig.yaml}}
  det2: {type: vision/DetectorUpdated, params: {rig: vision_rig.yaml}}
  det3: {type: vision/DetectorUpdated, params: {rig: vision_rig.yaml}}
  sync:
    type: core/Synchronizer
    params: {inputs: [cam0, cam1, cam2, cam3], tolerance: 0.001, min_inputs: 2, timeout: 0.05}
  triangulate:
    type: vision/Triangulation
    # The fixed 3 px gate without refinement: the settings the committed results/sim_vision*.md
    # were measured with (the node's default is the chi-square gate with estimated noise and the
    # refinement; docs/vision-geometry.md compares them).
    params: {rig: vision_rig.yaml, method: iterative, gate: pixels, max_reprojection_error: 3.0, refine: false, min_cameras: 2}
  tag: {type: vision/FlightFromTruth}
edges:
  - {from: world.truth, to: cam0.truth}
  - {from: world.truth, to: cam1.truth}
  - {from: world.truth, to: cam2.truth}
  - {from: world.truth, to: cam3.truth}
  - {from: cam0.frames, to: det0.frames}
  - {from: cam1.frames, to: det1.frames}
  - {from: cam2.frames, to: det2.frames}
  - {from: cam3.frames, to: det3.frames}
  - {from: det0.detections, to: sync.cam0}
  - {from: det1.detections, to: sync.cam1}
  - {from: det2.detections, to: sync.cam2}
  - {from: det3.detections, to: sync.cam3}
  - {from: sync.out, to: triangulate.detections}
  - {from: triangulate.observations, to: tag.observations}
  - {from: world.truth, to: tag.truth}
