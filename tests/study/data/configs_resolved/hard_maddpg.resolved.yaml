# resolved experiment configuration (a rerun into this directory must match it)
eval: {episodes: 1000, seed: 777}
seeds: [1, 2, 3]
budget_scale: 1
scenarios:
  - {name: hard_3v1_fan, episodes: 8000}
  - {name: hard_4v1_fan, episodes: 8000}
methods:
  - name: maddpg_res_voronoi500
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
      checkpoint_every_episodes: 1000
      overlap_updates: false
      residual_on_heuristic: false
      residual_on_intercept: false
      residual_on: "voronoi:wall_inset_m=500"
      residual_scale: 0.1
      twin_critic: false
      validation:
        every_episodes: 500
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
        encircle_shaping: level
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
      checkpoint_every_episodes: 1000
      overlap_updates: false
      residual_on_heuristic: false
      residual_on_intercept: false
      twin_critic: false
      validation:
        every_episodes: 500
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
        encircle_shaping: level
  - name: voronoi500
    algo: voronoi:wall_inset_m=500
# not in Resolved()
title: "uavpursuit: MADDPG on the hard fans, plain and as a correction to voronoi with a 500 m wall margin"
reference: maddpg_res_voronoi500
parallel_runs: 2
scenario_files:
  - scenarios/hard/3v1_fan.yaml
  - scenarios/hard/4v1_fan.yaml
