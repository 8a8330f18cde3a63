# resolved experiment configuration (a rerun into this directory must match it)
eval: {episodes: 1000, seed: 777}
seeds: [1, 2, 3]
budget_scale: 1
scenarios:
  - {name: 3v1_fan, episodes: 4000}
  - {name: 3v1_triangle, episodes: 4000}
  - {name: 5v2, episodes: 4000}
methods:
  - name: mappo_brnn_res_pn
    algo: mappo_brnn
    config:
      # Resolved training configuration (every value; `uavpursuit train --config` reads it back).
      algo: mappo_brnn
      hidden: 64
      gru_hidden: 32
      lr_actor: 0.0005
      lr_critic: 0.0005
      gamma: 0.99
      tau: 0.01
      batch_size: 256
      replay_capacity: 100000
      num_envs: 16
      updates_per_step: 1
      steps_per_update: 2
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
      grad_clip: 10
      huber: true
      reward_scale: 0.1
      action_l2: 0.001
      checkpoint_every_episodes: 500
      overlap_updates: false
      residual_on_heuristic: false
      residual_on_intercept: false
      residual_on: "pn"
      residual_scale: 0.1
      twin_critic: false
      validation:
        every_episodes: 250
        episodes: 200
        seed: 4242
      ppo:
        rollout_steps: 128
        epochs: 5
        minibatches: 4
        clip: 0.2
        gae_lambda: 0.95
        entropy_coef: 0.01
        value_coef: 1
        clip_value: true
        huber_delta: 10
        value_norm: true
        init_log_std: -1.6
        entropy: squashed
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
        encircle_shaping: level
  - name: mappo_brnn_res_encircle
    algo: mappo_brnn
    config:
      # Resolved training configuration (every value; `uavpursuit train --config` reads it back).
      algo: mappo_brnn
      hidden: 64
      gru_hidden: 32
      lr_actor: 0.0005
      lr_critic: 0.0005
      gamma: 0.99
      tau: 0.01
      batch_size: 256
      replay_capacity: 100000
      num_envs: 16
      updates_per_step: 1
      steps_per_update: 2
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
      grad_clip: 10
      huber: true
      reward_scale: 0.1
      action_l2: 0.001
      checkpoint_every_episodes: 500
      overlap_updates: false
      residual_on_heuristic: false
      residual_on_intercept: false
      residual_on: "encircle"
      residual_scale: 0.1
      twin_critic: false
      validation:
        every_episodes: 250
        episodes: 200
        seed: 4242
      ppo:
        rollout_steps: 128
        epochs: 5
        minibatches: 4
        clip: 0.2
        gae_lambda: 0.95
        entropy_coef: 0.01
        value_coef: 1
        clip_value: true
        huber_delta: 10
        value_norm: true
        init_log_std: -1.6
        entropy: squashed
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
        encircle_shaping: level
  - name: mappo_brnn_res_voronoi
    algo: mappo_brnn
    config:
      # Resolved training configuration (every value; `uavpursuit train --config` reads it back).
      algo: mappo_brnn
      hidden: 64
      gru_hidden: 32
      lr_actor: 0.0005
      lr_critic: 0.0005
      gamma: 0.99
      tau: 0.01
      batch_size: 256
      replay_capacity: 100000
      num_envs: 16
      updates_per_step: 1
      steps_per_update: 2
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
      grad_clip: 10
      huber: true
      reward_scale: 0.1
      action_l2: 0.001
      checkpoint_every_episodes: 500
      overlap_updates: false
      residual_on_heuristic: false
      residual_on_intercept: false
      residual_on: "voronoi"
      residual_scale: 0.1
      twin_critic: false
      validation:
        every_episodes: 250
        episodes: 200
        seed: 4242
      ppo:
        rollout_steps: 128
        epochs: 5
        minibatches: 4
        clip: 0.2
        gae_lambda: 0.95
        entropy_coef: 0.01
        value_coef: 1
        clip_value: true
        huber_delta: 10
        value_norm: true
        init_log_std: -1.6
        entropy: squashed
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
        encircle_shaping: level
  - name: pn
    algo: pn
  - name: intercept
    algo: intercept
  - name: encircle
    algo: encircle
  - name: voronoi
    algo: voronoi
# not in Resolved()
title: "uavpursuit: a learned residual on the best rule (mappo_brnn) on the paper's scenarios"
reference: mappo_brnn_res_pn
parallel_runs: 2
scenario_files:
  - scenarios/3v1_fan.yaml
  - scenarios/3v1_triangle.yaml
  - scenarios/5v2.yaml
