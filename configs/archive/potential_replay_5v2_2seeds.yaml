# configs/validated_5v2_2seeds.yaml with the encirclement reward as potential-based shaping
# (reward.encircle_shaping: potential, docs/design.md "Reward"): the level term paid 0.5 per pursuer per
# decision near an uncaptured evader, more than a fast capture earns; the potential term telescopes.
# The replay holds 400,000 transitions instead of 100,000 (≈ 900 instead of ≈ 230 5v2 episodes of 440
# decisions): 10,000-episode probes of seed 2 (out/probes3, docs/results.md) validated 60.5/44/57.5/68.5 % at
# episodes 2500-10,000 with it, 51.5/21/15 % without (≈ 1.3 GiB RSS, 1 GB checkpoints).
#   build/uavpursuit experiment --config configs/potential_replay_5v2_2seeds.yaml --out out/potential_replay_5v2_2seeds
title: "uavpursuit: 5v2 at the paper's budget, potential-based encirclement shaping, 400k-transition replay, validated selection"
scenarios:
  - {name: 5v2, file: scenarios/5v2.yaml, episodes: 50000}
methods:
  - {name: brnn,      algo: brnn,   config: configs/brnn.yaml,
     overrides: {steps_per_update: 8, checkpoint_every_episodes: 2500,
                 validation: {every_episodes: 2500, episodes: 200},
                 reward: {encircle_shaping: potential}, replay_capacity: 400000}}
  - {name: heuristic, algo: heuristic}
reference: brnn
seeds: [2, 1]
eval: {episodes: 1000, seed: 777}
parallel_runs: 1
