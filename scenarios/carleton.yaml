# Carleton University, Ottawa: the original tool's carleton map, from OpenStreetMap.
name: carleton
description: >-
  Voting on a real street network: the drivable streets around Carleton University,
  Ottawa (the original tool's carleton extent), with landmarks at intersections. A wrong
  reading points to a random wrong neighbour and MAVs talk over a 100 m disk radio, so
  groups that split may fly out of range of each other; compare the success of 7 MAVs
  with the ideal-radio theory.
model: paper
terrain:
  kind: osm
  bbox: [-75.732635, 45.351329, -75.661886, 45.441642]  # west, south, east, north
  network_type: drive
  consolidate_m: 15
landmarks:
  select: intersections
mission:
  kind: path
  segments: 10
  flight: straight
swarm:
  size: 7
  speed_mps: 8.0
  formation_spacing_m: 3.0
errors:
  recognition: 0.1
  advice: 0.1
  alternatives: neighbours
decision:
  rule: majority
  tie_break: random
  on_error: abort
radio:
  model: disk
  range_m: 100
  loss: 0.05
  latency_s: 0.01
  vote_window_s: 1.0
energy:
  model: difranco2016
run:
  replications: 200
  seed: 20210714
