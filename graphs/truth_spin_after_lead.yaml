# An overlay for any rally or drill graph (a measurement, not a robot): the predictor gets the
# spin source's estimates until its predicted hit is `lead` seconds away and the world's true
# spin from then on (eval/TruthSpinAfterLead), to find how early the right spin matters
# (docs/spin.md, "In the rally"). Both consumers of the spin get it, the estimator (whose
# Magnus term moves its velocity) and the predictor.
#   build/bin/topspin run graphs/drill_v_play.yaml --set @graphs/truth_spin_after_lead.yaml \
#     --set nodes.lead_spin.params.lead=0.3     (add --set @graphs/spin_camera.yaml for the fused spin)
nodes:
  lead_spin: {type: eval/TruthSpinAfterLead, params: {lead: 0.3}}
edges:
  - {from: spin.spin, to: lead_spin.estimate}
  - {from: world.truth, to: lead_spin.truth}
  - {from: predictor.trajectory, to: lead_spin.trajectory, delay: 0.0001}
  - {name: spin_to_predictor, from: lead_spin.spin, to: predictor.spin}
  - {name: spin_to_estimator, from: lead_spin.spin, to: estimator.spin}
