# resolved experiment configuration (a rerun into this directory must match it)
eval: {episodes: 1000, seed: 777}
seeds: [1]
budget_scale: 1
scenarios:
  - {name: 3v1_fan, episodes: 1, transfer: [3v1_fan_gap_seeking, 3v1_fan_learned]}
  - {name: hard_3v1_fan, episodes: 1, transfer: [hard_3v1_fan_gap_seeking, hard_3v1_fan_learned, hard_3v1_fan_learned_pool]}
methods:
  - name: brnn_3v1_fan
    algo: policy_file
    policy: models/3v1_fan/brnn/policy.pt
  - name: maddpg_3v1_fan
    algo: policy_file
    policy: models/3v1_fan/maddpg/policy.pt
  - name: heuristic
    algo: heuristic
  - name: intercept
    algo: intercept
  - name: pn
    algo: pn
  - name: encircle
    algo: encircle
  - name: voronoi
    algo: voronoi
# not in Resolved()
title: "uavpursuit: every pursuer method against every evader model (3v1 fan, paper and hard)"
reference: brnn_3v1_fan
parallel_runs: 1
scenario_files:
  - scenarios/3v1_fan.yaml
  - scenarios/hard/3v1_fan.yaml
