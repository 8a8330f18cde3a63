# BRNN-RL (BiCNet-style) training config. Every key is optional (defaults in src/uavpursuit/rl/train_config.h);
# unknown keys are rejected. `uavpursuit train --algo brnn --config configs/brnn.yaml ...`
algo: brnn
hidden: 64              # MLP width
gru_hidden: 32          # BiGRU hidden size per direction (communication over the pursuer axis)
lr_actor: 0.0003
lr_critic: 0.001
gamma: 0.99
tau: 0.01               # target soft-update rate
batch_size: 256
replay_capacity: 100000 # transitions (one per env per decision)
num_envs: 16
updates_per_step: 1     # gradient updates each time an update is due ...
steps_per_update: 2     # ... every this many VecEnv steps (= num_envs transitions each)
learning_starts: 2000   # transitions before the first update
noise_start: 0.3        # Gaussian exploration std (actions in [-1, 1]), decays linearly ...
noise_end: 0.05
noise_decay_episodes: 1500   # ... over this many episodes
# Phased optimisation
critic_warmup_episodes: 50  # (a) critic-only updates before this many episodes
actor_delay: 2               # (b) one actor (and target) update per actor_delay critic updates
lr_decay: 0.3                # (c) learning rates decay linearly to this fraction ...
lr_decay_episodes: 3000      #     ... over this many episodes
curriculum:                  # (d) initial pursuer distance scaled from start_fraction to 1 over `episodes`
  enabled: false
  start_fraction: 0.5
  episodes: 1000
grad_clip: 1.0
huber: true
reward_scale: 0.1       # rewards x this for learning (metrics.csv keeps the env's reward)
action_l2: 0.001
checkpoint_every_episodes: 500
# start_replay: {prob: 0.25, capacity: 256}   # restart that share of episodes from kept failed starts (off; docs/design.md "Training loop")
reward: {}              # env::RewardConfig overrides (approach, encircle, capture_team, success, collision, ...)
