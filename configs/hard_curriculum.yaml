# Learning where cooperation is necessary, easy to hard: `mappo_brnn` (MAPPO training the BRNN-RL
# communication actor) on the hard 3v1 fan (evader 10 % faster than the pursuers) with a curriculum over the
# evader's speed (`curriculum.evader_speed_start: 0.6`: evader speeds x0.6 at the start, growing linearly to
# the hard file's over 6000 episodes; docs/design.md "Learners"), validated on the hard file itself, with
# and without communication (`comm_layer: none`), beside the rules. Without the curriculum mappo_brnn stayed
# at <= 6.5 % validation success over 4000 episodes (docs/results.md).
#   build/uavpursuit experiment --config configs/hard_curriculum.yaml --out out/hard_curriculum
# Restartable. 8000 episodes per run, training seeds 1-3.
title: "uavpursuit: mappo_brnn with and without communication, hard 3v1 fan, evader-speed curriculum"
scenarios:
  - {name: hard_3v1_fan, file: scenarios/hard/3v1_fan.yaml, episodes: 8000}
methods:
  - {name: mappo_brnn, algo: mappo_brnn, config: configs/mappo_brnn.yaml,
     overrides: {checkpoint_every_episodes: 1000, validation: {every_episodes: 500, episodes: 200},
                 curriculum: {enabled: true, start_fraction: 1.0, evader_speed_start: 0.6, episodes: 6000}}}
  - {name: mappo_brnn_no_comm, algo: mappo_brnn, config: configs/mappo_brnn.yaml,
     overrides: {checkpoint_every_episodes: 1000, validation: {every_episodes: 500, episodes: 200},
                 curriculum: {enabled: true, start_fraction: 1.0, evader_speed_start: 0.6, episodes: 6000},
                 comm_layer: none}}
  - {name: voronoi,   algo: voronoi}
  - {name: pn,        algo: pn}
  - {name: intercept, algo: intercept}
reference: mappo_brnn
seeds: [1, 2, 3]
eval: {episodes: 1000, seed: 777}
parallel_runs: 1
