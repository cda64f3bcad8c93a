# Drill (issue 7 item 5, dissertation Appendix C): serve: the opponent serves every ball (topspin and backspin mixed), goal (2.0, 0), in the closed-loop simulator,
# the stroke learned online by policy/LearnedStroke (graphs/drill_common.yaml); 200 robot strokes.
#   build/bin/topspin run graphs/drill_serve.yaml --summary /tmp/drill_serve.json
# The per-stroke outcomes (error to the goal, landing point, reward) are the learning curve:
# docs/results/drill_serve_outcomes.csv (`topspin learn-curves`; docs/learning.md section 11).
extends: drill_common.yaml
nodes:
  world:
    params: {goals: [2.0, 0.0], drill: serve}
  stroke:
    params: {goals: [2.0, 0.0]}
  outcomes:
    params: {file: ../docs/results/drill_serve_outcomes.csv}
