# The paper's study (configs/paper.yaml) on 5v2 with the closing rate toward the evader that was the nearest
# (reward.closing: same_target, train's default since the eighth session; docs/results.md "Why BRNN-RL
# collapses on 5v2"). Only 5v2: with one evader the two closing rates are the same reward bit for bit, so the
# 3v1 runs of configs/paper.yaml are this study's too. Same budgets, seeds, validation and evaluation.
#   build/uavpursuit experiment --config configs/paper_same_target.yaml --out out/paper_same_target
# About 8 h on 2 cores (10 runs, two at a time: 5v2 BRNN-RL 40-60 min, MADDPG 1-1.5 h); restartable.
extends: paper.yaml
title: "uavpursuit: the paper's 5v2 with reward.closing: same_target"
scenarios:
  - {name: 5v2, file: scenarios/5v2.yaml, episodes: 50000}
methods:
  - {name: brnn,   overrides: {reward: {closing: same_target}}}
  - {name: maddpg, overrides: {reward: {closing: same_target}}}
