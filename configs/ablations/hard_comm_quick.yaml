# The part of configs/ablations/hard_comm.yaml that fits in one working session on a shared 2-core machine:
# BRNN-RL with and without communication (`comm_layer: none`) on hard/3v1_fan (evader 10 % faster than the
# pursuers; the cooperative voronoi rule 61.6 % with messages, 48.8 % with every message lost), training
# seeds 1-3, 2000 episodes, beside every rule (docs/results.md "Communication on the hard scenarios").
#   build/uavpursuit experiment --config configs/ablations/hard_comm_quick.yaml --out out/ablations_hard_comm_quick
# Restartable. hard/5v2 (voronoi 94.7 -> 15.1 %) is in hard_comm.yaml: its 3000-episode runs took ~9 h
# of estimated time on the shared machine (long early episodes: 180 s limit, 720 decisions).
extends: hard_comm.yaml
title: "uavpursuit: BRNN-RL with and without communication on hard/3v1_fan"
scenarios:
  - {name: hard_3v1_fan, file: ../../scenarios/hard/3v1_fan.yaml, episodes: 2000}
parallel_runs: 1
