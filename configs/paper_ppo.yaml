# The paper's three scenarios with the BRNN-RL actor trained by PPO (`mappo_brnn`) against the guidance-law
# rules, for issue 16's "capture time at or below the best rule's at equal or higher success" (the best rule:
# pn on 3v1_fan and 3v1_triangle, encircle on 5v2; docs/results.md "Guidance-law rules"). Validated selection
# (200 fixed episodes every 250; more captures, or as many in a shorter mean time) keeps the fastest policy
# at full success; 1000 held-out episodes (seed 777), the evaluation of every study here.
#   build/uavpursuit experiment --config configs/paper_ppo.yaml --out out/paper_ppo
# Restartable. One core per run; 4000 / 4000 / 8000 episodes per run, training seeds 1-3.
title: "uavpursuit: mappo_brnn against the guidance-law rules on the paper's scenarios"
scenarios:
  - {name: 3v1_fan,      file: scenarios/3v1_fan.yaml,      episodes: 4000}
  - {name: 3v1_triangle, file: scenarios/3v1_triangle.yaml, episodes: 4000}
  - {name: 5v2,          file: scenarios/5v2.yaml,          episodes: 8000}
methods:
  - {name: mappo_brnn, algo: mappo_brnn, config: configs/mappo_brnn.yaml,
     overrides: {checkpoint_every_episodes: 500, validation: {every_episodes: 250, episodes: 200}}}
  - {name: pn,        algo: pn}
  - {name: intercept, algo: intercept}
  - {name: encircle,  algo: encircle}
reference: mappo_brnn
seeds: [1, 2, 3]
eval: {episodes: 1000, seed: 777}
parallel_runs: 1
