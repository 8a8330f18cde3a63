# configs/hard_curriculum.yaml on the hard 4v1 fan (four pursuers against an evader 10 % faster; voronoi
# 66.2 %, PN 42.6 %): does communication make the learner there too? Training seeds 1-2, two runs at a time.
#   build/uavpursuit experiment --config configs/hard_curriculum_4v1.yaml --out out/hard_curriculum_4v1
# Restartable.
extends: hard_curriculum.yaml
title: "uavpursuit: mappo_brnn with and without communication, hard 4v1 fan, evader-speed curriculum"
scenarios:
  - {name: hard_4v1_fan, file: scenarios/hard/4v1_fan.yaml, episodes: 8000}
seeds: [1, 2]
parallel_runs: 2
