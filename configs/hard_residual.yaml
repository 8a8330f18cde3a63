# A learned correction to the cooperative rule: mappo_brnn (the BRNN-RL actor trained with PPO) flying
# clamp(voronoi + 0.1 x actor) (`residual_on: voronoi`, `residual_scale: 0.1`; docs/design.md "Residual actions
# on any rule"), its Gaussian starting at sigma 0.2 (`ppo.init_log_std: -1.6`), at the hard speed from the
# start (no curriculum: the rule already captures there), 8000 episodes validated on the hard file, beside
# every rule (docs/results.md "A learned correction to voronoi"), with the entropy bonus of the pre-squash
# Gaussian (as first run) and of the squashed action (the better one). At scale 0.3 or with sigma 0.61 the
# exploration flew voronoi badly enough (training success 19 %) that the kept policy fell below the rule.
#   build/uavpursuit experiment --config configs/hard_residual.yaml --out out/hard_residual
# Restartable; 3 training runs per scenario and learner, two at a time (hard 3v1 fan ~8 min per run on one core).
title: "uavpursuit: a learned residual on voronoi (mappo_brnn) on the hard starts, against every rule"
scenarios:
  - {name: hard_3v1_fan, file: scenarios/hard/3v1_fan.yaml, episodes: 8000}
  - {name: hard_4v1_fan, file: scenarios/hard/4v1_fan.yaml, episodes: 8000}
methods:
  - {name: mappo_brnn_res_voronoi, algo: mappo_brnn, config: configs/mappo_brnn.yaml,
     overrides: {residual_on: voronoi, residual_scale: 0.1, ppo: {init_log_std: -1.6},
                 checkpoint_every_episodes: 1000, validation: {every_episodes: 500, episodes: 200}}}
  # The same with the entropy bonus on the squashed action (ppo.entropy: squashed): the pre-squash Gaussian's
  # drove sigma from 0.2 to 4-10 (hard 3v1 fan) and 360 (hard 5v2) and training success down with it.
  - {name: mappo_brnn_res_voronoi_squashed, algo: mappo_brnn, config: configs/mappo_brnn.yaml,
     overrides: {residual_on: voronoi, residual_scale: 0.1, ppo: {init_log_std: -1.6, entropy: squashed},
                 checkpoint_every_episodes: 1000, validation: {every_episodes: 500, episodes: 200}}}
  - {name: heuristic, algo: heuristic}
  - {name: intercept, algo: intercept}
  - {name: pn,        algo: pn}
  - {name: encircle,  algo: encircle}
  - {name: voronoi,   algo: voronoi}
reference: mappo_brnn_res_voronoi
seeds: [1, 2, 3]
eval: {episodes: 1000, seed: 777}
parallel_runs: 2
