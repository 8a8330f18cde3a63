# Training on what each pursuer held (`held_message_updates: true`, docs/design.md "Updates on the held
# messages") against the default centralized updates, under a lossy, late channel (half the messages lost,
# the rest 0.5 s = 2 decisions late, a held message kept up to 2 s), trained and evaluated on that channel:
# 3v1_triangle (where communication helped in the 2000-episode ablation; BRNN-RL does not learn hard/3v1_fan at
# this budget, docs/results.md), 2000 episodes, seeds 1-3, beside the rules evaluated on the same channel.
#   build/uavpursuit experiment --config configs/ablations/held_messages.yaml --out out/ablations_held_messages
# Restartable.
title: "uavpursuit: BRNN-RL updates on the held messages vs centralized updates, 50 % loss + 0.5 s latency"
scenarios:
  - {name: 3v1_triangle, file: ../../scenarios/3v1_triangle.yaml, episodes: 2000,
     comms: "loss: 0.5, latency_s: 0.5"}
methods:
  - {name: brnn, algo: brnn, config: ../brnn.yaml,
     overrides: {reward: {encircle_shaping: potential}, replay_capacity: 400000,
                 validation: {every_episodes: 500, episodes: 200},
                 steps_per_update: 8, overlap_updates: true, checkpoint_every_episodes: 500}}
  - {name: brnn_held, algo: brnn, config: ../brnn.yaml,
     overrides: {reward: {encircle_shaping: potential}, replay_capacity: 400000,
                 validation: {every_episodes: 500, episodes: 200},
                 steps_per_update: 8, overlap_updates: true, checkpoint_every_episodes: 500,
                 held_message_updates: true}}
  - {name: intercept, algo: intercept}
  - {name: pn,        algo: pn}
  - {name: voronoi,   algo: voronoi}
reference: brnn_held
seeds: [1, 2, 3]
eval: {episodes: 1000, seed: 777}
parallel_runs: 1
