// MAPPO (Yu et al., "The Surprising Effectiveness of PPO in Cooperative Multi-Agent Games", NeurIPS 2022
// Datasets and Benchmarks), the on-policy learner of rl/learner.h: a shared stochastic actor (a Gaussian in
// pre-squash space, actions tanh-squashed into the box), a centralized value function on the team's
// observations (nn::TeamValue), GAE(lambda), the clipped surrogate, MAPPO's value normalization and clipped
// Huber value loss, an entropy bonus, and several epochs of minibatches over each rollout of the VecEnv.
// Registered as two methods (rl/mappo.cc): `mappo`, an MLP actor on each pursuer's own full observation (the
// MAPPO baseline), and `mappo_brnn`, the BRNN-RL communication actor (nn::BrnnActor) trained with PPO, which
// acts decentralized on held messages when the channel is not perfect. docs/design.md "MAPPO".
#pragma once

#include <torch/torch.h>

#include <memory>
#include <vector>

#include "uavpursuit/common/rng.h"
#include "uavpursuit/rl/learner.h"
#include "uavpursuit/rl/train_config.h"

namespace uavpursuit::rl {

/// Log-density of the squashed sample a = tanh(u), u ~ N(mean, exp(log_std)^2) per action component, summed
/// over the last axis: sum_k [log N(u_k; mean_k, std_k) - log(1 - tanh(u_k)^2)] (change of variables).
/// u, mean [..., K]; log_std [K] (broadcast) -> [...].
torch::Tensor SquashedGaussianLogProb(const torch::Tensor& u, const torch::Tensor& mean, const torch::Tensor& log_std);

/// Entropy of the squashed action a = tanh(u), u ~ N(mean, exp(log_std)^2), summed over the last axis:
/// H(a) = sum_k [0.5 log(2 pi e) + log_std_k + E_u log(1 - tanh(u_k)^2)], the expectation by 16-node
/// Gauss-Hermite quadrature (deterministic, differentiable in mean and log_std). Unlike the pre-squash
/// Gaussian's entropy it has a maximum in the std (near 0.9 at mean 0): a wider Gaussian piles the actions on
/// the box's faces. mean [..., K]; log_std [K] (broadcast) -> [...].
torch::Tensor SquashedGaussianEntropy(const torch::Tensor& mean, const torch::Tensor& log_std);

/// One rollout's GAE(lambda) inputs, per step t < T and agent slot m < M (M = envs x pursuers, row-major [T, M]),
/// and per env e < E (each agent slot belongs to env m / (M / E)).
struct GaeInput {
  int T = 0, M = 0, E = 0;
  std::vector<float> reward;      ///< [T, M] r_t
  std::vector<float> value;       ///< [T, M] V(s_t)
  std::vector<float> boot_value;  ///< [T, M] V(next obs of step t): used where the step was truncated and at t = T-1
  std::vector<float> alive_next;  ///< [T, M] 1 if the agent is still active after step t (a lost pursuer has no future)
  std::vector<float> terminated;  ///< [T, E] 1: the episode ended by the rules at step t: no bootstrap
  std::vector<float> truncated;   ///< [T, E] 1: ended by the time limit (or a numerical failure): bootstrap
};

/// Advantages and returns (return = advantage + V(s_t)), [T, M] each:
///   c_t = (1 - terminated_t) * alive_next_t;  V'_t = boot_value_t if truncated_t or t = T-1, else V(s_{t+1});
///   delta_t = r_t + gamma * c_t * V'_t - V(s_t);  A_t = delta_t + gamma * lambda * c_t * (1 - truncated_t) * A_{t+1}
/// (A_T = 0): a terminated step bootstraps nothing, a truncated one bootstraps V of its own next observation and
/// the chain restarts with the next episode.
void ComputeGae(const GaeInput& in, double gamma, double lambda, std::vector<float>* advantage,
                std::vector<float>* ret);

/// MAPPO's running normalization of value targets (ValueNorm in the reference implementation): exponentially
/// weighted mean and mean square with weight beta per update, debiased; variance floored at 1e-2.
class ValueNormalizer {
 public:
  explicit ValueNormalizer(double beta = 0.99999) : beta_(beta) {}
  /// One update with the mean and mean square of a batch of targets.
  void Update(double batch_mean, double batch_mean_sq);
  double mean() const;
  double stddev() const;
  /// State [mean, mean_sq, debiasing] for checkpoints.
  std::vector<double> state() const { return {mean_, mean_sq_, debias_}; }
  void set_state(const std::vector<double>& s);

 private:
  double beta_;
  double mean_ = 0, mean_sq_ = 0, debias_ = 0;
};

/// The two MAPPO learners (registered in rl/mappo.cc as `mappo` and `mappo_brnn`).
std::unique_ptr<Learner> MakeMappoLearner(const TrainConfig& cfg, int num_pursuers, int num_evaders, Rng& init_rng,
                                          const LearnerSeeds& seeds);
std::unique_ptr<Learner> MakeMappoBrnnLearner(const TrainConfig& cfg, int num_pursuers, int num_evaders,
                                              Rng& init_rng, const LearnerSeeds& seeds);

}  // namespace uavpursuit::rl
