# The main job (graphs/sim_rally.yaml) with the spin camera: the overhead camera renders the ball's
# printed logo at 380 fps, the image processing logo method finds it in each crop, and
# estimation/FusedSpin combines the logo's spin with the Magnus fit over the flight by their
# uncertainties (docs/spin.md). Everything else is the main job's.
#   build/bin/topspin run graphs/sim_rally_spin_camera.yaml --summary rally_spin.json
# The same for any other rally or drill graph: --set @graphs/spin_camera.yaml (the overlay).
# Switch the spin source back by its type alone: --set nodes.spin.type=estimation/MagnusSpin
# (the camera then runs for nothing) or estimation/LogoSpin (the logo alone).
extends: sim_rally.yaml
include: [spin_camera_nodes.yaml]
nodes:
  spin: {type: estimation/FusedSpin}
