# Does the 400,000-transition replay that 5v2 needed (configs/archive/potential_replay_5v2_2seeds.yaml) also
# suit 3v1? BRNN-RL of configs/archive/potential_3v1_2seeds.yaml, seed 1, with replay_capacity 400000
# (≈ 2700 3v1 episodes instead of ≈ 680); compare with out/potential_3v1_all on the same 1000 evaluation
# episodes (scripts/paired_compare.py). Deciding input for switching configs/paper.yaml to these settings.
#   build/uavpursuit experiment --config configs/archive/potential_replay_3v1.yaml --out out/potential_replay_3v1
extends: potential_3v1_2seeds.yaml
title: "uavpursuit: 3v1 BRNN-RL, potential-based encirclement shaping, 400k-transition replay, validated selection"
methods:
  - {name: brnn,   overrides: {replay_capacity: 400000}}
  - {name: maddpg, drop: true}
seeds: [1]
