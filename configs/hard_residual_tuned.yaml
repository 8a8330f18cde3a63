# The learned correction on the cooperative rule with its wall margin tuned: voronoi's cell computed in the
# arena square shrunk by wall_inset_m = 500 m (docs/design.md "Cooperative Voronoi pursuit"). Tuned on a
# separate episode set (1000 episodes, seed 123; insets 0 / 250 / 500 / 750 / 1000 m) where 500 m is the best or
# within 0.4 points of it on every hard file, it is a stronger reference than the default (seed 777: hard
# 3v1 fan 69.7 against 61.6 %, 4v1 fan 73.9 against 66.2 %, 5v2 97.1 against 94.7 %, 8v3 71.8 against 59.9 %),
# and a stronger base for the residual learner of configs/hard_residual.yaml (mappo_brnn flying
# clamp(rule + 0.1 x actor), sigma 0.2 at the start, the entropy bonus on the squashed action).
#   build/uavpursuit experiment --config configs/hard_residual_tuned.yaml --out out/hard_residual_tuned
# Restartable; 3 training runs per scenario, two at a time (12-16 min per hard-fan run on one core; 8v3 runs
# 3000 episodes: its validation peaks by episode 1500 in every earlier run, docs/results.md).
title: "uavpursuit: a learned residual on voronoi with a tuned wall margin, on the hard starts, against every rule"
scenarios:
  - {name: hard_3v1_fan, file: scenarios/hard/3v1_fan.yaml, episodes: 8000}
  - {name: hard_4v1_fan, file: scenarios/hard/4v1_fan.yaml, episodes: 8000}
  - {name: hard_5v2,     file: scenarios/hard/5v2.yaml,     episodes: 8000}
  - {name: hard_8v3,     file: scenarios/hard/8v3.yaml,     episodes: 3000}
methods:
  - {name: mappo_brnn_res_voronoi500, algo: mappo_brnn, config: configs/mappo_brnn.yaml,
     overrides: {residual_on: "voronoi:wall_inset_m=500", residual_scale: 0.1,
                 ppo: {init_log_std: -1.6, entropy: squashed},
                 checkpoint_every_episodes: 1000, validation: {every_episodes: 500, episodes: 200}}}
  - {name: pn,         algo: pn}
  - {name: voronoi,    algo: voronoi}
  - {name: voronoi500, algo: "voronoi:wall_inset_m=500"}
reference: mappo_brnn_res_voronoi500
seeds: [1, 2, 3]
eval: {episodes: 1000, seed: 777}
parallel_runs: 2
