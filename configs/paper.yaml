# The paper's study (Sec. 4, Tables 2-4, Figs. 7-12): BRNN-RL vs MADDPG vs the rule-based heuristic on the
# three scenarios, several independent training seeds, common evaluation initial conditions.
#   build/uavpursuit experiment --config configs/paper.yaml --out out/paper
# An ablation is another method entry, e.g.
#   - {name: brnn_no_phases, algo: brnn, config: configs/brnn.yaml,
#      overrides: {critic_warmup_episodes: 0, actor_delay: 1, lr_decay: 1.0}}
title: "uavpursuit: reproduction of the paper's Tables 2-4"
scenarios:
  - {name: 3v1_fan,      file: scenarios/3v1_fan.yaml,      episodes: 30000}
  - {name: 3v1_triangle, file: scenarios/3v1_triangle.yaml, episodes: 30000}
  - {name: 5v2,          file: scenarios/5v2.yaml,          episodes: 50000}
# Update-to-data ratio for these budgets: one update per 8 VecEnv steps (as configs/archive/paper_1seed.yaml; see
# docs/performance.md). Both learners use the potential-based encirclement reward and a 400,000-transition
# replay (docs/results.md "Potential-based encirclement shaping and a larger replay": the level reward
# paid for loitering and a 10^5 replay let 5v2 training collapse; on 3v1 the larger replay cost 0.8-1.1 s
# of capture time at one seed, kept so every scenario uses one config per method) and keep their best
# validated policy (every 2500 episodes, 200 fixed validation episodes, seed 4242).
# About 6-10 h on a 2-core machine (30 runs, two at a time; measured: 3v1 runs 6-22 min each; 5v2 BRNN-RL
# 40-60 min; 5v2 MADDPG 1.5-2 h before its actor step became 2x cheaper, abaeb16);
# restartable, so it can run in pieces (`--parallel-runs 1` to leave a core free). The 5v2 BRNN-RL runs of
# seeds 1 and 2 are those of configs/archive/potential_replay_5v2_2seeds.yaml and the MADDPG ones those of
# configs/archive/potential_replay_5v2_all.yaml (same per-run configs: copy their runs/ in to skip them).
methods:
  - {name: brnn,      algo: brnn,   config: configs/brnn.yaml,
     overrides: {steps_per_update: 8, checkpoint_every_episodes: 2500,
                 validation: {every_episodes: 2500, episodes: 200},
                 reward: {encircle_shaping: potential}, replay_capacity: 400000}}
  - {name: maddpg,    algo: maddpg, config: configs/maddpg.yaml,
     overrides: {steps_per_update: 8, checkpoint_every_episodes: 2500,
                 validation: {every_episodes: 2500, episodes: 200},
                 reward: {encircle_shaping: potential}, replay_capacity: 400000}}
  - {name: heuristic, algo: heuristic}
reference: brnn
seeds: [1, 2, 3, 4, 5]
eval: {episodes: 1000, seed: 777}
parallel_runs: 2
