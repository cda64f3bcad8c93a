# An overlay for any rally or drill graph: the spin camera and the fused spin instead of the
# Magnus fit alone (graphs/spin_camera_nodes.yaml: camera, cropper, logo method;
# estimation/FusedSpin takes the node `spin`'s place with the same parameters).
#   build/bin/topspin run graphs/drill_v_play.yaml --set @graphs/spin_camera.yaml
# The main job's variant is graphs/sim_rally_spin_camera.yaml.
include: [spin_camera_nodes.yaml]
nodes:
  spin: {type: estimation/FusedSpin}
