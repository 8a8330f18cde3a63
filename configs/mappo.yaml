# MAPPO (Yu et al. 2022) training config, the on-policy baseline: one Gaussian MLP actor shared by the pursuers
# on each pursuer's own full observation (teammate blocks included), actions tanh-squashed into the box, and a
# centralized value function on the team's observations. `uavpursuit train --algo mappo` uses these values
# without --config. Every key is optional (defaults in src/uavpursuit/rl/train_config.h and rl/mappo.cc);
# unknown keys are rejected. docs/design.md "MAPPO".
algo: mappo
hidden: 64              # MLP width (actor; the critic is N*D -> 2*hidden -> hidden -> 1)
gru_hidden: 32          # BiGRU hidden size per direction (mappo_brnn's communication layer)
lr_actor: 0.0005        # Adam (eps 1e-5), MAPPO's learning rate for actor and critic
lr_critic: 0.0005
gamma: 0.99
num_envs: 16            # envs stepping in lockstep: a rollout is num_envs x ppo.rollout_steps team decisions
grad_clip: 10.0         # max global L2 norm, actor and critic separately (MAPPO)
reward_scale: 0.1       # rewards x this for learning (metrics.csv keeps the env's reward)
lr_decay: 1.0           # linear learning-rate decay to this fraction over lr_decay_episodes (1: none)
lr_decay_episodes: 3000
checkpoint_every_episodes: 500
# start_replay: {prob: 0.25, capacity: 256}   # restart that share of episodes from kept failed starts (off; docs/design.md "Training loop")
overlap_updates: false  # must stay false: on-policy
ppo:
  rollout_steps: 128    # VecEnv steps per rollout (one update after each)
  epochs: 5             # passes over each rollout ...
  minibatches: 4        # ... in this many minibatches of env steps (the whole team of a step together)
  batch_parts: 1        # each minibatch's gradient in this many parts, 2 at a time with --threads 2 (train
                        # without --config: 2, 1.08x faster on 2 cores; 1 here: one thread per run in studies)
  clip: 0.2             # surrogate ratio clip (and value clip)
  gae_lambda: 0.95
  entropy_coef: 0.01    # entropy bonus of the pre-squash Gaussian
  value_coef: 1.0
  clip_value: true      # clipped value loss
  huber_delta: 10.0     # Huber value loss on normalized values (0: squared error)
  value_norm: true      # running mean/std of the value targets (MAPPO's ValueNorm)
  init_log_std: -0.5    # initial log std of the pre-squash Gaussian (learned, state-independent)
reward: {}              # env::RewardConfig overrides (approach, encircle, capture_team, success, ...)
# Keys of the replay-based learners (tau, batch_size, replay_capacity, updates_per_step, steps_per_update,
# learning_starts, noise_*, critic_warmup_episodes, actor_delay, huber, action_l2) are refused
# unless at their defaults (they would do nothing); twin_critic and message_dropout are refused.
