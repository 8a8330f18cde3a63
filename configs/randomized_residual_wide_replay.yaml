# configs/randomized_residual_wide.yaml with start replay: a quarter of the training episodes start from a
# kept start the policy failed on (start_replay.prob 0.25: prioritized start sampling, docs/design.md "Training
# loop"), so that the rare failures at the top of the speed range ([1.0, 1.5]) are trained on more often; five
# training seeds, the same evaluation at the fixed scales 1.0-1.6 (docs/results.md "Domain randomization").
#   build/uavpursuit experiment --config configs/randomized_residual_wide_replay.yaml --out out/randomized_residual_wide_replay
# Restartable; 5 training runs of ~1-2 min on one core, two at a time.
title: "uavpursuit: a residual on pn trained with evader-speed randomization over [1.0, 1.5] and start replay, 3v1 fan"
scenarios:
  - name: 3v1_fan_speed_wide
    file: scenarios/randomized/3v1_fan_speed_wide.yaml
    episodes: 3000
    transfer:
      - {name: x1.0, file: scenarios/randomized/3v1_fan_speed_x1.0.yaml}
      - {name: x1.1, file: scenarios/randomized/3v1_fan_speed_x1.1.yaml}
      - {name: x1.2, file: scenarios/randomized/3v1_fan_speed_x1.2.yaml}
      - {name: x1.3, file: scenarios/randomized/3v1_fan_speed_x1.3.yaml}
      - {name: x1.4, file: scenarios/randomized/3v1_fan_speed_x1.4.yaml}
      - {name: x1.5, file: scenarios/randomized/3v1_fan_speed_x1.5.yaml}
      - {name: x1.6, file: scenarios/randomized/3v1_fan_speed_x1.6.yaml}
methods:
  - {name: mappo_brnn_res_pn_sr, algo: mappo_brnn, config: configs/mappo_brnn.yaml,
     overrides: {residual_on: pn, residual_scale: 0.1, ppo: {init_log_std: -1.6, entropy: squashed},
                 validation: {every_episodes: 500, episodes: 200},
                 start_replay: {prob: 0.25}}}
  - {name: intercept, algo: intercept}
  - {name: pn,        algo: pn}
reference: mappo_brnn_res_pn_sr
seeds: [1, 2, 3, 4, 5]
eval: {episodes: 1000, seed: 777}
parallel_runs: 2
