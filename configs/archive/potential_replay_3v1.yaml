# Does the 400,000-transition replay that 5v2 needed (configs/potential_replay_5v2_2seeds.yaml) also suit
# 3v1? BRNN-RL of configs/potential_3v1_2seeds.yaml, seed 1, with replay_capacity 400000 (≈ 2700 3v1
# episodes instead of ≈ 680); compare with out/potential_3v1_all on the same 1000 evaluation episodes
# (scripts/paired_compare.py). Deciding input for switching configs/paper.yaml to these settings.
#   build/uavpursuit experiment --config configs/potential_replay_3v1.yaml --out out/potential_replay_3v1
title: "uavpursuit: 3v1 BRNN-RL, potential-based encirclement shaping, 400k-transition replay, validated selection"
scenarios:
  - {name: 3v1_fan,      file: scenarios/3v1_fan.yaml,      episodes: 30000}
  - {name: 3v1_triangle, file: scenarios/3v1_triangle.yaml, episodes: 30000}
methods:
  - {name: brnn,      algo: brnn,   config: configs/brnn.yaml,
     overrides: {steps_per_update: 8, checkpoint_every_episodes: 2500,
                 validation: {every_episodes: 1500, episodes: 200},
                 reward: {encircle_shaping: potential}, replay_capacity: 400000}}
  - {name: heuristic, algo: heuristic}
reference: brnn
seeds: [1]
eval: {episodes: 1000, seed: 777}
parallel_runs: 1
