# configs/validated_3v1_2seeds.yaml's runs (both learners) with the encirclement reward as potential-based shaping
# (reward.encircle_shaping: potential, docs/design.md "Reward"); compare with out/validated_3v1_2seeds on the
# same 1000 evaluation episodes (seed 777).
#   build/uavpursuit experiment --config configs/potential_3v1_2seeds.yaml --out out/potential_3v1_all
# (the BRNN-RL runs were trained first as out/potential_3v1_2seeds without the MADDPG entry; copying its runs/
# in skips them)
title: "uavpursuit: 3v1 at the paper's budget, potential-based encirclement shaping, validated selection"
scenarios:
  - {name: 3v1_fan,      file: scenarios/3v1_fan.yaml,      episodes: 30000}
  - {name: 3v1_triangle, file: scenarios/3v1_triangle.yaml, episodes: 30000}
methods:
  - {name: brnn,      algo: brnn,   config: configs/brnn.yaml,
     overrides: {steps_per_update: 8, checkpoint_every_episodes: 2500,
                 validation: {every_episodes: 1500, episodes: 200},
                 reward: {encircle_shaping: potential}}}
  - {name: maddpg,    algo: maddpg, config: configs/maddpg.yaml,
     overrides: {steps_per_update: 8, checkpoint_every_episodes: 2500,
                 validation: {every_episodes: 1500, episodes: 200},
                 reward: {encircle_shaping: potential}}}
  - {name: heuristic, algo: heuristic}
reference: brnn
seeds: [1, 2]
eval: {episodes: 1000, seed: 777}
parallel_runs: 1
