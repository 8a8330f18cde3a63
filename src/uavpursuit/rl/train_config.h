// Training configuration (configs/brnn.yaml, configs/maddpg.yaml): struct with defaults, IsValid, strict YAML
// reading (unknown keys rejected, "<file>: <key> = <value>: <rule>" errors) and YAML writing of every resolved
// value (saved as DIR/config.yaml beside each run).
#pragma once

#include <string>
#include <vector>

#include "uavpursuit/env/reward.h"
#include "uavpursuit/nn/net_sizes.h"

namespace uavpursuit::rl {

struct CurriculumConfig {
  bool enabled = false;
  double start_fraction = 0.5;  ///< initial scale of scenario init.distance_m (0, 1]; 1: distance unchanged
  int episodes = 1000;          ///< episodes over which the scales grow linearly to 1
  /// Initial scale of the evader's speeds (0, 1]: the episode's evader speed scale (`randomize:`'s, or 1)
  /// times a factor that grows linearly from this to 1 over `episodes` (1: speeds unchanged). Easy to hard:
  /// slower evaders first, the scenario's own from `episodes` on. Validation always runs on the scenario.
  /// (Last, so aggregate initialisers {enabled, start_fraction, episodes} keep their meaning.)
  double evader_speed_start = 1.0;
  /// The factor the ramp ends at, (0, 1.5]: evader speeds x this from `episodes` on (1: the scenario's own).
  /// Below 1 the policy never trains at the scenario's speed (validation still runs on the scenario), e.g.
  /// to test whether training at the hardest speed is what degrades it; above 1 it trains beyond it.
  double evader_speed_end = 1.0;
  /// Success-gated curriculum: the ramps above advance by one episode only for each training episode that
  /// ends while the training success over the last `gate_window` episodes (that one included; all of them
  /// while fewer have ended) is at least this, so the run stays at a difficulty until it captures there.
  /// 0 (the default): every episode advances them (the schedule by episodes). Validation is unaffected.
  double success_gate = 0;
  int gate_window = 200;  ///< episodes of the success_gate's moving window
};

/// Model selection against policy oscillation: every `every_episodes` the current actor is evaluated on
/// `episodes` fixed validation episodes (seed `seed`, not the evaluation seeds of a study) and the best one is
/// kept (most captures, then the shortest mean capture time); at the end policy.pt is that best policy and
/// policy_last.pt the last one. 0 = off (policy.pt is the last policy).
struct ValidationConfig {
  int every_episodes = 0;
  int episodes = 200;
  int seed = 4242;
  /// Stop when good: training ends at the first validation whose success rate (successes / episodes) is at
  /// least this (in (0, 1]; 0 = off, train the whole budget). Needs every_episodes > 0. The run records where it
  /// got there (target.json: episode, environment steps, wall time) and policy.pt is that validated policy.
  double until_success = 0;
  /// The scenario file the validation episodes are drawn from (the same teams as the training scenario); empty:
  /// the training scenario. E.g. a policy trained over a randomized range validated where it is hardest, the
  /// range's top, which the range's own mix hardly samples (docs/results.md "Domain randomization").
  std::string scenario;
};

/// The on-policy learners' keys (MAPPO, rl/mappo.h; `ppo:` in the config, refused for the replay-based
/// learners). A rollout is rollout_steps VecEnv steps of every env (num_envs x rollout_steps team decisions);
/// each update runs `epochs` passes over it in `minibatches` minibatches of env steps (the whole team of a
/// step stays together: the BRNN actor communicates over it). Defaults = configs/mappo.yaml (measured there).
struct PpoConfig {
  int rollout_steps = 128;     ///< VecEnv steps per rollout
  int epochs = 5;              ///< passes over each rollout
  int minibatches = 4;         ///< minibatches per pass
  double clip = 0.2;           ///< surrogate ratio clip epsilon (and the value clip, clip_value)
  double gae_lambda = 0.95;    ///< GAE(lambda)
  double entropy_coef = 0.01;  ///< entropy bonus weight
  /// Whose entropy the bonus rewards: "gaussian", the pre-squash Gaussian's (0.5 log(2 pi e) + log_std per
  /// component: it grows without bound with the std, though past std ~1 the tanh only piles the actions on the
  /// box's faces, so a bonus that outweighs the advantages' signal on the std drives it up without limit), or
  /// "squashed", the entropy of the action itself, tanh(u) (SquashedGaussianEntropy: a maximum near std 0.9,
  /// and it also charges means deep in the saturation). docs/design.md "MAPPO".
  std::string entropy = "gaussian";
  double value_coef = 1.0;     ///< value-loss weight
  bool clip_value = true;      ///< clipped value loss (max of unclipped and clipped error, MAPPO)
  double huber_delta = 10.0;   ///< Huber value loss on normalized values with this delta (0: squared error)
  bool value_norm = true;      ///< running mean/std normalization of the value targets (MAPPO's ValueNorm)
  double init_log_std = -0.5;  ///< initial log std of the pre-squash Gaussian (state-independent, learned)
  /// Bounds on the log std the policy acts and learns with (the learned parameter clamped; no gradient beyond a
  /// bound, from the surrogate or the entropy bonus). The defaults, [-10, 2], leave it free (no clamp at all).
  double log_std_min = -10;
  double log_std_max = 2;
  /// Each minibatch's losses and gradients computed in this many contiguous parts of it, its gradient the sum
  /// of the parts' in part order. With `train --threads 2` two parts run at a time on two threads (the update
  /// 1.6-1.8x faster); the parts do not depend on the thread count, so neither do the results. 1: the whole
  /// minibatch at once (the configs' default, one thread per run in studies; 2 costs ~7 % there). `train`
  /// without --config uses 2 (LearnedMethod::TrainCommandConfig). Results of 1 and 2 differ by float rounding.
  int batch_parts = 1;
  /// Early stop on the policy's change (Stable-Baselines3's target_kl): a rollout's remaining minibatch steps
  /// are skipped once a step's approximate KL(old || current), measured before its gradient step, exceeds
  /// 1.5 x this. As the policy's std shrinks the same step moves it further (KL ~ (shift / std)^2), so a
  /// fixed learning rate's updates grow late in a run; this bounds them. 0: off (every scheduled step).
  double target_kl = 0;
  /// Value warm-up (the critic burn-in of residual policy learning, Silver et al. 2018): the updates of the
  /// rollouts that end before this many episodes have finished train the value function only, the actor (mean
  /// and std) frozen, so a policy that starts good (a residual on a strong rule) is not moved by advantages of
  /// an untrained critic. 0: off (every update trains both).
  int value_warmup_episodes = 0;
  /// Exploration held over time: each env's exploration draws (the standard normals of its pursuers' actions)
  /// are redrawn every this many decisions and at the start of its episodes, and held in between, so an
  /// exploring policy keeps a deviation for that long instead of redrawing it every decision (temporally
  /// correlated exploration, as the pink or held noise of Eberhard et al., ICLR 2023, there off-policy). Each
  /// draw is marginally the policy's Gaussian and the log-densities are those of pi(a | s), but a held draw
  /// is not independent of the state it led to, so PPO's estimates are biased: a heuristic (docs/design.md
  /// "MAPPO"). 1 (the default): a fresh draw every decision, bit for bit the learner without the key.
  int noise_hold = 1;
};

/// Start replay (prioritized start sampling, after Jiang et al.'s prioritized level replay, 2021): the reset
/// seeds of training episodes that failed (no capture of every evader) are kept, and each new training episode
/// starts, with probability `prob`, from one of them drawn uniformly instead of a fresh start; a kept start is
/// dropped once an episode from it captures, or when `capacity` newer failures push it out. Where a policy
/// (or the rule it corrects) already captures nearly every start, its rare failures are otherwise too few in
/// the rollouts to learn from. Validation and evaluation are unaffected. prob 0 (the default): off.
struct StartReplayConfig {
  double prob = 0;
  int capacity = 256;
};

// Defaults = configs/brnn.yaml (tuned on 3v1_fan); `train` without --config uses them.
struct TrainConfig {
  std::string algo = "brnn";  ///< a registered learned method (policy/registry.h)
  /// Network sizes and (key comm_layer: bigru | mean | none) the BRNN-RL actor's communication layer,
  /// nn::CommLayer; learners without one (MADDPG) ignore comm_layer.
  nn::NetSizes net;
  /// Message dropout (Kim et al., AAAI 2019) in [0, 1): in each BRNN-RL update the actor's policy-gradient
  /// forward and the critic's regression forward each see a fresh random block mask, every off-diagonal
  /// (receiver, sender) message dropped independently with this probability (per-receiver masked BiGRU).
  /// Draws from the learner's seeded dropout stream (checkpointed). 0: the updates without it, bit for bit.
  double message_dropout = 0;
  /// Training under a channel that is not perfect (BRNN-RL): the replay also keeps the messages each pursuer
  /// held when it acted (its own local observation and the teammates' it held, with the mask, [N, N, L] and
  /// [N, N] per transition), and the actor's policy-gradient forward runs decentralized on exactly those, so
  /// the actor learns on the pictures it acts on. The critic stays centralized (it is a training-time
  /// construct) and the TD targets use the target actor's single pass over the next observations. false: the
  /// replay keeps observations only and the updates are centralized (the actor sees the perfect picture).
  bool held_message_updates = false;
  double lr_actor = 3e-4;
  double lr_critic = 1e-3;
  double gamma = 0.99;
  double tau = 0.01;
  int batch_size = 256;
  /// Replay learners: the actor's update follows the critic as it was before this update's critic step (as
  /// OpenAI Baselines' DDPG computes both in one pass), instead of the stepped critic (TD3's order, the
  /// default), so that the two gradients are independent and, with two update threads, computed side by side.
  bool parallel_actor_critic = false;
  int replay_capacity = 100000;  ///< transitions (one per env per decision)
  int num_envs = 16;
  int updates_per_step = 1;      ///< gradient updates each time an update is due
  int steps_per_update = 2;      ///< VecEnv steps (each = num_envs transitions) between updates
  int learning_starts = 2000;    ///< transitions in the replay before the first update
  double noise_start = 0.3;      ///< Gaussian exploration std on actions in [-1, 1]
  double noise_end = 0.05;
  int noise_decay_episodes = 1500;  ///< linear decay from noise_start to noise_end
  int critic_warmup_episodes = 0;   ///< phased optimisation (a): critic-only updates before this many episodes
  int actor_delay = 1;              ///< phased optimisation (b): one actor update per actor_delay critic updates
  double lr_decay = 1.0;            ///< phased optimisation (c): final lr factor reached after lr_decay_episodes
  int lr_decay_episodes = 3000;
  CurriculumConfig curriculum;      ///< phased optimisation (d)
  double grad_clip = 1.0;           ///< max global L2 norm per network (<= 0: off)
  bool huber = true;                ///< Huber TD loss (else MSE)
  double reward_scale = 0.1;        ///< rewards are multiplied by this before learning (metrics stay unscaled)
  double action_l2 = 1e-3;          ///< actor penalty on mean squared action (keeps tanh out of saturation)
  /// Clipped double Q (Fujimoto et al. 2018, TD3): two critics (and targets) trained on the same TD target
  /// r + gamma * min(Q1', Q2'); the actor follows Q1. Counters the overestimation that lets DDPG-style learners
  /// collapse. Off by default (every shipped result was trained with one critic).
  bool twin_critic = false;
  int checkpoint_every_episodes = 500;
  /// Run each block of updates on a second thread while the envs keep stepping; the envs then act with the
  /// actor of the previous block (one block = steps_per_update VecEnv steps of lag). Deterministic either way,
  /// but the two settings give different runs.
  bool overlap_updates = false;
  /// Residual actions: the pursuers fly clamp(heuristic action + actor action) to the box, so the actor learns
  /// a correction to pure pursuit at maximum speed (zero output = the heuristic). The policy file records it.
  bool residual_on_heuristic = false;
  /// The same on the intercept (lead-pursuit) command, policy::InterceptActions. At most one of the two.
  bool residual_on_intercept = false;
  /// Residual actions on any registered rule that reads the envs' states, by spec (policy/residual.h; e.g.
  /// "voronoi", "pn:nav_constant=4"): the pursuers fly clamp(rule + residual_scale x actor action). Empty:
  /// none. At most one of residual_on, residual_on_heuristic and residual_on_intercept.
  std::string residual_on = "";
  /// The actor's weight in the residual sum (any residual key; (0, 10]): below 1 the learner starts closer to
  /// the rule and explores less far from it.
  double residual_scale = 1.0;
  ValidationConfig validation;
  StartReplayConfig start_replay;  ///< key start_replay: {prob, capacity}, written only when prob > 0
  /// On-policy learners only (key ppo:, written for them only).
  PpoConfig ppo;
  env::RewardConfig reward;

  bool IsValid(std::string* error) const;
};

/// Reads a config file; absent keys keep the defaults of `algo_default` (the --algo flag), "algo" in the file
/// must agree with it if present. Throws InputError naming the file, key and rule.
TrainConfig LoadTrainConfig(const std::string& path, const std::string& algo_default);
/// The learner a config file names (its algo: key; InputError if that is not a learned method), or
/// `fallback` if it names none.
std::string TrainConfigAlgo(const std::string& path, const std::string& fallback);
/// Same from YAML text (tests).
TrainConfig ParseTrainConfig(const std::string& yaml_text, const std::string& label, const std::string& algo_default);
/// `base` with command-line overrides KEY=VALUE (nested keys with dots, e.g. curriculum.enabled=true,
/// reward.capture_team=20), read and validated like a config file. Throws InputError naming the entry.
TrainConfig WithOverrides(const TrainConfig& base, const std::vector<std::string>& sets);
/// Whether `algo` names an on-policy learned method (rl::LearnedMethod::OnPolicy); false for unknown names.
bool IsOnPolicy(const std::string& algo);
/// The rule a config's actions are residual on ("heuristic", "intercept", residual_on's spec), or "".
std::string ResidualRuleSpec(const TrainConfig& c);
/// Defaults for an algorithm (no file).
TrainConfig DefaultTrainConfig(const std::string& algo);
/// What `train --algo` uses without --config (rl::LearnedMethod::TrainCommandConfig); InputError naming
/// `context` and the learned methods if `algo` is not one.
TrainConfig TrainCommandConfig(const std::string& algo, const std::string& context);
/// Every resolved value as YAML that ParseTrainConfig reads back to the same config.
std::string TrainConfigToYaml(const TrainConfig& c);
/// TrainConfigToYaml(ParseTrainConfig(yaml_text)): two config texts describe the same configuration iff their
/// canonical texts are equal, whatever their key order, number format or comments, and a text written before a
/// key existed (the key absent, so its default) equals one that writes the default. Resume and experiment
/// directories compare configs this way. Throws InputError (naming `label`) if the text is not a valid config.
std::string CanonicalTrainConfigYaml(const std::string& yaml_text, const std::string& label,
                                     const std::string& algo_default);

}  // namespace uavpursuit::rl
