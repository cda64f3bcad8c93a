# ch45_velocity.yaml with EKI: the model stroke (robot/KukaEki stroke: model): the preparation
# pose, then the strike timed and optimised on the controller model. It needs the time to reach
# its preparation pose, so the target comes 0.6 s before the hitting time; the dissertation's
# two-pose heuristic (one pose before and one after Target 2, sent at once) is
#   --set nodes.robot.params.stroke=heuristic --set nodes.experiment.params.hit_lead=0.25
extends: ch45_velocity.yaml
nodes:
  robot: {type: robot/KukaEki, params: {return_delay: 0.6}}
  experiment: {params: {hit_lead: 0.6}}
