# configs/archive/validated_5v2.yaml with phased optimisation's learning-rate stage stretched over the whole
# budget: both learning rates decay linearly to 10 % over the 50,000 episodes (brnn.yaml: to 30 % over the
# first 3000), to test whether the 5v2 BRNN-RL policy's late oscillation is a step-size effect.
#   build/uavpursuit experiment --config configs/archive/validated_5v2_lrdecay.yaml --out out/validated_5v2_lrdecay
extends: validated_5v2.yaml
title: "uavpursuit: 5v2 at the paper's budget, learning rate decayed over the budget, validated selection"
methods:
  - {name: brnn, overrides: {lr_decay: 0.1, lr_decay_episodes: 50000}}
