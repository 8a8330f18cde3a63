# Time to a 99 % policy on the 3v1 scenarios (issue 17's ">= 99 % on each 3v1 scenario in <= 2 minutes"): the
# runs of configs/time_to_policy_3v1.yaml with the stopping rule at 99 % validation success (200 fixed
# validation episodes every 250 episodes), then 1000 held-out episodes (seed 777).
#   build/uavpursuit experiment --config configs/time_to_policy_99.yaml --out out/time_to_policy_99
# Restartable. A run that never reaches 99 % trains its whole budget (10000 episodes) and keeps its best
# validated policy.
extends: time_to_policy_3v1.yaml
title: "uavpursuit: time to a 99 % policy on the 3v1 scenarios"
methods:
  - {name: brnn,       overrides: {validation: {until_success: 0.99}}}
  - {name: maddpg,     overrides: {validation: {until_success: 0.99}}}
  - {name: mappo,      overrides: {validation: {until_success: 0.99}}}
  - {name: mappo_brnn, overrides: {validation: {until_success: 0.99}}}
