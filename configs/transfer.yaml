# Zero-shot transfer of the shipped policies (models/, docs/results.md "Shipped policies") and the rules across
# team sizes: every method evaluated on the paper's 3v1 fan and on copies with other teams
# (scenarios/teams/: the paper files with only `teams:` changed), 1000 common episodes each (seed 777). A
# policy whose networks do not fit a team (MADDPG: sized for its N; every policy: sized for its number of
# evaders) is refused. The report's "Transfer" section is the table and the heat map.
#   build/uavpursuit experiment --config configs/transfer.yaml --out out/transfer     # no training; ~10 s on 2 cores
title: "uavpursuit: zero-shot transfer of the shipped policies across team sizes"
scenarios:
  - name: 3v1_fan
    file: scenarios/3v1_fan.yaml
    episodes: 1          # no learned method here: nothing is trained
    transfer:
      - {file: scenarios/teams/2v1_fan.yaml}
      - {file: scenarios/teams/4v1_fan.yaml}
      - {file: scenarios/teams/5v1_fan.yaml}
      - {file: scenarios/teams/4v2.yaml}
      - {file: scenarios/5v2.yaml}
      - {file: scenarios/teams/6v2.yaml}
      - {file: scenarios/teams/8v3.yaml}
methods:
  - {name: brnn_3v1_fan,      policy: models/3v1_fan/brnn/policy.pt}
  - {name: brnn_3v1_triangle, policy: models/3v1_triangle/brnn/policy.pt}
  - {name: brnn_5v2,          policy: models/5v2/brnn/policy.pt}
  - {name: maddpg_3v1_fan,    policy: models/3v1_fan/maddpg/policy.pt}
  - {name: maddpg_5v2,        policy: models/5v2/maddpg/policy.pt}
  - {name: intercept, algo: intercept}
  - {name: pn,        algo: pn}
  - {name: voronoi,   algo: voronoi}
reference: brnn_3v1_fan
seeds: [1]
eval: {episodes: 1000, seed: 777}
parallel_runs: 1
