# The paper's model on the original tool's 25 x 25 grid: long missions.
name: grid25
description: >-
  How far majority voting carries a long flight plan: 20-segment paths on the 25 x 25
  grid of landmarks 100 m apart (the original tool's larger grid), p = q = 0.2, swarms
  of 1 to 9 MAVs. A single MAV almost never arrives (0.8^40, about 1e-4) while a swarm
  of 9 does in about 45% of the missions; the sweep gives the curve to compare with
  ((1 - p_m)(1 - q_m))^k.
model: paper
terrain:
  kind: grid
  rows: 25
  cols: 25
  spacing_m: 100
landmarks:
  select: all
mission:
  kind: path
  segments: 20
swarm:
  size: 7
  speed_mps: 5.0
errors:
  recognition: 0.2
  advice: 0.2
decision:
  rule: majority
  tie_break: optimistic
  on_error: abort
run:
  replications: 400
  seed: 20210714
sweep:
  swarm.size: [1, 3, 5, 7, 9]
