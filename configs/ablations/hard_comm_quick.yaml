# The part of configs/ablations/hard_comm.yaml that fits in one working session on 2 cores: BRNN-RL with and
# without communication (`comm_layer: none`) on the two hard scenarios where the cooperative voronoi rule
# depends most on its messages (hard/5v2: 94.7 % -> 15.1 % with every message lost; hard/3v1_fan: 61.6 ->
# 48.8 %), training seeds 1-3, beside every rule (docs/results.md "Communication on the hard scenarios").
#   build/uavpursuit experiment --config configs/ablations/hard_comm_quick.yaml --out out/ablations_hard_comm_quick
# Restartable.
extends: hard_comm.yaml
title: "uavpursuit: BRNN-RL with and without communication on hard/3v1_fan and hard/5v2"
scenarios:
  - {name: hard_3v1_fan, file: ../../scenarios/hard/3v1_fan.yaml, episodes: 2000}
  - {name: hard_5v2,     file: ../../scenarios/hard/5v2.yaml,     episodes: 3000}
parallel_runs: 1
