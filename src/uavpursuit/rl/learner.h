// Off-policy multi-pursuer actor-critic learners sharing one DDPG-style update:
//  - BrnnTrainer (BRNN-RL, BiCNet-style): BiGRU-communicating actor and critic; the actor maximises the sum of
//    every live pursuer's Q with all actions from the current policy.
//  - MaddpgTrainer (Lowe et al. 2017): per-pursuer actors on their own observations and per-pursuer centralized
//    critics over all observations and actions; actor i maximises Q_i with the other actions from the replay.
// Both: target networks with soft updates, TD targets r + gamma * (1 - terminated) * alive' * Q'(s', mu'(s')),
// losses masked by live pursuers (obs[..., 7] is the own alive flag), gradient clipping, finite-loss checks.
#pragma once

#include <torch/torch.h>

#include <memory>
#include <stdexcept>
#include <string>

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

struct UpdateStats {
  double critic_loss = 0;
  double actor_loss = 0;  ///< 0 when no actor update happened
  bool actor_updated = false;
};

class Learner {
 public:
  virtual ~Learner() = default;
  virtual std::string algo() const = 0;
  /// Deterministic actions (no noise, no grad) of the acting copy of the actor: obs [B, N, D] -> [B, N, 3].
  /// The copy is separate from the trained actor so envs can act while an update runs on another thread.
  virtual torch::Tensor Act(const torch::Tensor& obs) = 0;
  /// Copies the trained actor's weights into the acting copy.
  virtual void SyncActing() = 0;
  /// One critic update and, if `update_actor`, one actor update plus target soft updates. `lr_factor`
  /// scales both learning rates (phased lr decay). Throws NonFiniteLoss naming `step`.
  virtual UpdateStats Update(const Batch& batch, bool update_actor, double lr_factor, int64_t step) = 0;
  /// The actor network (saved into policy files).
  virtual torch::nn::Module& actor() = 0;
  /// Everything learned: networks, targets, optimizer states.
  virtual void Save(torch::serialize::OutputArchive& a) const = 0;
  virtual void Load(torch::serialize::InputArchive& a) = 0;
};

/// Builds the learner of the registered method cfg.algo (policy/registry.h) for a scenario with
/// `num_pursuers` and observation dims; initial weights come from `init_rng`.
std::unique_ptr<Learner> MakeLearner(const TrainConfig& cfg, int num_pursuers, int num_evaders, Rng& init_rng);
/// The two learners of the paper (registered in rl/brnn_rl.cc and rl/maddpg.cc).
std::unique_ptr<Learner> MakeBrnnRlLearner(const TrainConfig& cfg, int num_pursuers, int num_evaders, Rng& init_rng);
std::unique_ptr<Learner> MakeMaddpgLearner(const TrainConfig& cfg, int num_pursuers, int num_evaders, Rng& init_rng);

}  // namespace uavpursuit::rl
