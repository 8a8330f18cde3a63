# One policy for any team size (issue 16): `mappo_brnn` (the BRNN-RL communication actor trained with PPO)
# trained on scenarios/teams/2to6v1_fan.yaml -- the 3v1 fan start with 2 to 6 pursuers, the team size drawn per
# episode -- and evaluated on each size's own file (transfer:), beside the same learner trained on each size
# alone (same budget, seeds and validation), with the shipped 3v1 BRNN-RL policy and the rules as references.
# An episode of the multi-size file with K pursuers is bit for bit that of the K-pursuer file from the same seed
# (tests/env/team_sizes_test.cc), so its validation is a mixture of the five files.
#   build/uavpursuit experiment --config configs/team_sizes.yaml --out out/team_sizes
# Restartable. 6 training scenarios x 3 seeds = 18 runs of 2000 episodes.
title: "uavpursuit: one policy for 2 to 6 pursuers vs policies trained per team size (3v1 fan start)"
scenarios:
  - name: 2to6v1_fan
    file: scenarios/teams/2to6v1_fan.yaml
    episodes: 2000
    transfer:
      - {file: scenarios/teams/2v1_fan.yaml}
      - {file: scenarios/3v1_fan.yaml}
      - {file: scenarios/teams/4v1_fan.yaml}
      - {file: scenarios/teams/5v1_fan.yaml}
      - {file: scenarios/teams/6v1_fan.yaml}
  - {name: 2v1_fan, file: scenarios/teams/2v1_fan.yaml, episodes: 2000}
  - {name: 3v1_fan, file: scenarios/3v1_fan.yaml,       episodes: 2000}
  - {name: 4v1_fan, file: scenarios/teams/4v1_fan.yaml, episodes: 2000}
  - {name: 5v1_fan, file: scenarios/teams/5v1_fan.yaml, episodes: 2000}
  - {name: 6v1_fan, file: scenarios/teams/6v1_fan.yaml, episodes: 2000}
methods:
  - {name: mappo_brnn, algo: mappo_brnn, config: configs/mappo_brnn.yaml,
     overrides: {checkpoint_every_episodes: 500, validation: {every_episodes: 250, episodes: 200}}}
  - {name: brnn_3v1_fan, policy: models/3v1_fan/brnn/policy.pt}
  - {name: intercept, algo: intercept}
  - {name: voronoi,   algo: voronoi}
reference: mappo_brnn
seeds: [1, 2, 3]
eval: {episodes: 1000, seed: 777}
parallel_runs: 1
