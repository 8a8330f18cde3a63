# configs/validated_5v2_2seeds.yaml with the encirclement reward as potential-based shaping
# (reward.encircle_shaping: potential, docs/design.md "Reward"): the level term paid 0.5 per pursuer per
# decision near an uncaptured evader, more than a fast capture earns; the potential term telescopes.
#   build/uavpursuit experiment --config configs/potential_5v2_2seeds.yaml --out out/potential_5v2_2seeds
title: "uavpursuit: 5v2 at the paper's budget, potential-based encirclement shaping, validated selection"
scenarios:
  - {name: 5v2, file: scenarios/5v2.yaml, episodes: 50000}
methods:
  - {name: brnn,      algo: brnn,   config: configs/brnn.yaml,
     overrides: {steps_per_update: 8, checkpoint_every_episodes: 2500,
                 validation: {every_episodes: 2500, episodes: 200},
                 reward: {encircle_shaping: potential}}}
  - {name: heuristic, algo: heuristic}
reference: brnn
seeds: [2, 1]
eval: {episodes: 1000, seed: 777}
parallel_runs: 1
