# The paper's model on the original tool's 10 x 10 grid (Barbeau et al. 2021).
name: grid10
description: >-
  Majority voting (Algorithms 1-2) of a 5-MAV swarm on a 10 x 10 grid of landmarks
  100 m apart, with recognition and advice errors p = q = 0.1 on a 5-segment path.
  With ideal radio, binary alternatives and abort on error the mission success rate
  must match ((1 - p_m)(1 - q_m))^k; compare with a single MAV (--set swarm.size=1).
model: paper
terrain:
  kind: grid
  rows: 10
  cols: 10
  spacing_m: 100
landmarks:
  select: all
mission:
  kind: path
  segments: 5
swarm:
  size: 5
  speed_mps: 5.0
errors:
  recognition: 0.1
  advice: 0.1
  alternatives: binary
  advice_scope: per_mav
decision:
  rule: majority
  tie_break: optimistic
  on_error: abort
radio:
  model: ideal
energy:
  model: difranco2016
run:
  replications: 500
  seed: 20210714
