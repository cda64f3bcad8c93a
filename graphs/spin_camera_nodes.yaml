# The spin camera's chain as a fragment (graphs/sim_rally_spin_camera.yaml and the overlay
# graphs/spin_camera.yaml include it): the overhead camera of the rig (1920x400 at 380 fps,
# 0.25 ms; sim/Camera drawing the ball's printed logo where the truth's orientation has turned
# it, rendering only the frames that show the ball), the ball cropper (background difference, a
# 64 px crop looking straight at the ball) and the logo method (image processing with the
# circular segment fit: docs/spin.md has the CNN's switch); its logo observations go to the
# node `spin` (estimation/FusedSpin in the including graphs).
nodes:
  spincam:
    type: sim/Camera
    params: {camera: overhead, rig: vision_rig.yaml, logo: true, frames_without_ball: skip, robot: none, latency: 0.002}
  spincrop: {type: vision/BallCropper, params: {camera: overhead, rig: vision_rig.yaml}}
  logo: {type: vision/LogoDetector, params: {segment_fit: true}}
edges:
  - {from: world.truth, to: spincam.truth, name: truth_to_spin_camera}
  - {from: spincam.frames, to: spincrop.frames}
  - {from: spincrop.crops, to: logo.crops}
  - {from: logo.logo, to: spin.logo, name: logo_to_spin}
