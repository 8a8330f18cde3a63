# Every BRNN-RL ablation of issue 15, same budget and training seeds, 1000 common evaluation episodes (seed 777):
#   phased optimisation off, single-stage reward (configs/ablations/phases_reward.yaml), and the actor's
#   communication layer: none (each pursuer's layer sees only itself) and CommNet-style mean pooling.
#   build/uavpursuit experiment --config configs/ablations/all.yaml --out out/ablations
# Restartable (hours: 27 runs per 3 methods on 2 cores). Runs of phases_reward.yaml have the same per-run
# configs: copy their runs/ in to skip them.
extends: phases_reward.yaml
title: "uavpursuit: BRNN-RL ablations (phased optimisation, multi-stage reward, communication layer)"
methods:
  - {name: brnn_no_comm, algo: brnn, config: ../brnn.yaml,
     overrides: {steps_per_update: 8, checkpoint_every_episodes: 2500,
                 validation: {every_episodes: 2500, episodes: 200},
                 reward: {encircle_shaping: potential}, replay_capacity: 400000, overlap_updates: true,
                 comm_layer: none}}
  - {name: brnn_mean_comm, algo: brnn, config: ../brnn.yaml,
     overrides: {steps_per_update: 8, checkpoint_every_episodes: 2500,
                 validation: {every_episodes: 2500, episodes: 200},
                 reward: {encircle_shaping: potential}, replay_capacity: 400000, overlap_updates: true,
                 comm_layer: mean}}
