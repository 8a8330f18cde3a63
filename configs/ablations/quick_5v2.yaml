# The 5v2 part of the BRNN-RL ablations at 2000 episodes (configs/ablations/quick.yaml ran the 3v1 scenarios):
# BRNN-RL as shipped, phased optimisation off, the single-stage reward and no communication (each pursuer's
# layer sees only itself), training seeds 1-3, 1000 common evaluation episodes (seed 777). Mean pooling is left
# out to fit one session (12 runs; ~4 min each on one core).
#   build/uavpursuit experiment --config configs/ablations/quick_5v2.yaml --out out/ablations_quick_5v2
# Restartable.
extends: quick.yaml
title: "uavpursuit: BRNN-RL ablations at 2000 episodes on 5v2 (phased optimisation, reward, communication)"
scenarios:
  - {name: 5v2, file: ../../scenarios/5v2.yaml, episodes: 2000}
methods:
  - {name: brnn_mean_comm, drop: true}
parallel_runs: 1
