# The ball-machine drills' shared settings (graphs/drill_ball_machine_fixed.yaml, _oscillating.yaml);
# run those, not this one. A machine plays the same ball again and again and has no hand:
#  - filter.startup_count 8 (the paper's 20 by default): the start-up check holds a flight's first
#    observations back until it has checked them together; it exists for the player's hand or
#    racket detected as the ball at the start of a flight (Appendix B IV-B). At 150 Hz, 20 frames
#    hold the first estimates 0.13 s of the machine's 0.45 s flight; 8 frames hold them 0.05 s.
#  - spin.expect_from_flights 10: the flight starts with the mean opening spin of the last 10
#    machine balls until its own fit is as confident (estimation/MagnusSpin's header).
# Measured (docs/learning.md section 11, seeds 1-6, last 50): fixed machine 96 % / 117 mm -> 98 % /
# 79 mm, oscillating machine 40 % / 172 mm -> 55 % / 87 mm.
extends: drill_common.yaml
nodes:
  filter:
    params: {startup_count: 8}
  spin:
    params: {expect_from_flights: 10}
