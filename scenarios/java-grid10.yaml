# The original Java MAVSIM setup on its 10 x 10 grid, in compatibility mode.
name: java-grid10
description: >-
  The mavsim-java model (docs/model.md 3.4) on the 10 x 10, 100 m grid: 25% of the nodes
  drawn as landmarks per replication, a tour of all of them in random order along the
  streets, plurality voting of m = 5 MAVs with p = q = 0.1, and the original's round
  accuracy and quadratic energy metrics, to compare with its published figures.
model: mavsim-java
terrain:
  kind: grid
  rows: 10
  cols: 10
  spacing_m: 100
swarm:
  size: 5
errors:
  recognition: 0.1
  advice: 0.1
run:
  replications: 100
  seed: 20210714
