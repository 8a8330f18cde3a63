# The success-gated recipe (configs/hard_collapse.yaml's mappo_brnn_gated: the BRNN-RL actor trained with
# PPO, an evader-speed ramp 0.6 -> 1 over 6000 episodes that advances only while 70 % of the last 200
# training episodes capture, 8000 episodes, validated on the hard file) on the two multi-evader hard starts,
# hard 5v2 (equal speed; voronoi 94.7 %) and hard 8v3 (evaders 5 % faster; voronoi 59.9 %), beside every
# rule (docs/results.md "Hard scenarios"): does the learner that matched voronoi on the hard 3v1 fan beat
# the rules where several evaders must be shared out? On hard 5v2, seed 1, no: 0.9 % (the gate never lets the
# evaders speed up; docs/results.md "A learned correction to voronoi, and the gated recipe on hard 5v2").
#   build/uavpursuit experiment --config configs/hard_gated.yaml --out out/hard_gated
# Restartable; 6 training runs, two at a time (5v2 ~12 min per run on one core; 8v3, 720-decision episodes of
# 11 UAVs, several hours — not run yet).
title: "uavpursuit: the success-gated mappo_brnn on the hard 5v2 and 8v3 starts, against every rule"
scenarios:
  - {name: hard_5v2, file: scenarios/hard/5v2.yaml, episodes: 8000}
  - {name: hard_8v3, file: scenarios/hard/8v3.yaml, episodes: 8000}
methods:
  - {name: mappo_brnn_gated, algo: mappo_brnn, config: configs/mappo_brnn.yaml,
     overrides: {checkpoint_every_episodes: 1000, validation: {every_episodes: 500, episodes: 200},
                 curriculum: {enabled: true, start_fraction: 1.0, evader_speed_start: 0.6, episodes: 6000,
                              success_gate: 0.7, gate_window: 200}}}
  - {name: heuristic, algo: heuristic}
  - {name: intercept, algo: intercept}
  - {name: pn,        algo: pn}
  - {name: encircle,  algo: encircle}
  - {name: voronoi,   algo: voronoi}
reference: mappo_brnn_gated
seeds: [1, 2, 3]
eval: {episodes: 1000, seed: 777}
parallel_runs: 2
