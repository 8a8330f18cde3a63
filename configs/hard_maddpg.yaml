# MADDPG on the hard fans, the comparison issue 16 asks for beside the rules: plain, and flying the same
# correction to the margin rule as the BRNN-RL actor of configs/hard_residual_tuned.yaml (clamp(voronoi with a
# 500 m wall margin + 0.1 x actor); 8000 episodes, validated every 500 on 200 episodes) at the replay settings
# of the paper study (one update per 8 VecEnv steps, a 4e5-transition replay). docs/results.md "A stronger
# reference: voronoi with a wall margin".
#   build/uavpursuit experiment --config configs/hard_maddpg.yaml --out out/hard_maddpg
# Restartable; 12 training runs of ~3-4 min on one core, two at a time.
title: "uavpursuit: MADDPG on the hard fans, plain and as a correction to voronoi with a 500 m wall margin"
scenarios:
  - {name: hard_3v1_fan, file: scenarios/hard/3v1_fan.yaml, episodes: 8000}
  - {name: hard_4v1_fan, file: scenarios/hard/4v1_fan.yaml, episodes: 8000}
methods:
  - {name: maddpg_res_voronoi500, algo: maddpg, config: configs/maddpg.yaml,
     overrides: {residual_on: "voronoi:wall_inset_m=500", residual_scale: 0.1, steps_per_update: 8,
                 replay_capacity: 400000, checkpoint_every_episodes: 1000,
                 validation: {every_episodes: 500, episodes: 200}}}
  - {name: maddpg, algo: maddpg, config: configs/maddpg.yaml,
     overrides: {steps_per_update: 8, replay_capacity: 400000, checkpoint_every_episodes: 1000,
                 validation: {every_episodes: 500, episodes: 200}}}
  - {name: voronoi500, algo: "voronoi:wall_inset_m=500"}
reference: maddpg_res_voronoi500
seeds: [1, 2, 3]
eval: {episodes: 1000, seed: 777}
parallel_runs: 2
