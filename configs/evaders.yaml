# Every pursuer method against every evader model (issue 16, item 3): the paper's 3v1 fan and the hard 3v1 fan
# (evader 10 % faster than the pursuers), each flown by the threat table (the paper's evader), the gap-seeking
# evader and a learned evader (`uavpursuit train-evader`, models/evaders/: trained against intercept on the
# paper fan, against voronoi and against a pool of voronoi, pn and BRNN-RL on the hard fan); every method meets every evader, including the ones it was not
# trained against (the transfer table of each entry), 1000 common episodes each (seed 777). No training.
#   build/uavpursuit experiment --config configs/evaders.yaml --out out/evaders     # ~10 min on 2 cores
title: "uavpursuit: every pursuer method against every evader model (3v1 fan, paper and hard)"
scenarios:
  - name: 3v1_fan
    file: scenarios/3v1_fan.yaml
    episodes: 1          # no learned method here: nothing is trained
    transfer:
      - {file: scenarios/evaders/3v1_fan_gap_seeking.yaml}
      - {file: scenarios/evaders/3v1_fan_learned.yaml}
  - name: hard_3v1_fan
    file: scenarios/hard/3v1_fan.yaml
    episodes: 1
    transfer:
      - {file: scenarios/evaders/hard_3v1_fan_gap_seeking.yaml}
      - {file: scenarios/evaders/hard_3v1_fan_learned.yaml}
      - {file: scenarios/evaders/hard_3v1_fan_learned_pool.yaml}
methods:
  - {name: brnn_3v1_fan,   policy: models/3v1_fan/brnn/policy.pt}
  - {name: maddpg_3v1_fan, policy: models/3v1_fan/maddpg/policy.pt}
  - {name: heuristic, algo: heuristic}
  - {name: intercept, algo: intercept}
  - {name: pn,        algo: pn}
  - {name: encircle,  algo: encircle}
  - {name: voronoi,   algo: voronoi}
reference: brnn_3v1_fan
seeds: [1]
eval: {episodes: 1000, seed: 777}
parallel_runs: 1
