# The hard scenarios (scenarios/hard/, docs/design.md "Hard scenarios"): evaders as fast as the pursuers or
# faster, where no single-pursuer rule reaches 50 % and the cooperative voronoi rule does. Every rule
# baseline and BRNN-RL at a small training budget (2000 / 2000 / 3000 / 3000 episodes, 2 seeds): a first look
# at whether a learned policy beats the rules where cooperation is necessary (issue 16's target: BRNN-RL above
# every rule at p < 0.01). Not run yet; rules alone (no training) with
#   build/uavpursuit experiment --config configs/hard.yaml --out out/hard --report-partial
# and the whole study with
#   build/uavpursuit experiment --config configs/hard.yaml --out out/hard
# (the 180 s time limit makes a training episode up to 1.5x longer than on the paper's scenarios).
title: "uavpursuit: hard scenarios (evader speed ratio 1.0-1.1), rules and BRNN-RL"
scenarios:
  - {name: hard_3v1_fan, file: scenarios/hard/3v1_fan.yaml, episodes: 2000}
  - {name: hard_4v1_fan, file: scenarios/hard/4v1_fan.yaml, episodes: 2000}
  - {name: hard_5v2,     file: scenarios/hard/5v2.yaml,     episodes: 3000}
  - {name: hard_8v3,     file: scenarios/hard/8v3.yaml,     episodes: 3000}
methods:
  - {name: brnn,      algo: brnn,      config: configs/brnn.yaml,
     overrides: {reward: {encircle_shaping: potential}, replay_capacity: 400000,
                 validation: {every_episodes: 500, episodes: 200}}}
  - {name: heuristic, algo: heuristic}
  - {name: intercept, algo: intercept}
  - {name: pn,        algo: pn}
  - {name: pn_true4,  algo: "pn:nav_constant=4,variant=true"}
  - {name: encircle,  algo: encircle}
  - {name: voronoi,   algo: voronoi}
reference: brnn
seeds: [1, 2]
eval: {episodes: 1000, seed: 777}
parallel_runs: 2
