// The learner side of a registered learned method (policy/registry.h holds the one table of methods): its
// default training config, its learner, and the actor network its policy files hold. A learner is one file
// that defines these and registers them with UAVP_REGISTER_LEARNED_METHOD (rl/brnn_rl.cc, rl/maddpg.cc).
#pragma once

#include <torch/torch.h>

#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "uavpursuit/common/rng.h"
#include "uavpursuit/nn/net_sizes.h"
#include "uavpursuit/policy/registry.h"
#include "uavpursuit/rl/learner.h"
#include "uavpursuit/rl/train_config.h"

namespace uavpursuit::nn {
class SentMessageCache;
}

namespace uavpursuit::rl {

/// A deterministic actor network as a policy file holds it.
class ActorNetwork {
 public:
  virtual ~ActorNetwork() = default;
  virtual torch::nn::Module& module() = 0;
  /// obs [B, N_p, obs_dim] -> actions [B, N_p, kActionDim] in [-1, 1] (no noise).
  virtual torch::Tensor Forward(const torch::Tensor& obs) = 0;
  /// Whether the actor can act decentralized, each pursuer on the messages it holds (ForwardDecentralized).
  virtual bool decentralized() const { return false; }
  /// msgs [B, N_p, N_p, L], mask [B, N_p, N_p] (env::PursuitEnv::ReceivedMessages) -> actions; only if
  /// decentralized().
  virtual torch::Tensor ForwardDecentralized(const torch::Tensor& msgs, const torch::Tensor& mask) {
    (void)msgs;
    (void)mask;
    throw std::logic_error("ActorNetwork::ForwardDecentralized: this actor has no decentralized forward");
  }
  /// The same acting through a cache of what it computed for earlier calls' messages (nn::SentMessageCache;
  /// `streams` [B]: each env row's message stream). Actors without one ignore the cache.
  virtual torch::Tensor ForwardDecentralized(const torch::Tensor& msgs, const torch::Tensor& mask,
                                             nn::SentMessageCache* cache, const std::vector<uint64_t>& streams) {
    (void)cache;
    (void)streams;
    return ForwardDecentralized(msgs, mask);
  }
};

namespace detail {
template <class Holder, class = void>
struct HasDecentralizedForward : std::false_type {};
template <class Holder>
struct HasDecentralizedForward<Holder, std::void_t<decltype(std::declval<Holder&>()->ForwardDecentralized(
                                           std::declval<torch::Tensor>(), std::declval<torch::Tensor>()))>>
    : std::true_type {};
template <class Holder, class = void>
struct HasCachedDecentralizedForward : std::false_type {};
template <class Holder>
struct HasCachedDecentralizedForward<
    Holder, std::void_t<decltype(std::declval<Holder&>()->ForwardDecentralized(
                std::declval<torch::Tensor>(), std::declval<torch::Tensor>(), std::declval<nn::SentMessageCache*>(),
                std::declval<const std::vector<uint64_t>&>()))>> : std::true_type {};
}  // namespace detail

/// An ActorNetwork around a TORCH_MODULE holder whose forward(obs) gives the actions; decentralized if the
/// module has ForwardDecentralized(msgs, mask).
template <class Holder>
class ActorNetworkOf : public ActorNetwork {
 public:
  explicit ActorNetworkOf(Holder net) : net_(std::move(net)) {}
  torch::nn::Module& module() override { return *net_; }
  torch::Tensor Forward(const torch::Tensor& obs) override { return net_->forward(obs); }
  bool decentralized() const override { return detail::HasDecentralizedForward<Holder>::value; }
  torch::Tensor ForwardDecentralized(const torch::Tensor& msgs, const torch::Tensor& mask) override {
    if constexpr (detail::HasDecentralizedForward<Holder>::value) {
      return net_->ForwardDecentralized(msgs, mask);
    } else {
      return ActorNetwork::ForwardDecentralized(msgs, mask);
    }
  }
  torch::Tensor ForwardDecentralized(const torch::Tensor& msgs, const torch::Tensor& mask, nn::SentMessageCache* cache,
                                     const std::vector<uint64_t>& streams) override {
    if constexpr (detail::HasCachedDecentralizedForward<Holder>::value) {
      return net_->ForwardDecentralized(msgs, mask, cache, streams);
    } else {
      return ActorNetwork::ForwardDecentralized(msgs, mask, cache, streams);
    }
  }

 private:
  Holder net_;
};

class LearnedMethod {
 public:
  virtual ~LearnedMethod() = default;
  /// The built-in defaults (`train --algo NAME` without --config); `algo` is the method's name.
  virtual TrainConfig DefaultConfig() const = 0;
  /// What `uavpursuit train` uses without --config: the settings of the paper study and the shipped policies
  /// (configs/paper.yaml: one update block per 8 VecEnv steps, a 4e5-transition replay, potential-based
  /// encirclement shaping, validated selection on 200 fixed episodes, here every 500 episodes so that a
  /// default-length run selects among several policies and --until-success can stop early) with the updates
  /// overlapped on a second core (3.3x faster than DefaultConfig on 2 cores), and the study's checkpoint interval
  /// (2500 episodes: a replay learner's checkpoint holds its replay, ~300 MB and ~2 s to write, so DefaultConfig's
  /// 500 spent 16 % of a 3000-episode 3v1 run writing them against 8 %; the results do not depend on it), and
  /// `reward.closing: same_target` (the closing rate toward the evader that was the nearest: with `nearest` the
  /// capture of the first of several evaders takes back what the pursuers near it earned closing in, and 5v2
  /// BRNN-RL collapses, 3.9 / 1.3 % held out at episode 5000 against 96.8 / 97.6 %; one evader: the same reward).
  /// An on-policy learner overrides it.
  virtual TrainConfig TrainCommandConfig() const {
    TrainConfig c = DefaultConfig();
    c.steps_per_update = 8;
    c.overlap_updates = true;
    c.checkpoint_every_episodes = 2500;
    c.replay_capacity = 400000;
    c.reward.encircle_shaping = env::EncircleShaping::kPotential;
    c.reward.closing = env::ClosingTarget::kSameTarget;
    c.validation.every_episodes = 500;
    c.validation.episodes = 200;
    return c;
  }
  /// An on-policy learner (MAPPO): it learns from rollouts of its current policy, so the config check
  /// refuses overlap_updates (rl/learner.h) and the ppo: keys apply (rl/train_config.h).
  virtual bool OnPolicy() const { return false; }
  /// A learner for a team of num_pursuers vs num_evaders; initial weights from `init_rng`, its other random
  /// streams (replay sampling, exploration) from `seeds`.
  virtual std::unique_ptr<Learner> MakeLearner(const TrainConfig& cfg, int num_pursuers, int num_evaders,
                                               Rng& init_rng, const LearnerSeeds& seeds) const = 0;
  /// An untrained actor of the shape a policy file of this method declares (weights are loaded into it).
  virtual std::unique_ptr<ActorNetwork> MakeActor(int num_pursuers, int num_evaders, const nn::NetSizes& net) const = 0;
};

/// The learner side of a registered learned method; InputError naming `context` and the registered learners
/// if `name` is not one.
const LearnedMethod& GetLearnedMethod(const std::string& name, const std::string& context);

}  // namespace uavpursuit::rl

// Registers a learned method: `info` is a policy::MethodInfo (kind kLearned) and `method` a LearnedMethod
// with static storage duration, e.g. UAVP_REGISTER_LEARNED_METHOD(brnn, BrnnRlInfo(), kBrnnRl).
#define UAVP_REGISTER_LEARNED_METHOD(id, info, method)                                         \
  namespace {                                                                                  \
  [[maybe_unused]] const bool uavp_learned_method_registered_##id = [] {                        \
    ::uavpursuit::policy::MethodInfo m = (info);                                                \
    m.kind = ::uavpursuit::policy::MethodKind::kLearned;                                        \
    m.learned = &(method);                                                                      \
    return ::uavpursuit::policy::MethodRegistry::Global().Register(std::move(m));               \
  }();                                                                                          \
  }
