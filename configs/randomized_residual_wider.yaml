# configs/randomized_residual_wide.yaml trained past the evaluation range's top: mappo_brnn flying
# clamp(pn + 0.1 x actor), the entropy bonus on the squashed action, trained on the 3v1 fan with the evader's
# speeds scaled per episode from [1.0, 1.6] (scenarios/randomized/3v1_fan_speed_wider.yaml: the [1.0, 1.5]
# residual held 94.5-99.8 % at its range's edge, x1.5, one seed below intercept's 96.2 %), for 6000 episodes,
# evaluated at the fixed scales 1.0-1.5 (the issue's range), 1.6 and 1.7 (the evader at 104 and 110.5 m/s
# against the pursuers' 100; 1.7 outside the training range), beside intercept and pn (docs/results.md
# "Domain randomization").
#   build/uavpursuit experiment --config configs/randomized_residual_wider.yaml --out out/randomized_residual_wider
# Restartable; 3 training runs of ~5-8 min on one core, two at a time.
title: "uavpursuit: a residual on pn trained with evader-speed randomization over [1.0, 1.6], 3v1 fan"
scenarios:
  - name: 3v1_fan_speed_wider
    file: scenarios/randomized/3v1_fan_speed_wider.yaml
    episodes: 6000
    transfer:
      - {name: x1.0, file: scenarios/randomized/3v1_fan_speed_x1.0.yaml}
      - {name: x1.1, file: scenarios/randomized/3v1_fan_speed_x1.1.yaml}
      - {name: x1.2, file: scenarios/randomized/3v1_fan_speed_x1.2.yaml}
      - {name: x1.3, file: scenarios/randomized/3v1_fan_speed_x1.3.yaml}
      - {name: x1.4, file: scenarios/randomized/3v1_fan_speed_x1.4.yaml}
      - {name: x1.5, file: scenarios/randomized/3v1_fan_speed_x1.5.yaml}
      - {name: x1.6, file: scenarios/randomized/3v1_fan_speed_x1.6.yaml}
      - {name: x1.7, file: scenarios/randomized/3v1_fan_speed_x1.7.yaml}
methods:
  - {name: mappo_brnn_res_pn, algo: mappo_brnn, config: configs/mappo_brnn.yaml,
     overrides: {residual_on: pn, residual_scale: 0.1, ppo: {init_log_std: -1.6, entropy: squashed},
                 validation: {every_episodes: 500, episodes: 200}}}
  - {name: intercept, algo: intercept}
  - {name: pn,        algo: pn}
reference: mappo_brnn_res_pn
seeds: [1, 2, 3]
eval: {episodes: 1000, seed: 777}
parallel_runs: 2
