# configs/archive/potential_replay_5v2_2seeds.yaml with MADDPG trained on the same settings (potential-based
# encirclement shaping, 400,000-transition replay, validated selection), so the 5v2 row compares
# algorithms only. The BRNN-RL runs are those of out/potential_replay_5v2_2seeds (same per-run config:
# copied in with `cp -al`, the experiment skips finished runs and evaluations).
#   build/uavpursuit experiment --config configs/archive/potential_replay_5v2_all.yaml --out out/potential_replay_5v2_all
# (Extends paper_1seed.yaml, whose methods are in this order, rather than potential_replay_5v2_2seeds.yaml,
# which dropped MADDPG: re-adding it there would append it after the heuristic.)
extends: paper_1seed.yaml
title: "uavpursuit: 5v2 at the paper's budget, both learners with potential-based encirclement shaping and a 400k-transition replay, validated selection"
scenarios:
  - {name: 5v2, file: scenarios/5v2.yaml, episodes: 50000}
methods:  # merged by name over the base's (steps_per_update 8, checkpoint_every_episodes 2500 stay)
  - {name: brnn,   overrides: {validation: {every_episodes: 2500, episodes: 200},
                               reward: {encircle_shaping: potential}, replay_capacity: 400000}}
  - {name: maddpg, overrides: {validation: {every_episodes: 2500, episodes: 200},
                               reward: {encircle_shaping: potential}, replay_capacity: 400000}}
seeds: [2, 1]
parallel_runs: 1
