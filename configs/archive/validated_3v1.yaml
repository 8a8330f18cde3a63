# configs/archive/paper_1seed.yaml's 3v1 runs with validated policy selection for both learners: every 1500
# episodes the actor, without exploration noise, flies 200 fixed validation episodes (seed 4242, independent of
# the evaluation seed 777); policy.pt is the one that captured most often (ties: shorter mean capture time).
#   build/uavpursuit experiment --config configs/archive/validated_3v1.yaml --out out/validated_3v1
extends: paper_1seed.yaml
title: "uavpursuit: 3v1 at the paper's budget, validated policy selection, one training seed"
scenarios:
  - {name: 3v1_fan,      file: scenarios/3v1_fan.yaml,      episodes: 30000}
  - {name: 3v1_triangle, file: scenarios/3v1_triangle.yaml, episodes: 30000}
methods:  # merged by name over the base's (their steps_per_update 8, checkpoint_every_episodes 2500 stay)
  - {name: brnn,   overrides: {validation: {every_episodes: 1500, episodes: 200}}}
  - {name: maddpg, overrides: {validation: {every_episodes: 1500, episodes: 200}}}
parallel_runs: 1
