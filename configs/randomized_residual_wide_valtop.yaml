# configs/randomized_residual_wide.yaml with the policy kept by a validation at the range's top: the same
# training runs (validation changes no training, only which snapshot is kept), but the snapshots are validated
# on 500 episodes of the evader at x1.5 (validation.scenario; seed 4242, not the evaluation's 777) instead of
# 200 of the range's mix, which captures 96-100 % of its episodes throughout and cannot see the edge where
# the seeds' policies differ (docs/results.md "Domain randomization"). Five seeds.
#   build/uavpursuit experiment --config configs/randomized_residual_wide_valtop.yaml --out out/randomized_residual_wide_valtop
# Restartable; 5 training runs of ~1-2 min on one core, two at a time.
title: "uavpursuit: a residual on pn trained with evader-speed randomization over [1.0, 1.5], validated at x1.5, 3v1 fan"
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
  - {name: mappo_brnn_res_pn_valtop, algo: mappo_brnn, config: configs/mappo_brnn.yaml,
     overrides: {residual_on: pn, residual_scale: 0.1, ppo: {init_log_std: -1.6, entropy: squashed},
                 validation: {every_episodes: 500, episodes: 500,
                             scenario: scenarios/randomized/3v1_fan_speed_x1.5.yaml}}}
  - {name: intercept, algo: intercept}
  - {name: pn,        algo: pn}
reference: mappo_brnn_res_pn_valtop
seeds: [1, 2, 3, 4, 5]
eval: {episodes: 1000, seed: 777}
parallel_runs: 2
