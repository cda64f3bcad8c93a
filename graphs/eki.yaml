# An overlay for the rally and the drills: the robot over EthernetKRL (robot/KukaEki, the KR C4
# plans every motion itself as approximated PTP) instead of joint-space RSI, with the hitting
# plane where EKI strokes hit best (docs/robot.md, "EKI in the rally").
#   build/bin/topspin run graphs/sim_rally.yaml --set @graphs/eki.yaml
# hitting plane x = 0.25 m (the main job's 0.3 m is RSI's): the ball arrives a little later and
#   nearer the ready pose, so more strikes start from a standing preparation pose; measured
#   against 0.3 and 0.2 m in docs/robot.md.
nodes:
  robot: {type: robot/KukaEki, params: {robot_port: 0}}
  predictor: {params: {plane_x: 0.25}}
  world: {params: {hitting_plane_x: 0.25}}
