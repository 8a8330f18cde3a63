# Time to a good policy (issue 17): every learner trains with the settings `train` had when this study was
# written (BRNN-RL and MADDPG: the study's, overlapped updates; MAPPO: its config file's defaults) until its
# validation success reaches 95 %
# (validation.until_success, 200 fixed validation episodes every 250 episodes), then is evaluated on 1000
# held-out episodes (seed 777). The report's "Training runs" table gives, per run, the episode, environment
# steps and wall time at which it got there
# (target.json / done.json), and the *_curves_wall.png figures the curves against wall-clock time.
#   build/uavpursuit experiment --config configs/time_to_policy.yaml --out out/time_to_policy
# Wall times are only comparable on an otherwise idle machine (parallel_runs 1 keeps the second core for the
# learner thread). The episode budgets are caps: a run that never reaches the target trains them all.
# `train` without --config has since added `reward.closing: same_target` (every learner) and, for MAPPO,
# `ppo.log_std_max: 0` and `ppo.batch_parts: 2`; on the 3v1 files (one evader) the first is the same reward and
# the second changes no run measured (their std stays below 1), but on 5v2 they matter: docs/performance.md
# "Time to a good policy", 5v2, measured them with `train`. Kept as it is so that the runs of this file and of
# time_to_policy_3v1.yaml / time_to_policy_99.yaml (which extend it) stay reproducible.
title: "uavpursuit: time to a 95 % policy"
scenarios:
  - {name: 3v1_fan,      file: scenarios/3v1_fan.yaml,      episodes: 10000}
  - {name: 3v1_triangle, file: scenarios/3v1_triangle.yaml, episodes: 10000}
  - {name: 5v2,          file: scenarios/5v2.yaml,          episodes: 30000}
methods:
  - {name: brnn, algo: brnn, config: configs/brnn.yaml,
     overrides: {steps_per_update: 8, overlap_updates: true, replay_capacity: 400000,
                 reward: {encircle_shaping: potential}, checkpoint_every_episodes: 1000,
                 validation: {every_episodes: 250, episodes: 200, until_success: 0.95}}}
  - {name: maddpg, algo: maddpg, config: configs/maddpg.yaml,
     overrides: {steps_per_update: 8, overlap_updates: true, replay_capacity: 400000,
                 reward: {encircle_shaping: potential}, checkpoint_every_episodes: 1000,
                 validation: {every_episodes: 250, episodes: 200, until_success: 0.95}}}
  # MAPPO (on-policy: sequential updates), its defaults (configs/mappo*.yaml) with the same stopping rule.
  - {name: mappo, algo: mappo, config: configs/mappo.yaml,
     overrides: {checkpoint_every_episodes: 1000,
                 validation: {every_episodes: 250, episodes: 200, until_success: 0.95}}}
  - {name: mappo_brnn, algo: mappo_brnn, config: configs/mappo_brnn.yaml,
     overrides: {checkpoint_every_episodes: 1000,
                 validation: {every_episodes: 250, episodes: 200, until_success: 0.95}}}
  - {name: intercept, algo: intercept}
reference: brnn
seeds: [1, 2, 3]
eval: {episodes: 1000, seed: 777}
parallel_runs: 1
