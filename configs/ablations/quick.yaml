# Every BRNN-RL ablation of issue 15 (configs/ablations/all.yaml: phased optimisation off, single-stage reward,
# no communication, CommNet-style mean pooling) at a budget that fits one 2-core session: 2000 episodes per
# 3v1 run (BRNN-RL's validation passes 95 % by episode 500 on the fan and ~1750 on the triangle, docs/
# performance.md "Time to a good policy"), validation every 500 episodes so each run keeps its best policy.
# 3 seeds x 5 variants x 2 scenarios = 30 runs, about 6 min each on one core.
#   build/uavpursuit experiment --config configs/ablations/quick.yaml --out out/ablations_quick
# The question it answers is "at this budget, does X change success or capture time", not what X reaches
# asymptotically (configs/ablations/all.yaml, paper budgets; 5v2: configs/ablations/short.yaml). Restartable.
extends: all.yaml
title: "uavpursuit: BRNN-RL ablations at 2000 episodes on 3v1 (phased optimisation, reward, communication)"
scenarios:
  - {name: 3v1_fan,      file: ../../scenarios/3v1_fan.yaml,      episodes: 2000}
  - {name: 3v1_triangle, file: ../../scenarios/3v1_triangle.yaml, episodes: 2000}
methods:
  - {name: brnn,               overrides: {checkpoint_every_episodes: 500, validation: {every_episodes: 500}}}
  - {name: brnn_no_phases,     overrides: {checkpoint_every_episodes: 500, validation: {every_episodes: 500}}}
  - {name: brnn_single_reward, overrides: {checkpoint_every_episodes: 500, validation: {every_episodes: 500}}}
  - {name: brnn_no_comm,       overrides: {checkpoint_every_episodes: 500, validation: {every_episodes: 500}}}
  - {name: brnn_mean_comm,     overrides: {checkpoint_every_episodes: 500, validation: {every_episodes: 500}}}
parallel_runs: 2
