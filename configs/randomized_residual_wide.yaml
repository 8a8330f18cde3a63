# configs/randomized_residual.yaml with the whole evaluation range in training: mappo_brnn flying
# clamp(pn + 0.1 x actor), the entropy bonus on the squashed action, trained on the 3v1 fan with the evader's
# speeds scaled per episode from [1.0, 1.5] (scenarios/randomized/3v1_fan_speed_wide.yaml; the [1.0, 1.3]
# residual fell to 68.7-93.4 % at the unseen x1.5 where pn keeps 98.5 %) and evaluated at the fixed scales
# 1.0-1.5 (inside the range) and 1.6 (outside it: the evader at 104 m/s against the pursuers' 100), beside
# intercept and pn (docs/results.md "Domain randomization").
#   build/uavpursuit experiment --config configs/randomized_residual_wide.yaml --out out/randomized_residual_wide
# Restartable; 3 training runs of ~2-4 min on one core, two at a time.
title: "uavpursuit: a residual on pn trained with evader-speed randomization over [1.0, 1.5], 3v1 fan"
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
  - {name: mappo_brnn_res_pn, algo: mappo_brnn, config: configs/mappo_brnn.yaml,
     overrides: {residual_on: pn, residual_scale: 0.1, ppo: {init_log_std: -1.6, entropy: squashed},
                 validation: {every_episodes: 500, episodes: 200}}}
  - {name: intercept, algo: intercept}
  - {name: pn,        algo: pn}
reference: mappo_brnn_res_pn
seeds: [1, 2, 3]
eval: {episodes: 1000, seed: 777}
parallel_runs: 2
