# What communication buys BRNN-RL where cooperation is necessary: the hard scenarios (configs/hard.yaml,
# scenarios/hard/: evaders as fast as or faster than the pursuers; the cooperative voronoi rule loses 13-79
# points of success when every message is lost, docs/results.md) with BRNN-RL and BRNN-RL without
# communication (`comm_layer: none`) at the same budget, training seeds 1-3, beside every rule. BRNN-RL here
# trains at the study's settings (one update per 8 VecEnv steps, overlapped updates, best validated policy).
#   build/uavpursuit experiment --config configs/ablations/hard_comm.yaml --out out/ablations_hard_comm
# Restartable; hours on 2 cores (24 training runs, the 180 s limit makes early episodes long).
extends: ../hard.yaml
title: "uavpursuit: BRNN-RL with and without communication on the hard scenarios"
methods:
  - {name: brnn, overrides: {steps_per_update: 8, overlap_updates: true, checkpoint_every_episodes: 500}}
  - {name: brnn_no_comm, algo: brnn, config: ../brnn.yaml,
     overrides: {reward: {encircle_shaping: potential}, replay_capacity: 400000,
                 validation: {every_episodes: 500, episodes: 200},
                 steps_per_update: 8, overlap_updates: true, checkpoint_every_episodes: 500,
                 comm_layer: none}}
seeds: [1, 2, 3]
