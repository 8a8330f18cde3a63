# resolved experiment configuration (a rerun into this directory must match it)
eval: {episodes: 1000, seed: 777}
seeds: [1, 2, 3, 4, 5]
budget_scale: 1
scenarios:
  - {name: 5v2, episodes: 50000}
methods:
  - name: brnn
    algo: brnn
    config:
      # Resolved training configuration (every value; `uavpursuit train --config` reads it back).
      algo: brnn
      hidden: 64
      gru_hidden: 32
      lr_actor: 0.0003
      lr_critic: 0.001
      gamma: 0.99
      tau: 0.01
      batch_size: 256
      replay_capacity: 400000
      num_envs: 16
      updates_per_step: 1
      steps_per_update: 8
      learning_starts: 2000
      noise_start: 0.3
      noise_end: 0.05
      noise_decay_episodes: 1500
      critic_warmup_episodes: 50
      actor_delay: 2
      lr_decay: 0.3
      lr_decay_episodes: 3000
      curriculum:
        enabled: false
        start_fraction: 0.5
        episodes: 1000
      grad_clip: 1
      huber: true
      reward_scale: 0.1
      action_l2: 0.001
      checkpoint_every_episodes: 2500
      overlap_updates: false
      residual_on_heuristic: false
      residual_on_intercept: false
      twin_critic: false
      validation:
        every_episodes: 2500
        episodes: 200
        seed: 4242
      reward:
        approach: 1
        encircle: 0.5
        approach_close: 1
        encircle_range_m: 800
        capture_team: 10
        capture_own: 5
        success: 10
        collision: 10
        crash: 10
        time: 0.01
        proximity: 0
        proximity_range_m: 100
        vertical: 0
        encircle_shaping: potential
        closing: same_target
  - name: maddpg
    algo: maddpg
    config:
      # Resolved training configuration (every value; `uavpursuit train --config` reads it back).
      algo: maddpg
      hidden: 64
      gru_hidden: 32
      lr_actor: 0.0003
      lr_critic: 0.001
      gamma: 0.99
      tau: 0.01
      batch_size: 256
      replay_capacity: 400000
      num_envs: 16
      updates_per_step: 1
      steps_per_update: 8
      learning_starts: 2000
      noise_start: 0.3
      noise_end: 0.05
      noise_decay_episodes: 1500
      critic_warmup_episodes: 0
      actor_delay: 1
      lr_decay: 1
      lr_decay_episodes: 3000
      curriculum:
        enabled: false
        start_fraction: 0.5
        episodes: 1000
      grad_clip: 1
      huber: true
      reward_scale: 0.1
      action_l2: 0.001
      checkpoint_every_episodes: 2500
      overlap_updates: false
      residual_on_heuristic: false
      residual_on_intercept: false
      twin_critic: false
      validation:
        every_episodes: 2500
        episodes: 200
        seed: 4242
      reward:
        approach: 1
        encircle: 0.5
        approach_close: 1
        encircle_range_m: 800
        capture_team: 10
        capture_own: 5
        success: 10
        collision: 10
        crash: 10
        time: 0.01
        proximity: 0
        proximity_range_m: 100
        vertical: 0
        encircle_shaping: potential
        closing: same_target
  - name: heuristic
    algo: heuristic
# not in Resolved()
title: "uavpursuit: the paper's 5v2 with reward.closing: same_target"
reference: brnn
parallel_runs: 2
scenario_files:
  - scenarios/5v2.yaml
