# Robustness of every method to the pursuers' communication channel (docs/design.md "Communication"):
# the three paper scenarios, the four rules and the shipped BRNN-RL / MADDPG policies, 1000 common evaluation
# episodes per cell, each channel axis swept alone from the perfect channel.
#   build/uavpursuit robustness --config configs/robustness.yaml --out out/robustness
scenarios:
  - {name: 3v1_fan,      file: scenarios/3v1_fan.yaml}
  - {name: 3v1_triangle, file: scenarios/3v1_triangle.yaml}
  - {name: 5v2,          file: scenarios/5v2.yaml}
methods:
  - {name: heuristic, policy: heuristic}
  - {name: intercept, policy: intercept}
  - {name: pn,        policy: pn}
  - {name: encircle,  policy: encircle}
  - {name: brnn,      policy: "models/{scenario}/brnn/policy.pt"}
  - {name: maddpg,    policy: "models/{scenario}/maddpg/policy.pt"}
eval: {episodes: 1000, seed: 777}
grid:
  loss: [0, 0.1, 0.2, 0.3, 0.5]
  burst:
    - {p_good_bad: 0.05, p_bad_good: 0.25, loss_good: 0, loss_bad: 0.9}
    - {p_good_bad: 0.1, p_bad_good: 0.1, loss_good: 0.05, loss_bad: 1.0}
  latency_s: [0, 0.25, 0.5, 1]
  range_m: [.inf, 2000, 1000, 500]
