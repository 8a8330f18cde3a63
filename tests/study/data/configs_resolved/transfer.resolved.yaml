# resolved experiment configuration (a rerun into this directory must match it)
eval: {episodes: 1000, seed: 777}
seeds: [1]
budget_scale: 1
scenarios:
  - {name: 3v1_fan, episodes: 1, transfer: [2v1_fan, 4v1_fan, 5v1_fan, 4v2, 5v2, 6v2, 8v3]}
methods:
  - name: brnn_3v1_fan
    algo: policy_file
    policy: models/3v1_fan/brnn/policy.pt
  - name: brnn_3v1_triangle
    algo: policy_file
    policy: models/3v1_triangle/brnn/policy.pt
  - name: brnn_5v2
    algo: policy_file
    policy: models/5v2/brnn/policy.pt
  - name: maddpg_3v1_fan
    algo: policy_file
    policy: models/3v1_fan/maddpg/policy.pt
  - name: maddpg_5v2
    algo: policy_file
    policy: models/5v2/maddpg/policy.pt
  - name: intercept
    algo: intercept
  - name: pn
    algo: pn
  - name: voronoi
    algo: voronoi
# not in Resolved()
title: "uavpursuit: zero-shot transfer of the shipped policies across team sizes"
reference: brnn_3v1_fan
parallel_runs: 1
scenario_files:
  - scenarios/3v1_fan.yaml
