# configs/archive/validated_5v2_2seeds.yaml with the encirclement reward as potential-based shaping
# (reward.encircle_shaping: potential, docs/design.md "Reward"): the level term paid 0.5 per pursuer per
# decision near an uncaptured evader, more than a fast capture earns; the potential term telescopes.
#   build/uavpursuit experiment --config configs/archive/potential_5v2_2seeds.yaml --out out/potential_5v2_2seeds
extends: validated_5v2_2seeds.yaml
title: "uavpursuit: 5v2 at the paper's budget, potential-based encirclement shaping, validated selection"
methods:
  - {name: brnn, overrides: {reward: {encircle_shaping: potential}}}
seeds: [2, 1]
