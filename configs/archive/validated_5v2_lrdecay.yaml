# configs/validated_5v2.yaml with phased optimisation's learning-rate stage stretched over the whole budget:
# both learning rates decay linearly to 10 % over the 50,000 episodes (brnn.yaml: to 30 % over the first
# 3000), to test whether the 5v2 BRNN-RL policy's late oscillation is a step-size effect.
#   build/uavpursuit experiment --config configs/validated_5v2_lrdecay.yaml --out out/validated_5v2_lrdecay
title: "uavpursuit: 5v2 at the paper's budget, learning rate decayed over the budget, validated selection"
scenarios:
  - {name: 5v2, file: scenarios/5v2.yaml, episodes: 50000}
methods:
  - {name: brnn,      algo: brnn,   config: configs/brnn.yaml,
     overrides: {steps_per_update: 8, checkpoint_every_episodes: 2500, lr_decay: 0.1, lr_decay_episodes: 50000,
                 validation: {every_episodes: 2500, episodes: 200}}}
  - {name: heuristic, algo: heuristic}
reference: brnn
seeds: [1]
eval: {episodes: 1000, seed: 777}
parallel_runs: 1
