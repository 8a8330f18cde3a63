# Ablations of BRNN-RL (issue 15): what phased optimisation and the multi-stage reward buy, same budget and
# training seeds as the paper study's BRNN-RL, 1000 common evaluation episodes (seed 777).
#   build/uavpursuit experiment --config configs/ablations/phases_reward.yaml --out out/ablations
# All three learners train with overlap_updates (half the wall time of the study's sequential setting).
# Restartable. The communication ablations (no communication, mean pooling) are configs/ablations/all.yaml.
extends: ../paper.yaml
title: "uavpursuit: BRNN-RL ablations (phased optimisation, multi-stage reward)"
methods:
  - {name: maddpg, drop: true}
  - {name: heuristic, drop: true}
  - {name: brnn, overrides: {overlap_updates: true}}
  # (a)-(c) off: critic-only warm-up, delayed actor updates and learning-rate decay (curriculum is off already).
  - {name: brnn_no_phases, algo: brnn, config: ../brnn.yaml,
     overrides: {steps_per_update: 8, checkpoint_every_episodes: 2500,
                 validation: {every_episodes: 2500, episodes: 200},
                 reward: {encircle_shaping: potential}, replay_capacity: 400000, overlap_updates: true,
                 critic_warmup_episodes: 0, actor_delay: 1, lr_decay: 1.0}}
  # Single-stage reward: the closing-rate term everywhere, no encirclement term; capture, success and the
  # penalties unchanged.
  - {name: brnn_single_reward, algo: brnn, config: ../brnn.yaml,
     overrides: {steps_per_update: 8, checkpoint_every_episodes: 2500,
                 validation: {every_episodes: 2500, episodes: 200},
                 reward: {encircle_shaping: potential, encircle: 0}, replay_capacity: 400000,
                 overlap_updates: true}}
reference: brnn
seeds: [1, 2, 3]
parallel_runs: 1
