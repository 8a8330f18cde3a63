# Learning where cooperation is necessary, with easy episodes mixed in: MAPPO training the BRNN-RL
# communication actor (`mappo_brnn`, on-policy: fast on these long episodes) on the hard 3v1 fan with the
# evader's speeds scaled per episode from [0.6, 1.0] (speed ratio 0.66-1.1,
# scenarios/randomized/hard_3v1_fan_speed_ramp.yaml), with and without communication (`comm_layer: none`:
# each pursuer's layer sees only itself), then evaluated on the hard file itself (ratio 1.1, `transfer:`)
# beside the rules. Trained on the hard file alone, mappo_brnn stayed at <= 6.5 % validation success over 4000
# episodes (docs/results.md), so the ramp is the curriculum.
#   build/uavpursuit experiment --config configs/hard_ramp.yaml --out out/hard_ramp
# Restartable. 8000 episodes per run, training seeds 1-3.
title: "uavpursuit: mappo_brnn with and without communication, hard 3v1 fan with an evader-speed ramp"
scenarios:
  - name: hard_3v1_fan_speed_ramp
    file: scenarios/randomized/hard_3v1_fan_speed_ramp.yaml
    episodes: 8000
    transfer:
      - {name: hard_3v1_fan, file: scenarios/hard/3v1_fan.yaml}
methods:
  - {name: mappo_brnn, algo: mappo_brnn, config: configs/mappo_brnn.yaml,
     overrides: {checkpoint_every_episodes: 1000, validation: {every_episodes: 500, episodes: 200}}}
  - {name: mappo_brnn_no_comm, algo: mappo_brnn, config: configs/mappo_brnn.yaml,
     overrides: {checkpoint_every_episodes: 1000, validation: {every_episodes: 500, episodes: 200},
                 comm_layer: none}}
  - {name: voronoi,   algo: voronoi}
  - {name: pn,        algo: pn}
  - {name: intercept, algo: intercept}
reference: mappo_brnn
seeds: [1, 2, 3]
eval: {episodes: 1000, seed: 777}
parallel_runs: 1
