# The 3v1 part of configs/time_to_policy.yaml (every learner until 95 % validation success, then 1000 held-out
# episodes), which fits in one working session on 2 cores: 2 scenarios x 4 learners x 3 seeds = 24 runs.
#   build/uavpursuit experiment --config configs/time_to_policy_3v1.yaml --out out/time_to_policy_3v1
# Restartable. 5v2 is in time_to_policy.yaml (its runs take up to hours when the target is not reached).
extends: time_to_policy.yaml
title: "uavpursuit: time to a 95 % policy on the 3v1 scenarios"
scenarios:
  - {name: 3v1_fan,      file: scenarios/3v1_fan.yaml,      episodes: 10000}
  - {name: 3v1_triangle, file: scenarios/3v1_triangle.yaml, episodes: 10000}
