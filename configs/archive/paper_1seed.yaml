# The paper's training budgets (30,000 / 30,000 / 50,000 episodes) with one training seed: what a 2-core
# machine runs in about three hours (the 5v2 MADDPG run alone takes about 2 h). docs/results.md reports
# it; the shipped models/ come from it. The base of the other archived configs (extends:).
#   build/uavpursuit experiment --config configs/archive/paper_1seed.yaml --out out/paper_1seed
# Both learners take the same update-to-data ratio for this budget: one batch-256 update per 8 VecEnv steps
# (8 x 16 = 128 transitions; each transition is replayed twice on average) instead of the reduced study's
# one per 2 steps. At 2000 episodes on 3v1_fan, seed 1, that trains 1.5x faster with steps_per_update 4 and
# 2.2x faster with 8 (docs/performance.md); 30,000 episodes give 15x the data, so fewer replays per transition.
title: "uavpursuit: the paper's budgets, one training seed"
scenarios:
  - {name: 3v1_fan,      file: scenarios/3v1_fan.yaml,      episodes: 30000}
  - {name: 3v1_triangle, file: scenarios/3v1_triangle.yaml, episodes: 30000}
  - {name: 5v2,          file: scenarios/5v2.yaml,          episodes: 50000}
methods:
  - {name: brnn,      algo: brnn,   config: configs/brnn.yaml,
     overrides: {steps_per_update: 8, checkpoint_every_episodes: 2500}}
  - {name: maddpg,    algo: maddpg, config: configs/maddpg.yaml,
     overrides: {steps_per_update: 8, checkpoint_every_episodes: 2500}}
  - {name: heuristic, algo: heuristic}
reference: brnn
seeds: [1]
eval: {episodes: 1000, seed: 777}
parallel_runs: 2
