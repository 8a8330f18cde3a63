# Domain randomization with a learned residual (issue 16's "trained with randomization, at or above
# intercept's success on the paper start with evader speeds x1.0-1.5, evaluated on scales it was not trained
# on"): mappo_brnn flying clamp(pn + 0.1 x actor) (`residual_on: pn`; docs/design.md "Residual actions on any
# rule"), its entropy bonus on the squashed action, trained on the 3v1 fan with the evader's speeds scaled per
# episode from [1.0, 1.3] (scenarios/randomized/3v1_fan_speed.yaml) and evaluated at fixed scales 1.0-1.5
# (1.4 and 1.5 never seen in training), beside intercept and pn (docs/results.md "Domain randomization").
#   build/uavpursuit experiment --config configs/randomized_residual.yaml --out out/randomized_residual
# Restartable; 3 training runs of ~2-3 min on one core, two at a time.
title: "uavpursuit: a residual on pn trained with evader-speed randomization, 3v1 fan"
scenarios:
  - name: 3v1_fan_speed
    file: scenarios/randomized/3v1_fan_speed.yaml
    episodes: 3000
    transfer:
      - {name: x1.0, file: scenarios/randomized/3v1_fan_speed_x1.0.yaml}
      - {name: x1.1, file: scenarios/randomized/3v1_fan_speed_x1.1.yaml}
      - {name: x1.2, file: scenarios/randomized/3v1_fan_speed_x1.2.yaml}
      - {name: x1.3, file: scenarios/randomized/3v1_fan_speed_x1.3.yaml}
      - {name: x1.4, file: scenarios/randomized/3v1_fan_speed_x1.4.yaml}
      - {name: x1.5, file: scenarios/randomized/3v1_fan_speed_x1.5.yaml}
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
