# Institut Polytechnique de Paris (Telecom SudParis), Saclay campus: the original's paris map.
name: ipp
description: >-
  Errors that cost energy: on the streets of the Saclay plateau around Telecom SudParis
  (the original tool's paris extent), a swarm that takes a wrong turn backtracks to the
  last confirmed landmark and retries, with a battery of 150 kJ per MAV. Studies how
  recognition and advice errors turn into extra flight energy (E = P(s) d / s, 3DR IRIS+
  power fit) and battery losses instead of failed missions.
model: paper
terrain:
  kind: osm
  bbox: [2.077910, 48.700143, 2.237991, 48.747366]  # west, south, east, north
  network_type: drive
landmarks:
  select: intersections
mission:
  kind: path
  segments: 8
swarm:
  size: 5
  speed_mps: 6.0
  battery_j: 150000
errors:
  recognition: 0.15
  advice: 0.15
  alternatives: neighbours
decision:
  rule: majority
  tie_break: random
  on_error: backtrack
  max_retries: 3
radio:
  model: log_distance
  vote_window_s: 1.0
energy:
  model: difranco2016
run:
  replications: 200
  seed: 20210714
