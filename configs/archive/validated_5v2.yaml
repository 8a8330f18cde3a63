# configs/archive/paper_1seed.yaml's 5v2 BRNN-RL run with validated policy selection: every 2500 episodes the
# actor, without exploration noise, flies 200 fixed validation episodes (seed 4242, independent of the
# evaluation seed 777); policy.pt is the one that captured most often (ties: shorter mean capture time).
#   build/uavpursuit experiment --config configs/archive/validated_5v2.yaml --out out/validated_5v2
extends: paper_1seed.yaml
title: "uavpursuit: 5v2 at the paper's budget, validated policy selection, one training seed"
scenarios:
  - {name: 5v2, file: scenarios/5v2.yaml, episodes: 50000}
methods:  # merged by name over the base's (brnn keeps steps_per_update 8, checkpoint_every_episodes 2500)
  - {name: brnn,   overrides: {validation: {every_episodes: 2500, episodes: 200}}}
  - {name: maddpg, drop: true}
parallel_runs: 1
