# A reduced version of configs/paper.yaml that fits a 2-core laptop session: about 7 % of the paper's training
# budgets, two training seeds, the same 1000 common evaluation episodes. docs/results.md reports it.
#   build/uavpursuit experiment --config configs/quick.yaml --out out/quick
title: "uavpursuit: reduced reproduction (2000/2000/3000 episodes, 2 seeds)"
scenarios:
  - {name: 3v1_fan,      file: scenarios/3v1_fan.yaml,      episodes: 2000}
  - {name: 3v1_triangle, file: scenarios/3v1_triangle.yaml, episodes: 2000}
  - {name: 5v2,          file: scenarios/5v2.yaml,          episodes: 3000}
methods:
  - {name: brnn,      algo: brnn,   config: configs/brnn.yaml}
  - {name: maddpg,    algo: maddpg, config: configs/maddpg.yaml}
  - {name: heuristic, algo: heuristic}
reference: brnn
seeds: [1, 2]
eval: {episodes: 1000, seed: 777}
parallel_runs: 2
