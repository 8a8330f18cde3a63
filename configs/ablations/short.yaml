# Every BRNN-RL ablation of issue 15 (configs/ablations/all.yaml: phased optimisation off, single-stage reward,
# no communication, CommNet-style mean pooling) at a shorter training budget, so that 3 seeds x 5 variants x
# 3 scenarios fit in a working day on 2 cores: 8000 episodes on 3v1 (validation plateaus by ~7500 in the
# 30000-episode runs), 20000 on 5v2 (BRNN-RL passes 95 % training success at ~18400). The question it answers
# is "at this budget, does X change success or capture time", not "what does X reach asymptotically".
#   build/uavpursuit experiment --config configs/ablations/short.yaml --out out/ablations_short
# Restartable; `nice` it to leave the machine usable.
extends: all.yaml
title: "uavpursuit: BRNN-RL ablations at a short budget (phased optimisation, multi-stage reward, communication)"
scenarios:
  - {name: 3v1_fan,      file: ../../scenarios/3v1_fan.yaml,      episodes: 8000}
  - {name: 3v1_triangle, file: ../../scenarios/3v1_triangle.yaml, episodes: 8000}
  - {name: 5v2,          file: ../../scenarios/5v2.yaml,          episodes: 20000}
parallel_runs: 2
