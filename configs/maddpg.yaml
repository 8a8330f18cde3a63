# MADDPG (Lowe et al. 2017) training config: per-pursuer actors on their own observation, per-pursuer
# centralized critics over all observations and actions. Same reward, env, noise and budget as BRNN-RL;
# no phased optimisation. `uavpursuit train --algo maddpg --config configs/maddpg.yaml ...`
algo: maddpg
hidden: 64
gru_hidden: 32          # unused by MADDPG (kept so the policy header is uniform)
lr_actor: 0.0003
lr_critic: 0.001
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
lr_decay: 1.0
lr_decay_episodes: 3000
curriculum: {enabled: false, start_fraction: 0.5, episodes: 1000}
grad_clip: 1.0
huber: true
reward_scale: 0.1
action_l2: 0.001
checkpoint_every_episodes: 500
# start_replay: {prob: 0.25, capacity: 256}   # restart that share of episodes from kept failed starts (off; docs/design.md "Training loop")
reward: {}
