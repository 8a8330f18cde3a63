# A learned correction to the best rule on the paper's scenarios, for issue 16's "BRNN-RL's capture time at or
# below the best rule's at equal or higher success": mappo_brnn (the BRNN-RL actor trained with PPO) flying
# clamp(rule + 0.1 x actor) on pn (the fastest rule on the fan), on encircle (the fastest on 5v2) and on voronoi
# (the fastest on the triangle),
# with the entropy bonus on the squashed action and sigma starting at 0.2, as configs/hard_residual.yaml's
# better method; validated selection (200 fixed episodes every 250: more captures, or as many in a shorter mean
# time) keeps the fastest policy at full success; 1000 held-out episodes (seed 777) beside every rule
# (docs/results.md "A learned correction to the best rule on the paper's scenarios").
#   build/uavpursuit experiment --config configs/paper_residual.yaml --out out/paper_residual
# Restartable; 3 training runs per scenario and learner (27), two at a time.
title: "uavpursuit: a learned residual on the best rule (mappo_brnn) on the paper's scenarios"
scenarios:
  - {name: 3v1_fan,      file: scenarios/3v1_fan.yaml,      episodes: 4000}
  - {name: 3v1_triangle, file: scenarios/3v1_triangle.yaml, episodes: 4000}
  - {name: 5v2,          file: scenarios/5v2.yaml,          episodes: 4000}
methods:
  - {name: mappo_brnn_res_pn, algo: mappo_brnn, config: configs/mappo_brnn.yaml,
     overrides: {residual_on: pn, residual_scale: 0.1, ppo: {init_log_std: -1.6, entropy: squashed},
                 checkpoint_every_episodes: 500, validation: {every_episodes: 250, episodes: 200}}}
  - {name: mappo_brnn_res_encircle, algo: mappo_brnn, config: configs/mappo_brnn.yaml,
     overrides: {residual_on: encircle, residual_scale: 0.1, ppo: {init_log_std: -1.6, entropy: squashed},
                 checkpoint_every_episodes: 500, validation: {every_episodes: 250, episodes: 200}}}
  - {name: mappo_brnn_res_voronoi, algo: mappo_brnn, config: configs/mappo_brnn.yaml,
     overrides: {residual_on: voronoi, residual_scale: 0.1, ppo: {init_log_std: -1.6, entropy: squashed},
                 checkpoint_every_episodes: 500, validation: {every_episodes: 250, episodes: 200}}}
  - {name: pn,        algo: pn}
  - {name: intercept, algo: intercept}
  - {name: encircle,  algo: encircle}
  - {name: voronoi,   algo: voronoi}
reference: mappo_brnn_res_pn
seeds: [1, 2, 3]
eval: {episodes: 1000, seed: 777}
parallel_runs: 2
