# configs/archive/validated_3v1_2seeds.yaml's runs (both learners) with the encirclement reward as
# potential-based shaping (reward.encircle_shaping: potential, docs/design.md "Reward"); compare with
# out/validated_3v1_2seeds on the same 1000 evaluation episodes (seed 777).
#   build/uavpursuit experiment --config configs/archive/potential_3v1_2seeds.yaml --out out/potential_3v1_all
# (the BRNN-RL runs were trained first as out/potential_3v1_2seeds without the MADDPG entry; copying its runs/
# in skips them)
extends: validated_3v1_2seeds.yaml
title: "uavpursuit: 3v1 at the paper's budget, potential-based encirclement shaping, validated selection"
methods:
  - {name: brnn,   overrides: {reward: {encircle_shaping: potential}}}
  - {name: maddpg, overrides: {reward: {encircle_shaping: potential}}}
