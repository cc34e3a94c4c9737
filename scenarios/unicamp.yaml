# University of Campinas (Unicamp), Brazil: the original tool's unicamp map.
name: unicamp
description: >-
  When voting cannot help: on the streets around the University of Campinas (the
  original tool's unicamp extent), landmark signs that are themselves wrong
  (advice_scope shared) mislead every MAV at once, so the advice error stays q for any
  swarm size while the recognition error still falls as p_m. The sweep sets shared
  against independent advice errors for swarms of 1 to 9 MAVs.
model: paper
terrain:
  kind: osm
  bbox: [-47.230712, -22.869486, -47.047832, -22.750422]  # west, south, east, north
  network_type: drive
landmarks:
  select: intersections
mission:
  kind: path
  segments: 6
swarm:
  size: 5
errors:
  recognition: 0.1
  advice: 0.1
  advice_scope: shared
decision:
  rule: majority
  tie_break: optimistic
  on_error: abort
run:
  replications: 200
  seed: 20210714
sweep:
  errors.advice_scope: [shared, per_mav]
  swarm.size: [1, 3, 5, 7, 9]
