// The learner interface of the training loop (rl/trainer.h), and the learners behind it.
//
// The loop owns the envs, the schedules (rl/schedules.h), metrics, validation and checkpoints (rl/checkpoint.h);
// a learner owns everything learned and everything it learns from: networks, optimizers, its experience
// storage and its random streams. Per VecEnv step the loop calls
//   Act(obs, clock, /*explore=*/true) -> the actions the envs fly (+ per-action extras, see ActOutput),
//   Observe(transitions)              -> the learner stores the step (replay insert, rollout append),
//   UpdateDue(clock)                  -> whether update work is due now; if so PrepareUpdate(clock) fixes it on
//                                        the main thread (e.g. minibatches sampled) and the loop runs
//                                        UpdateWork::Run there or, with overlap_updates, on the learner thread
//                                        while the envs keep acting with the acting copy of the policy;
//                                        SyncActing() then publishes the trained policy to the acting copy,
// and Save/Load for checkpoints with the learner's whole state (storage and Rngs included).
//
// Off-policy learners (DeterministicActorCritic in learner.cc: BrnnRlLearner, MaddpgLearner) act with a
// deterministic actor plus seeded Gaussian noise, keep a replay buffer and sample updates_per_step minibatches
// every steps_per_update VecEnv steps (OffPolicyLearner::Update is one DDPG-style update).
//
// How an on-policy learner (e.g. MAPPO) plugs in beside them, with the same loop, checkpoints and metrics:
//  - Act samples from its stochastic policy with its own Rng and fills ActOutput::log_prob (and ::pre_squash
//    for a squashed policy; ::msgs/::mask when it acted on held messages); explore=false returns the mean
//    action (evaluation, policy files). ::value may stay undefined: MAPPO evaluates its critic on
//    Transitions::obs in Observe, since ActOnMessages has no observations to give it.
//  - Observe appends the step with those extras (Transitions::acted) to its rollout storage; terminated
//    steps do not bootstrap, truncated ones bootstrap from V(next_obs).
//  - UpdateDue is true once the rollout holds its rollout length; PrepareUpdate computes GAE returns and
//    advantages, hands the rollout to the work (clearing the storage) and the work runs several epochs of
//    clipped-surrogate minibatch updates (UpdateCounts: its value and policy gradient steps).
//  - With overlap_updates the envs would act with the pre-update policy for one more rollout (no longer
//    on-policy), so such a learner rejects that setting in its config check.
//  - Save/Load write its networks, optimizers, the partial rollout and its Rng under its own root keys.
//  - It registers as a learned method (rl/learned_method.h) whose OnPolicy() is true; MakeLearner finds it
//    there. MAPPO (rl/mappo.h) is such a learner.
#pragma once

#include <torch/torch.h>

#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "uavpursuit/common/rng.h"
#include "uavpursuit/env/spaces.h"
#include "uavpursuit/rl/replay_buffer.h"
#include "uavpursuit/rl/train_config.h"

namespace uavpursuit::rl {

/// Index of the own alive flag in a pursuer's observation.
inline constexpr int kAliveFeature = env::kOwnAlive;

/// Thrown when a loss is NaN/inf (before backward, so the weights are still the last finite ones).
class NonFiniteLoss : public std::runtime_error {
 public:
  explicit NonFiniteLoss(const std::string& what) : std::runtime_error(what) {}
};

/// The loss's value; throws NonFiniteLoss ("<what> loss is <v> at update step <step>") when it is NaN/inf.
/// Shared by every learner's update.
double CheckFiniteLoss(const torch::Tensor& loss, const char* what, int64_t step);

/// Sets the learning rate of every parameter group of `opt` (phased lr decay).
void SetLearningRate(torch::optim::Adam& opt, double lr);

/// Gradient updates, counted per network role: critic (value function) and actor (policy).
struct UpdateCounts {
  int64_t critic = 0;
  int64_t actor = 0;
};

/// Where training stands, passed to every learner call that may depend on it.
struct TrainClock {
  int episodes_done = 0;
  int64_t env_steps = 0;  ///< VecEnv steps done (including an observed step's)
  UpdateCounts updates;   ///< updates scheduled so far
  double noise = 0;       ///< exploration noise std now (NoiseSigma)
  double lr_factor = 1;   ///< learning-rate factor now (LrFactor)
};

/// What Act returns for obs [B, N, D].
struct ActOutput {
  torch::Tensor actions;   ///< [B, N, 3] in [-1, 1], what the envs are given (before any residual rule)
  torch::Tensor log_prob;  ///< [B, N] log-probability of the actions (stochastic policies; else undefined)
  torch::Tensor value;     ///< [B, N] state-value estimate (learners with a value critic; else undefined)
  /// [B, N, 3] a squashed stochastic policy's sample before the squashing: actions = tanh(pre_squash)
  /// (kept so the update re-evaluates the density of the very sample; else undefined).
  torch::Tensor pre_squash;
  /// ActOnMessages' inputs [B, N, N, L] and [B, N, N] (copies), for an on-policy learner to re-evaluate the
  /// policy on what each pursuer acted on; undefined after Act.
  torch::Tensor msgs, mask;
};

/// One VecEnv step of n envs, as flat arrays (shapes [n, ...]).
struct Transitions {
  int n = 0;
  const float* obs = nullptr;          ///< [n, N, D] the observations acted on
  const float* act = nullptr;          ///< [n, N, 3] the learner's actions (ActOutput::actions)
  const float* rew = nullptr;          ///< [n, N] rewards, scaled by reward_scale
  const float* next_obs = nullptr;     ///< [n, N, D] after the step, before any reset
  const float* terminated = nullptr;   ///< [n] 1 = ended by the rules: no bootstrap
  const uint8_t* truncated = nullptr;  ///< [n] 1 = ended by the time limit or a numerical failure: bootstrap
  const ActOutput* acted = nullptr;    ///< what Act returned for obs (its extras)
};

/// Update work fixed on the main thread by Learner::PrepareUpdate and applied by Run, on the main thread or the
/// learner thread. The learner must not be changed from elsewhere while Run executes, except through Act (its
/// acting copy), Observe and UpdateDue.
class UpdateWork {
 public:
  virtual ~UpdateWork() = default;
  /// Applies the updates. Throws NonFiniteLoss at the first non-finite loss (the updates before it stay applied).
  virtual void Run() = 0;
  /// The updates this work holds; and those applied so far (read after Run returned or threw).
  virtual UpdateCounts scheduled() const = 0;
  virtual UpdateCounts applied() const = 0;
  /// Named statistics of the work done (read after Run returned), one row of the run's learner.csv; the
  /// same names in the same order every time. Empty (the default): the learner logs none.
  virtual std::vector<std::pair<std::string, double>> diagnostics() const { return {}; }
  /// Overlapped training: part of this work done ahead, on the calling (acting) thread, while `previous` (the
  /// work prepared before this one) still runs on the learner thread — only what `previous` cannot change, so
  /// Run() then gives the same results as without it. The default does nothing.
  virtual void RunAhead(const UpdateWork& previous) { (void)previous; }
};

class Learner {
 public:
  virtual ~Learner() = default;
  virtual std::string algo() const = 0;
  /// Actions of the acting copy of the policy (no grad) for obs [B, N, D]; exploring (training) or not.
  /// The copy is separate from the trained policy so envs can act while an update runs on another thread.
  virtual ActOutput Act(const torch::Tensor& obs, const TrainClock& clock, bool explore) = 0;
  /// Deterministic actions [B, N, 3] (no exploration) of the acting copy.
  torch::Tensor Act(const torch::Tensor& obs) { return Act(obs, TrainClock{}, false).actions; }
  /// Whether the learner can act decentralized (ActOnMessages): each pursuer on the messages it holds.
  virtual bool ActsOnMessages() const { return false; }
  /// Act when the channel is not perfect (env/comms.h): msgs [B, N, N, L] and mask [B, N, N] as
  /// env::PursuitEnv::ReceivedMessages gives them; only if ActsOnMessages().
  virtual ActOutput ActOnMessages(const torch::Tensor& msgs, const torch::Tensor& mask, const TrainClock& clock,
                                  bool explore) {
    (void)msgs, (void)mask, (void)clock, (void)explore;
    throw std::logic_error(algo() + ": this learner cannot act on held messages");
  }
  /// Stores one VecEnv step in the learner's experience storage.
  virtual void Observe(const Transitions& t) = 0;
  /// True if update work is due after the step `clock` describes.
  virtual bool UpdateDue(const TrainClock& clock) const = 0;
  /// The update work due now (UpdateDue was true). Its scheduled() counts are the caller's to add to the clock.
  virtual std::unique_ptr<UpdateWork> PrepareUpdate(const TrainClock& clock) = 0;
  /// Copies the trained policy into the acting copy.
  virtual void SyncActing() = 0;
  /// The actor network (saved into policy files).
  virtual torch::nn::Module& actor() = 0;
  /// The learner's whole state (networks, targets, optimizers, experience storage, Rngs) under its own root keys
  /// of a checkpoint archive (rl/checkpoint.h).
  virtual void Save(torch::serialize::OutputArchive& checkpoint) const = 0;
  /// Restores what Save wrote; throws InputError naming `what` if it disagrees with this learner.
  virtual void Load(torch::serialize::InputArchive& checkpoint, const std::string& what) = 0;
  /// The threads the learner may use for its own update work (the run's `--threads`). A learner that uses
  /// them must give the same results for every count; the default ignores it.
  virtual void SetUpdateThreads(int threads) { (void)threads; }
  /// Called by the thread that waits for update work running on the learner thread (overlap_updates), until
  /// done() holds: a learner may hand it parts of that work meanwhile (the replay learners' batch_parts with
  /// two update threads). The default returns at once.
  virtual void HelpUpdate(const std::function<bool()>& done) { (void)done; }
};

struct UpdateStats {
  double critic_loss = 0;
  double actor_loss = 0;  ///< 0 when no actor update happened
  bool actor_updated = false;
  /// The statistics of learner.csv, filled on the updates whose step is a multiple of kReplayStatsEvery
  /// (`detailed`; NaN otherwise, and the actor's when no actor update happened): the critic's mean Q of the
  /// replayed actions and mean TD target over live pursuers (learning units: rewards x reward_scale), the
  /// gradients' total norms before clipping (NaN without grad_clip), and the share of the actor's action
  /// components at the box's faces (|a| > 0.99) in its update.
  bool detailed = false;
  double q_mean = std::numeric_limits<double>::quiet_NaN();
  double target_mean = std::numeric_limits<double>::quiet_NaN();
  double critic_grad_norm = std::numeric_limits<double>::quiet_NaN();
  double actor_grad_norm = std::numeric_limits<double>::quiet_NaN();
  double action_saturation = std::numeric_limits<double>::quiet_NaN();
};

/// A replay learner logs one learner.csv row per this many updates: the statistics of the update whose step
/// (1-based) is a multiple of it. Sampled, not averaged, so no state spans a checkpoint (a resumed run writes
/// the same file); a 50,000-episode 5v2 run has ~2400 rows.
inline constexpr int64_t kReplayStatsEvery = 50;

/// A replay-based learner: Observe fills a uniform replay buffer and the update work is updates_per_step calls of
/// Update on minibatches sampled from it.
class OffPolicyLearner : public Learner {
 public:
  /// One critic update and, if `update_actor`, one actor update plus target soft updates. `lr_factor` scales both
  /// learning rates (phased lr decay). Throws NonFiniteLoss naming `step`.
  UpdateStats Update(const Batch& batch, bool update_actor, double lr_factor, int64_t step) {
    return UpdateWithTarget(batch, update_actor, lr_factor, step, torch::Tensor());
  }
  /// Update with the batch's TD target given (TdTargetNow's, computed while the target networks were as they are
  /// at this update), or undefined: computed here.
  virtual UpdateStats UpdateWithTarget(const Batch& batch, bool update_actor, double lr_factor, int64_t step,
                                       const torch::Tensor& td_target) = 0;
  /// The TD target an update of `batch` regresses on, from the target networks as they are now (no grad). Only
  /// an actor update changes them (its soft updates).
  virtual torch::Tensor TdTargetNow(const Batch& batch) = 0;
  virtual ReplayBuffer& replay() = 0;
};

/// Seeds of a learner's random streams besides its initial weights.
struct LearnerSeeds {
  uint64_t replay = 1;  ///< replay minibatch sampling
  uint64_t noise = 2;   ///< exploration
  uint64_t dropout = 3; ///< message dropout's block masks (TrainConfig::message_dropout)
};

/// Builds the learner of the registered method cfg.algo (policy/registry.h, rl/learned_method.h) for a scenario
/// with `num_pursuers` and `num_evaders`; initial weights come from `init_rng`. InputError for an unknown algo.
std::unique_ptr<Learner> MakeLearner(const TrainConfig& cfg, int num_pursuers, int num_evaders, Rng& init_rng,
                                     const LearnerSeeds& seeds = {});
/// The same for a replay-based method (brnn, maddpg), with its update step exposed; InputError for another.
std::unique_ptr<OffPolicyLearner> MakeOffPolicyLearner(const TrainConfig& cfg, int num_pursuers, int num_evaders,
                                                       Rng& init_rng, const LearnerSeeds& seeds = {});
/// The two learners of the paper (registered as methods in rl/brnn_rl.cc and rl/maddpg.cc).
std::unique_ptr<OffPolicyLearner> MakeBrnnRlLearner(const TrainConfig& cfg, int num_pursuers, int num_evaders,
                                                    Rng& init_rng, const LearnerSeeds& seeds);
std::unique_ptr<OffPolicyLearner> MakeMaddpgLearner(const TrainConfig& cfg, int num_pursuers, int num_evaders,
                                                    Rng& init_rng, const LearnerSeeds& seeds);

}  // namespace uavpursuit::rl
