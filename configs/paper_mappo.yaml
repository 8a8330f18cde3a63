# MAPPO (`--algo mappo`: the shared Gaussian MLP actor on each pursuer's observation, a centralized team value;
# docs/design.md "MAPPO") on the paper's three scenarios at paper_ppo.yaml's budgets and selection, with the
# settings `train --algo mappo` uses without --config: the closing rate toward the evader that was the nearest
# (reward.closing: same_target) and the pre-squash std bounded at 1 (ppo.log_std_max: 0), one thread per run.
# Training seed 2 of it is what models/*/mappo/ ship (scripts/ship_models.sh, docs/results.md "Shipped
# policies"), beside the same rules.
#   build/uavpursuit experiment --config configs/paper_mappo.yaml --out out/paper_mappo
# Restartable. One core per run; 4000 / 4000 / 8000 episodes per run, training seeds 1-3.
extends: paper_ppo.yaml
title: "uavpursuit: MAPPO against the guidance-law rules on the paper's scenarios"
methods:
  - {name: mappo_brnn, drop: true}
  - {name: mappo, algo: mappo, config: configs/mappo.yaml,
     overrides: {checkpoint_every_episodes: 500, validation: {every_episodes: 250, episodes: 200},
                 reward: {closing: same_target}, ppo: {log_std_max: 0}}}
reference: mappo
