# Domain randomization (issue 16): BRNN-RL trained on the paper's 3v1 fan (evader speeds as published) and on
# the same start with the evader's speeds scaled per episode by a factor from [1.0, 1.3]
# (scenarios/randomized/3v1_fan_speed.yaml), each policy then evaluated zero-shot at fixed scales 1.0-1.5
# (scenarios/randomized/3v1_fan_speed_x*.yaml: 1.4 and 1.5 are outside the training range), beside the rules.
# The target: the randomized policy at or above intercept's success at every scale, unseen ones included.
#   build/uavpursuit experiment --config configs/randomized.yaml --out out/randomized
# Restartable. 3000 episodes per run at the study's settings (best validated policy), training seeds 1-3.
title: "uavpursuit: domain randomization of the evader's speed, 3v1 fan"
scenarios:
  - name: 3v1_fan
    file: scenarios/3v1_fan.yaml
    episodes: 3000
    transfer: &scales
      - {name: x1.0, file: scenarios/randomized/3v1_fan_speed_x1.0.yaml}
      - {name: x1.1, file: scenarios/randomized/3v1_fan_speed_x1.1.yaml}
      - {name: x1.2, file: scenarios/randomized/3v1_fan_speed_x1.2.yaml}
      - {name: x1.3, file: scenarios/randomized/3v1_fan_speed_x1.3.yaml}
      - {name: x1.4, file: scenarios/randomized/3v1_fan_speed_x1.4.yaml}
      - {name: x1.5, file: scenarios/randomized/3v1_fan_speed_x1.5.yaml}
  - name: 3v1_fan_speed
    file: scenarios/randomized/3v1_fan_speed.yaml
    episodes: 3000
    transfer: *scales
methods:
  - {name: brnn, algo: brnn, config: configs/brnn.yaml,
     overrides: {reward: {encircle_shaping: potential}, replay_capacity: 400000,
                 validation: {every_episodes: 500, episodes: 200},
                 steps_per_update: 8, overlap_updates: true, checkpoint_every_episodes: 500}}
  - {name: intercept, algo: intercept}
  - {name: pn,        algo: pn}
reference: brnn
seeds: [1, 2, 3]
eval: {episodes: 1000, seed: 777}
parallel_runs: 1
