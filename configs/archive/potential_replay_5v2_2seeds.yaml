# configs/archive/potential_5v2_2seeds.yaml with a replay of 400,000 transitions instead of 100,000 (≈ 900
# instead of ≈ 230 5v2 episodes of 440 decisions): 10,000-episode probes of seed 2 (out/probes3,
# docs/results.md) validated 60.5/44/57.5/68.5 % at episodes 2500-10,000 with it, 51.5/21/15 % without
# (≈ 1.3 GiB RSS, 1 GB checkpoints).
#   build/uavpursuit experiment --config configs/archive/potential_replay_5v2_2seeds.yaml --out out/potential_replay_5v2_2seeds
extends: potential_5v2_2seeds.yaml
title: "uavpursuit: 5v2 at the paper's budget, potential-based encirclement shaping, 400k-transition replay, validated selection"
methods:
  - {name: brnn, overrides: {replay_capacity: 400000}}
