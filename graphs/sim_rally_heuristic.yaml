# The main job with the heuristic stroke of dissertation Appendix B VI instead of the model-based
# stroke: pitch linear in the ball's y spin, yaw from the hitting point's y, fixed speed. The spin
# end points and angles are re-fitted to this world: the spin at the hitting plane after the
# bounce lies in [-200, +30] rad/s (topspin ~ -160, backspin ~ 0), racket speed 1.2 m/s; grid
# search on seed 1 (docs/rally.md).
# The drills (graphs/drill_*.yaml) extend this graph: policy/LearnedStroke learns a residual on
# this heuristic and reads its parameters.
#   build/bin/topspin run graphs/sim_rally_heuristic.yaml
extends: sim_rally.yaml
nodes:
  stroke:
    type: policy/HeuristicStroke
    params:
      target: [2.4, 0.0]
      min_hit_height: ~
      speeds: ~
      speed_choice: ~
      topspin_spin_y: -160.0
      topspin_pitch_deg: 8.0
      backspin_spin_y: 0.0
      backspin_pitch_deg: -30.0
      speed: 1.2
