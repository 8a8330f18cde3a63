// MAPPO (rl/mappo.h): the rollout storage, the on-policy learner over either actor, and the registration of
// the two methods `mappo` and `mappo_brnn`.
#include "uavpursuit/rl/mappo.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <functional>
#include <memory>
#include <numeric>
#include <sstream>
#include <type_traits>
#include <utility>
#include <vector>

#include "uavpursuit/common/error.h"
#include "uavpursuit/common/parallel.h"
#include "uavpursuit/env/pursuit_env.h"
#include "uavpursuit/nn/modules.h"
#include "uavpursuit/nn/threads.h"
#include "uavpursuit/rl/checkpoint.h"
#include "uavpursuit/rl/learned_method.h"

namespace uavpursuit::rl {

namespace {
constexpr double kLog2Pi = 1.8378770664093453;  // log(2 pi)
constexpr double kLog2 = 0.6931471805599453;
constexpr double kAdamEps = 1e-5;     // MAPPO's optimizer epsilon
constexpr double kAdvantageEps = 1e-5;  // advantage normalization: (A - mean) / (std + eps)
}  // namespace

torch::Tensor SquashedGaussianLogProb(const torch::Tensor& u, const torch::Tensor& mean, const torch::Tensor& log_std) {
  const torch::Tensor z = (u - mean) * torch::exp(-log_std);
  const torch::Tensor gauss = -0.5 * z * z - log_std - 0.5 * kLog2Pi;
  // log(1 - tanh(u)^2) = 2 (log 2 - u - softplus(-2u)): finite for every u (no 1 - 1 in float).
  const torch::Tensor log_jacobian = 2.0 * (kLog2 - u - torch::softplus(-2.0 * u));
  return (gauss - log_jacobian).sum(-1);
}

torch::Tensor SquashedGaussianEntropy(const torch::Tensor& mean, const torch::Tensor& log_std) {
  // Gauss-Hermite nodes t_i >= 0 and weights w_i (numpy.polynomial.hermite.hermgauss(16), symmetric):
  // E f(mean + std X), X ~ N(0, 1), = pi^(-1/2) sum_i w_i f(mean + sqrt(2) std t_i).
  static constexpr double kNode[8] = {0.27348104613815244, 0.8229514491446559, 1.3802585391988809,
                                      1.9517879909162539,  2.5462021578474814, 3.176999161979956,
                                      3.869447904860123,   4.688738939305819};
  static constexpr double kWeight[8] = {0.5079294790166137,    0.2806474585285337,     0.08381004139898583,
                                        0.012880311535509989,  0.0009322840086241807,  2.7118600925378892e-05,
                                        2.3209808448652032e-07, 2.6548074740111673e-10};
  constexpr double kInvSqrtPi = 0.5641895835477563, kSqrt2 = 1.4142135623730951;
  const torch::Tensor spread = kSqrt2 * torch::exp(log_std);  // [K]
  const auto log_jacobian = [](const torch::Tensor& u) { return 2.0 * (kLog2 - u - torch::softplus(-2.0 * u)); };
  torch::Tensor expected = torch::zeros_like(mean);
  for (int i = 0; i < 8; ++i) {
    const torch::Tensor d = kNode[i] * spread;
    expected = expected + (kWeight[i] * kInvSqrtPi) * (log_jacobian(mean + d) + log_jacobian(mean - d));
  }
  return (0.5 + 0.5 * kLog2Pi + log_std + expected).sum(-1);
}

void ComputeGae(const GaeInput& in, double gamma, double lambda, std::vector<float>* advantage,
                std::vector<float>* ret) {
  const int T = in.T, M = in.M, E = in.E;
  UAVP_CHECK(T > 0 && M > 0 && E > 0 && M % E == 0);
  const size_t n = static_cast<size_t>(T) * M;
  UAVP_CHECK(in.reward.size() == n && in.value.size() == n && in.boot_value.size() == n && in.alive_next.size() == n);
  UAVP_CHECK(in.terminated.size() == static_cast<size_t>(T) * E && in.truncated.size() == static_cast<size_t>(T) * E);
  const int per_env = M / E;
  advantage->assign(n, 0.0f);
  ret->assign(n, 0.0f);
  std::vector<double> next_adv(static_cast<size_t>(M), 0.0);
  for (int t = T - 1; t >= 0; --t) {
    for (int m = 0; m < M; ++m) {
      const size_t k = static_cast<size_t>(t) * M + m, e = static_cast<size_t>(t) * E + m / per_env;
      const bool trunc = in.truncated[e] > 0.5f && in.terminated[e] < 0.5f;
      const double cont = (in.terminated[e] > 0.5f ? 0.0 : 1.0) * in.alive_next[k];
      const double v_next = (trunc || t == T - 1) ? in.boot_value[k] : in.value[k + M];
      const double delta = in.reward[k] + gamma * cont * v_next - in.value[k];
      const double chain = (trunc || t == T - 1) ? 0.0 : cont;
      const double a = delta + gamma * lambda * chain * next_adv[static_cast<size_t>(m)];
      next_adv[static_cast<size_t>(m)] = a;
      (*advantage)[k] = static_cast<float>(a);
      (*ret)[k] = static_cast<float>(a + in.value[k]);
    }
  }
}

void ValueNormalizer::Update(double batch_mean, double batch_mean_sq) {
  mean_ = beta_ * mean_ + (1 - beta_) * batch_mean;
  mean_sq_ = beta_ * mean_sq_ + (1 - beta_) * batch_mean_sq;
  debias_ = beta_ * debias_ + (1 - beta_);
}

double ValueNormalizer::mean() const { return mean_ / std::max(debias_, 1e-5); }

double ValueNormalizer::stddev() const {
  const double m = mean(), sq = mean_sq_ / std::max(debias_, 1e-5);
  return std::sqrt(std::max(sq - m * m, 1e-2));
}

void ValueNormalizer::set_state(const std::vector<double>& s) {
  UAVP_CHECK_EQ(s.size(), size_t{3});
  mean_ = s[0], mean_sq_ = s[1], debias_ = s[2];
}

namespace {

// Mean of x over the entries where mask is 1.
torch::Tensor MaskedMean(const torch::Tensor& x, const torch::Tensor& mask) {
  return (x * mask).sum() / mask.sum().clamp_min(1.0);
}

// 0.5 e^2 within delta, linear beyond (delta <= 0: 0.5 e^2 everywhere).
torch::Tensor Huber(const torch::Tensor& e, double delta) {
  if (delta <= 0) return 0.5 * e * e;
  const torch::Tensor a = e.abs();
  return torch::where(a <= delta, 0.5 * e * e, delta * (a - 0.5 * delta));
}

// The state-independent log std of the Gaussian, as a module (saved, optimized with the actor).
class LogStdImpl : public torch::nn::Module {
 public:
  explicit LogStdImpl(double init) { log_std = register_parameter("log_std", torch::full({env::kActionDim}, init)); }
  torch::Tensor log_std;
};
TORCH_MODULE(LogStd);

// One rollout of num_envs envs x rollout_steps VecEnv steps, row-major [T, B, ...]. msgs/mask only when the
// policy acted on held messages (a channel that is not perfect).
struct Rollout {
  int T = 0, B = 0, N = 0, D = 0, L = 0;
  int t = 0;               // steps stored
  bool with_msgs = false;  // this rollout acted on messages
  std::vector<float> obs, u, logp, vnorm, boot_norm, rew, alive_next, term, trunc, msgs, mask;

  void Allocate(int T_, int B_, int N_, int D_, int L_) {
    T = T_, B = B_, N = N_, D = D_, L = L_;
    const size_t S = static_cast<size_t>(T) * B, A = S * N;
    obs.assign(A * D, 0);
    u.assign(A * env::kActionDim, 0);
    logp.assign(A, 0);
    vnorm.assign(A, 0);
    boot_norm.assign(A, 0);
    rew.assign(A, 0);
    alive_next.assign(A, 0);
    term.assign(S, 0);
    trunc.assign(S, 0);
    msgs.clear();
    mask.clear();
  }
  void AllocateMsgs() {
    const size_t A = static_cast<size_t>(T) * B * N;
    msgs.assign(A * N * L, 0);
    mask.assign(A * N, 0);
  }
  // The fields with their per-step sizes, in one place for Save and Load.
  std::vector<std::pair<const char*, std::vector<float>*>> Fields() {
    std::vector<std::pair<const char*, std::vector<float>*>> f{
        {"obs", &obs},   {"u", &u},     {"logp", &logp},   {"vnorm", &vnorm},          {"boot_norm", &boot_norm},
        {"rew", &rew},   {"alive_next", &alive_next},    {"term", &term}, {"trunc", &trunc}};
    if (with_msgs) {
      f.emplace_back("msgs", &msgs);
      f.emplace_back("mask", &mask);
    }
    return f;
  }
};

// A rollout as tensors over its S = T * B env steps, ready for minibatches.
struct RolloutBatch {
  torch::Tensor obs;       // [S, N, D]
  torch::Tensor u;         // [S, N, 3] pre-squash samples
  torch::Tensor logp_old;  // [S, N]
  torch::Tensor vnorm_old; // [S, N] the critic's (normalized) predictions when acting
  torch::Tensor ret;       // [S, N] GAE returns (unnormalized)
  torch::Tensor adv;       // [S, N] advantages, normalized over the live agents of the rollout
  torch::Tensor alive;     // [S, N] 1 = the agent was active when acting (the losses' mask)
  torch::Tensor msgs, mask;  // [S, N, N, L], [S, N, N] or undefined
  RolloutBatch Select(const torch::Tensor& idx) const {
    return Map([&idx](const torch::Tensor& x) { return x.index_select(0, idx); });
  }
  // Env steps [lo, hi) (views).
  RolloutBatch Slice(int64_t lo, int64_t hi) const {
    return Map([lo, hi](const torch::Tensor& x) { return x.narrow(0, lo, hi - lo); });
  }
  // f applied to every defined field (undefined ones stay undefined).
  template <class F>
  RolloutBatch Map(const F& f) const {
    const auto g = [&f](const torch::Tensor& x) { return x.defined() ? f(x) : torch::Tensor(); };
    RolloutBatch b;
    b.obs = g(obs), b.u = g(u), b.logp_old = g(logp_old), b.vnorm_old = g(vnorm_old), b.ret = g(ret);
    b.adv = g(adv), b.alive = g(alive), b.msgs = g(msgs), b.mask = g(mask);
    return b;
  }
};

// What one minibatch update measured (learner.csv, docs/design.md "MAPPO"), before its gradient step.
struct PpoStepStats {
  double policy_loss = 0;  // the clipped surrogate's loss (no entropy term)
  double value_loss = 0;   // value_coef x the (clipped) Huber loss on normalized targets
  double approx_kl = 0;    // E[(r - 1) - log r], r the probability ratio (Schulman's estimator of KL(old || new))
  double clip_frac = 0;    // share of live agents' samples with |r - 1| > clip
};

class PpoUpdater {
 public:
  virtual ~PpoUpdater() = default;
  // One minibatch update of the actor (unless !train_actor: ppo.value_warmup_episodes) and the critic; throws
  // NonFiniteLoss (before changing anything) naming step.
  virtual PpoStepStats Step(const RolloutBatch& b, double lr_factor, int64_t step, bool train_actor) = 0;
};

// Statistics of a rollout, measured when its update is prepared (before any step).
struct RolloutStats {
  double explained_variance = 0;  // 1 - Var[ret - V] / Var[ret] over live agents (V: the acting-time prediction)
  double mean_return = 0;         // mean GAE return of the live agents
  std::array<double, env::kActionDim> std{};  // exp(log_std) per action component
  double entropy = 0;             // per agent, pre-squash Gaussian entropy (nats)
};

// The epochs x minibatches of one rollout; the permutations are drawn when it is prepared.
class PpoUpdateWork : public UpdateWork {
 public:
  PpoUpdateWork(PpoUpdater* learner, RolloutBatch data, std::vector<torch::Tensor> minibatches, double lr_factor,
                int64_t first_step, const RolloutStats& rollout, double target_kl, bool train_actor)
      : learner_(learner), data_(std::move(data)), minibatches_(std::move(minibatches)), lr_factor_(lr_factor),
        first_step_(first_step), rollout_(rollout), target_kl_(target_kl), train_actor_(train_actor) {}
  void Run() override {
    for (const torch::Tensor& idx : minibatches_) {
      const PpoStepStats s =
          learner_->Step(data_.Select(idx), lr_factor_, first_step_ + static_cast<int64_t>(done_), train_actor_);
      sum_.policy_loss += s.policy_loss, sum_.value_loss += s.value_loss;
      sum_.approx_kl += s.approx_kl, sum_.clip_frac += s.clip_frac;
      last_kl_ = s.approx_kl;
      ++done_;
      if (target_kl_ > 0 && s.approx_kl > 1.5 * target_kl_) break;  // ppo.target_kl: the rest skipped
    }
  }
  UpdateCounts scheduled() const override { return Counts(minibatches_.size()); }
  UpdateCounts applied() const override { return Counts(done_); }
  // Means over the minibatch steps applied, the last one's KL (how far the final epoch moved, or the step that
  // stopped the update: ppo.target_kl), the share of the scheduled steps applied, and the rollout's own.
  std::vector<std::pair<std::string, double>> diagnostics() const override {
    const double n = std::max<double>(1.0, static_cast<double>(done_));
    std::vector<std::pair<std::string, double>> d = {
        {"policy_loss", sum_.policy_loss / n},
        {"value_loss", sum_.value_loss / n},
        {"approx_kl", sum_.approx_kl / n},
        {"approx_kl_last", last_kl_},
        {"clip_frac", sum_.clip_frac / n},
        {"entropy", rollout_.entropy},
        {"std_heading", rollout_.std[env::kActionHeadingOffset]},
        {"std_climb", rollout_.std[env::kActionFlightPathAngle]},
        {"std_speed", rollout_.std[env::kActionSpeed]},
        {"explained_variance", rollout_.explained_variance},
        {"mean_return", rollout_.mean_return}};
    if (target_kl_ > 0)  // a column of its own config only (the default logs keep their header)
      d.push_back({"steps_applied", static_cast<double>(done_) / std::max<double>(1.0, double(minibatches_.size()))});
    return d;
  }

 private:
  static UpdateCounts Counts(size_t n) { return {static_cast<int64_t>(n), static_cast<int64_t>(n)}; }
  PpoUpdater* learner_;
  RolloutBatch data_;
  std::vector<torch::Tensor> minibatches_;  // int64 indices into the rollout's env steps
  double lr_factor_;
  int64_t first_step_;
  RolloutStats rollout_;
  double target_kl_;
  bool train_actor_;
  PpoStepStats sum_;
  double last_kl_ = 0;
  size_t done_ = 0;
};

// MAPPO over actor ActorT (nn::SharedMlpActor or nn::BrnnActor; both have ForwardRaw, the pre-tanh mean).
template <class ActorT>
class MappoLearner : public Learner, public PpoUpdater {
 public:
  static constexpr bool kComm = std::is_same_v<ActorT, nn::BrnnActor>;

  MappoLearner(const TrainConfig& cfg, int num_pursuers, int num_evaders, ActorT actor, ActorT actor_acting,
               Rng& init_rng, const LearnerSeeds& seeds)
      : cfg_(cfg),
        N_(num_pursuers),
        D_(env::ObservationDim(num_pursuers, num_evaders)),
        L_(env::LocalObservationDim(num_evaders)),
        actor_(std::move(actor)),
        actor_acting_(std::move(actor_acting)),
        critic_(nn::TeamValue(num_pursuers, D_, cfg.net)),
        log_std_(LogStd(cfg.ppo.init_log_std)),
        actor_opt_(ActorParameters(), torch::optim::AdamOptions(cfg.lr_actor).eps(kAdamEps)),
        critic_opt_(critic_->parameters(), torch::optim::AdamOptions(cfg.lr_critic).eps(kAdamEps)),
        noise_rng_(seeds.noise),
        batch_rng_(seeds.replay) {
    nn::InitParameters(*actor_, init_rng);
    nn::InitParameters(*critic_, init_rng);
    for (auto& p : actor_acting_->parameters()) p.set_requires_grad(false);
    SyncActing();
    rollout_.Allocate(cfg.ppo.rollout_steps, cfg.num_envs, N_, D_, L_);
  }

  std::string algo() const override { return cfg_.algo; }

  using Learner::Act;
  ActOutput Act(const torch::Tensor& obs, const TrainClock&, bool explore) override {
    if (explore) PrefetchValues(obs);
    torch::NoGradGuard no_grad;
    return Sample(actor_acting_->ForwardRaw(obs), explore);
  }

  bool ActsOnMessages() const override { return kComm; }
  ActOutput ActOnMessages(const torch::Tensor& msgs, const torch::Tensor& mask, const TrainClock& clock,
                          bool explore) override {
    if constexpr (kComm) {
      torch::NoGradGuard no_grad;
      ActOutput out = Sample(actor_acting_->ForwardDecentralizedRaw(msgs, mask), explore);
      if (explore) {
        out.msgs = msgs.contiguous().clone();
        out.mask = mask.contiguous().clone();
      }
      return out;
    } else {
      return Learner::ActOnMessages(msgs, mask, clock, explore);
    }
  }

  void Observe(const Transitions& t) override {
    Rollout& r = rollout_;
    UAVP_CHECK_EQ(t.n, r.B);
    UAVP_CHECK(r.t < r.T);
    if (t.acted == nullptr || !t.acted->pre_squash.defined() || !t.acted->log_prob.defined())
      throw std::logic_error(cfg_.algo + ": Observe needs the ActOutput of an exploring Act");
    if (r.t == 0) {
      r.with_msgs = t.acted->msgs.defined();
      if (r.with_msgs && r.msgs.empty()) r.AllocateMsgs();
    }
    UAVP_CHECK(r.with_msgs == t.acted->msgs.defined());  // one way of acting per rollout
    const size_t B = static_cast<size_t>(r.B), N = static_cast<size_t>(N_), D = static_cast<size_t>(D_);
    const size_t step = static_cast<size_t>(r.t), A = B * N;
    std::memcpy(r.obs.data() + step * A * D, t.obs, A * D * sizeof(float));
    CopyTensor(t.acted->pre_squash, r.u.data() + step * A * env::kActionDim, A * env::kActionDim);
    CopyTensor(t.acted->log_prob, r.logp.data() + step * A, A);
    std::memcpy(r.rew.data() + step * A, t.rew, A * sizeof(float));
    bool any_trunc = false;
    for (size_t b = 0; b < B; ++b) {
      r.term[step * B + b] = t.terminated[b];
      r.trunc[step * B + b] = t.truncated[b] ? 1.0f : 0.0f;
      if (b < hold_left_.size() && (t.truncated[b] || t.terminated[b] > 0.5f)) hold_left_[b] = 0;  // new episode
      any_trunc = any_trunc || (t.truncated[b] && t.terminated[b] < 0.5f);
      for (size_t i = 0; i < N; ++i) {
        r.alive_next[step * A + b * N + i] = t.next_obs[(b * N + i) * D + kAliveFeature] > 0.5f ? 1.0f : 0.0f;
      }
    }
    if (r.with_msgs) {
      CopyTensor(t.acted->msgs, r.msgs.data() + step * A * N * r.L, A * N * r.L);
      CopyTensor(t.acted->mask, r.mask.data() + step * A * N, A * N);
    }
    {
      torch::NoGradGuard no_grad;
      const auto as_tensor = [&](const float* p) {
        return torch::from_blob(const_cast<float*>(p), {r.B, N_, D_}, torch::kFloat32);
      };
      torch::Tensor values = TakePrefetchedValues(t.obs);
      if (!values.defined()) values = critic_->forward(as_tensor(t.obs));
      CopyTensor(values, r.vnorm.data() + step * A, A);
      // Bootstrap values: V of a truncated episode's last observation, and of every env's after the last step.
      float* boot = r.boot_norm.data() + step * A;
      std::fill(boot, boot + A, 0.0f);
      const bool last = r.t == r.T - 1;
      if (any_trunc || last) {
        const torch::Tensor v = critic_->forward(as_tensor(t.next_obs)).contiguous();
        const float* pv = v.data_ptr<float>();
        for (size_t b = 0; b < B; ++b) {
          if (last || (t.truncated[b] && t.terminated[b] < 0.5f)) std::copy(pv + b * N, pv + (b + 1) * N, boot + b * N);
        }
      }
    }
    ++r.t;
  }

  bool UpdateDue(const TrainClock&) const override { return rollout_.t == rollout_.T; }

  std::unique_ptr<UpdateWork> PrepareUpdate(const TrainClock& clock) override {
    Rollout& r = rollout_;
    UAVP_CHECK_EQ(r.t, r.T);
    const int T = r.T, B = r.B, N = N_, M = B * N;
    const int64_t S = static_cast<int64_t>(T) * B;
    const size_t A = static_cast<size_t>(T) * M;
    // Values in return units (the critic predicts normalized ones).
    const double vm = cfg_.ppo.value_norm ? norm_.mean() : 0.0, vs = cfg_.ppo.value_norm ? norm_.stddev() : 1.0;
    GaeInput in;
    in.T = T, in.M = M, in.E = B;
    in.reward = r.rew;
    in.alive_next = r.alive_next;
    in.terminated = r.term;
    in.truncated = r.trunc;
    in.value.resize(A);
    in.boot_value.resize(A);
    for (size_t k = 0; k < A; ++k) {
      in.value[k] = static_cast<float>(r.vnorm[k] * vs + vm);
      in.boot_value[k] = static_cast<float>(r.boot_norm[k] * vs + vm);
    }
    std::vector<float> adv, ret;
    ComputeGae(in, cfg_.gamma, cfg_.ppo.gae_lambda, &adv, &ret);
    // The losses' mask: agents active when acting. Advantages normalized over them (MAPPO).
    std::vector<float> alive(A);
    for (size_t k = 0; k < A; ++k) alive[k] = r.obs[k * D_ + kAliveFeature] > 0.5f ? 1.0f : 0.0f;
    double sum = 0, sq = 0, cnt = 0;
    for (size_t k = 0; k < A; ++k) {
      if (alive[k] == 0) continue;
      sum += adv[k], sq += double(adv[k]) * adv[k], cnt += 1;
    }
    const double am = cnt > 0 ? sum / cnt : 0, asd = cnt > 1 ? std::sqrt(std::max(sq / cnt - am * am, 0.0)) : 1.0;
    for (size_t k = 0; k < A; ++k) adv[k] = static_cast<float>((adv[k] - am) / (asd + kAdvantageEps));
    const RolloutStats stats = MeasureRollout(in.value, ret, alive);

    const auto tensor = [](std::vector<float>& v, std::vector<int64_t> shape) {
      return torch::from_blob(v.data(), shape, torch::kFloat32).clone();
    };
    RolloutBatch data;
    data.obs = tensor(r.obs, {S, N, D_});
    data.u = tensor(r.u, {S, N, env::kActionDim});
    data.logp_old = tensor(r.logp, {S, N});
    data.vnorm_old = tensor(r.vnorm, {S, N});
    data.ret = tensor(ret, {S, N});
    data.adv = tensor(adv, {S, N});
    data.alive = tensor(alive, {S, N});
    if (r.with_msgs) {
      data.msgs = tensor(r.msgs, {S, N, N, r.L});
      data.mask = tensor(r.mask, {S, N, N});
    }
    // epochs x minibatches of env steps: a fresh permutation per epoch (Fisher-Yates on the minibatch stream),
    // cut into `minibatches` near-equal parts.
    std::vector<torch::Tensor> mbs;
    std::vector<int64_t> perm(static_cast<size_t>(S));
    const int K = cfg_.ppo.minibatches;
    for (int e = 0; e < cfg_.ppo.epochs; ++e) {
      std::iota(perm.begin(), perm.end(), int64_t{0});
      for (int64_t i = S - 1; i > 0; --i) std::swap(perm[i], perm[batch_rng_.Below(static_cast<uint64_t>(i + 1))]);
      for (int k = 0; k < K; ++k) {
        const int64_t lo = S * k / K, hi = S * (k + 1) / K;
        mbs.push_back(torch::from_blob(perm.data() + lo, {hi - lo}, torch::kInt64).clone());
      }
    }
    r.t = 0;
    // ppo.value_warmup_episodes: decided from the clock when the update is prepared (a resumed run decides alike).
    const bool train_actor = clock.episodes_done >= cfg_.ppo.value_warmup_episodes;
    return std::make_unique<PpoUpdateWork>(this, std::move(data), std::move(mbs), clock.lr_factor,
                                           clock.updates.critic + 1, stats, cfg_.ppo.target_kl, train_actor);
  }

  RolloutStats MeasureRollout(const std::vector<float>& value, const std::vector<float>& ret,
                              const std::vector<float>& alive) const {
    RolloutStats s;
    double n = 0, sr = 0, srr = 0, se = 0, see = 0;
    for (size_t k = 0; k < ret.size(); ++k) {
      if (alive[k] == 0) continue;
      const double r = ret[k], e = r - value[k];
      n += 1, sr += r, srr += r * r, se += e, see += e * e;
    }
    if (n > 0) {
      s.mean_return = sr / n;
      const double var_r = srr / n - s.mean_return * s.mean_return, var_e = see / n - (se / n) * (se / n);
      s.explained_variance = var_r > 1e-12 ? 1.0 - var_e / var_r : 0.0;
    }
    torch::NoGradGuard no_grad;
    const torch::Tensor ls = EffectiveLogStd().detach().to(torch::kFloat64).contiguous();
    for (int a = 0; a < env::kActionDim; ++a) {
      s.std[static_cast<size_t>(a)] = std::exp(ls[a].item<double>());
      s.entropy += 0.5 + 0.5 * kLog2Pi + ls[a].item<double>();
    }
    return s;
  }

  PpoStepStats Step(const RolloutBatch& b, double lr_factor, int64_t step, bool train_actor) override {
    SetLearningRate(actor_opt_, cfg_.lr_actor * lr_factor);
    SetLearningRate(critic_opt_, cfg_.lr_critic * lr_factor);
    if (!train_actor) return ValueOnlyStep(b, step);
    const int parts = static_cast<int>(std::min<int64_t>(cfg_.ppo.batch_parts, b.obs.size(0)));
    if (parts > 1) return StepInParts(b, parts, step);
    // The actor's and the critic's losses share no parameters and no randomness: with two update threads each
    // is built, differentiated and stepped on its own thread (one compute thread each), the same operations on
    // the same tensors as one after the other — results do not depend on the thread count. Both losses are
    // checked before either network changes.
    PpoStepStats stats;
    torch::Tensor actor_loss, value_loss;
    ValueNormalizer norm = norm_;
    RunPair([&] { actor_loss = ActorLoss(b, &stats); }, [&] { value_loss = ValueLoss(b, &norm); });
    CheckFiniteLoss(actor_loss, "actor", step);
    CheckFiniteLoss(value_loss, "value", step);
    stats.value_loss = value_loss.item<double>();
    norm_ = norm;
    RunPair(
        [&] {
          actor_opt_.zero_grad();
          actor_loss.backward();
          if (cfg_.grad_clip > 0) torch::nn::utils::clip_grad_norm_(ActorParameters(), cfg_.grad_clip);
          actor_opt_.step();
        },
        [&] { StepCritic(value_loss); });
    return stats;
  }

  // ppo.value_warmup_episodes: the critic's step alone (the whole minibatch: no second half to share it with);
  // the actor, its std and its optimizer state untouched. The statistics of the policy are zeros.
  PpoStepStats ValueOnlyStep(const RolloutBatch& b, int64_t step) {
    PpoStepStats stats;
    ValueNormalizer norm = norm_;
    const torch::Tensor value_loss = ValueLoss(b, &norm);
    CheckFiniteLoss(value_loss, "value", step);
    stats.value_loss = value_loss.item<double>();
    norm_ = norm;
    StepCritic(value_loss);
    return stats;
  }

  // The value function's gradient step on its (checked) loss: backward, clip, Adam.
  void StepCritic(const torch::Tensor& value_loss) {
    critic_opt_.zero_grad();
    value_loss.backward();
    if (cfg_.grad_clip > 0) torch::nn::utils::clip_grad_norm_(critic_->parameters(), cfg_.grad_clip);
    critic_opt_.step();
  }

  // ppo.batch_parts > 1: the minibatch cut into `n_parts` contiguous parts; each part's share of the losses
  // (its masked sums over the whole minibatch's live count, the entropy bonus in part 0) is built and
  // differentiated on its own with torch::autograd::grad (two parts at a time on the update pool, one compute
  // thread each), the gradients summed in part order into .grad, then clipped and stepped. Same operations
  // whatever the thread count; the value normalizer takes the whole minibatch's returns first, as unsharded.
  PpoStepStats StepInParts(const RolloutBatch& b, int n_parts, int64_t step) {
    const PpoConfig& p = cfg_.ppo;
    ValueNormalizer norm = norm_;
    torch::Tensor count;
    {
      torch::NoGradGuard no_grad;
      count = b.alive.sum().clamp_min(1.0);
      if (p.value_norm) UpdateNormalizer(b, &norm);
    }
    const std::vector<torch::Tensor> actor_params = ActorParameters(), critic_params = critic_->parameters();
    struct Part {
      std::vector<torch::Tensor> actor_grads, critic_grads;
      double policy_loss = 0, value_loss = 0, actor_loss = 0, approx_kl = 0, clip_frac = 0;
    };
    std::vector<Part> parts(static_cast<size_t>(n_parts));
    const int64_t M = b.obs.size(0);
    auto run = [&](int k) {
      const int64_t lo = M * k / n_parts, hi = M * (k + 1) / n_parts;
      const RolloutBatch s = b.Slice(lo, hi);
      Part& part = parts[static_cast<size_t>(k)];
      const torch::Tensor log_std = EffectiveLogStd();
      const Surrogate sg = ClippedSurrogate(s, log_std);
      const torch::Tensor &logp = sg.logp, &ratio = sg.ratio;
      const torch::Tensor policy_loss = -(sg.surr * s.alive).sum() / count;
      torch::Tensor actor_loss = policy_loss;
      if (p.entropy == "squashed") {  // per sample: each part its share of the masked mean
        actor_loss = actor_loss - p.entropy_coef * (SquashedGaussianEntropy(sg.mean, log_std) * s.alive).sum() / count;
      } else if (k == 0) {  // the pre-squash Gaussian's: one term for the minibatch
        actor_loss = actor_loss - p.entropy_coef * (0.5 + 0.5 * kLog2Pi + log_std).sum();
      }
      const torch::Tensor value_loss = p.value_coef * (ValueError(s, norm) * s.alive).sum() / count;
      {
        torch::NoGradGuard no_grad;
        const torch::Tensor log_ratio = logp - s.logp_old;
        part.policy_loss = policy_loss.item<double>();
        part.actor_loss = actor_loss.item<double>();
        part.value_loss = value_loss.item<double>();
        part.approx_kl = ((torch::exp(log_ratio) - 1.0 - log_ratio) * s.alive).sum().item<double>();
        part.clip_frac = ((((ratio - 1.0).abs() > p.clip).to(torch::kFloat32)) * s.alive).sum().item<double>();
      }
      part.actor_grads = torch::autograd::grad({actor_loss}, actor_params, {}, false, false, /*allow_unused=*/true);
      part.critic_grads = torch::autograd::grad({value_loss}, critic_params, {}, false, false, true);
    };
    RunTasks(n_parts, run);
    PpoStepStats stats;
    double actor_loss = 0;
    const double cnt = count.item<double>();
    for (const Part& part : parts) {
      actor_loss += part.actor_loss, stats.value_loss += part.value_loss, stats.policy_loss += part.policy_loss;
      stats.approx_kl += part.approx_kl / cnt, stats.clip_frac += part.clip_frac / cnt;
    }
    CheckFiniteLoss(torch::tensor(actor_loss, torch::kFloat64), "actor", step);
    CheckFiniteLoss(torch::tensor(stats.value_loss, torch::kFloat64), "value", step);
    norm_ = norm;
    const auto set_grads = [&parts](const std::vector<torch::Tensor>& params, bool actor) {
      for (size_t i = 0; i < params.size(); ++i) {
        torch::Tensor g;
        for (const Part& part : parts) {
          const torch::Tensor& gi = (actor ? part.actor_grads : part.critic_grads)[i];
          if (!gi.defined()) continue;
          g = g.defined() ? g + gi : gi.clone();
        }
        torch::Tensor param = params[i];
        param.mutable_grad() = g.defined() ? g : torch::zeros_like(param);
      }
    };
    RunPair(
        [&] {
          set_grads(actor_params, true);
          if (cfg_.grad_clip > 0) torch::nn::utils::clip_grad_norm_(actor_params, cfg_.grad_clip);
          actor_opt_.step();
        },
        [&] {
          set_grads(critic_params, false);
          if (cfg_.grad_clip > 0) torch::nn::utils::clip_grad_norm_(critic_params, cfg_.grad_clip);
          critic_opt_.step();
        });
    return stats;
  }

  // PPO's clipped surrogate on a (part of a) minibatch, with the new log-probabilities and ratios: [mb, N].
  struct Surrogate {
    torch::Tensor logp, ratio, surr, mean;  // mean: the actor's pre-squash mean [mb, N, K]
  };
  Surrogate ClippedSurrogate(const RolloutBatch& b, const torch::Tensor& log_std) {
    const double clip = cfg_.ppo.clip;
    Surrogate sg;
    sg.mean = ActorMean(b);
    sg.logp = SquashedGaussianLogProb(b.u, sg.mean, log_std);
    sg.ratio = torch::exp(sg.logp - b.logp_old);
    sg.surr = torch::min(sg.ratio * b.adv, torch::clamp(sg.ratio, 1.0 - clip, 1.0 + clip) * b.adv);
    return sg;
  }

  // The pre-squash mean of the actor on a (part of a) minibatch.
  torch::Tensor ActorMean(const RolloutBatch& b) {
    if constexpr (kComm) {
      return b.msgs.defined() ? actor_->ForwardDecentralizedRaw(b.msgs, b.mask) : actor_->ForwardRaw(b.obs);
    } else {
      return actor_->ForwardRaw(b.obs);
    }
  }

  // The critic's per-agent (clipped) Huber error on targets normalized by `norm`, before the mask.
  torch::Tensor ValueError(const RolloutBatch& b, const ValueNormalizer& norm) {
    const PpoConfig& p = cfg_.ppo;
    const torch::Tensor target = p.value_norm ? (b.ret - norm.mean()) / norm.stddev() : b.ret;
    const torch::Tensor v = critic_->forward(b.obs);  // [mb, N]
    torch::Tensor err = Huber(target - v, p.huber_delta);
    if (p.clip_value) {
      const torch::Tensor v_clipped = b.vnorm_old + torch::clamp(v - b.vnorm_old, -p.clip, p.clip);
      err = torch::max(err, Huber(target - v_clipped, p.huber_delta));
    }
    return err;
  }

  void SetUpdateThreads(int threads) override {
    update_pool_ = threads >= 2 ? std::make_unique<ThreadPool>(2) : nullptr;
    // The worker watches for the next step's forward for about one rollout step (16 envs: 100-200 us).
    constexpr int kValueSpinUs = 250;
    value_worker_ =
        threads >= 2 ? std::make_unique<AsyncWorker>([] { nn::SetComputeThreadsHere(1); }, kValueSpinUs) : nullptr;
  }

  // The rollout's critic values on the second thread: an exploring Act starts the team value of the
  // observations it acts on, so that the forward runs while the caller computes the actions and steps the
  // envs; Observe takes it (TakePrefetchedValues) instead of computing it. The same forward on a thread
  // with one compute thread, as the caller's, so the values are the same bits (MappoTest's thread-count test).
  void PrefetchValues(const torch::Tensor& obs) {
    if (!value_worker_) return;
    TakePrefetchedValues(nullptr);  // an Act without its Observe: drop that one
    prefetch_obs_ = obs.contiguous().clone();
    value_worker_->Submit([this] {
      torch::NoGradGuard no_grad;
      prefetch_values_ = critic_->forward(prefetch_obs_).contiguous();
    });
    prefetch_pending_ = true;
  }
  // The prefetched values if they are of `obs` (the rollout's B x N x D floats), else undefined.
  torch::Tensor TakePrefetchedValues(const float* obs) {
    if (!prefetch_pending_) return {};
    prefetch_pending_ = false;
    value_worker_->Wait();
    torch::Tensor v = std::move(prefetch_values_);
    prefetch_values_ = torch::Tensor();
    if (obs == nullptr || prefetch_obs_.numel() != static_cast<int64_t>(rollout_.B) * N_ * D_ ||
        std::memcmp(prefetch_obs_.data_ptr<float>(), obs, prefetch_obs_.numel() * sizeof(float)) != 0)
      return {};
    return v;
  }

  // Actor: clipped surrogate on the stored pre-squash samples, minus the entropy bonus. The squashing's
  // Jacobian depends on u only, so it cancels in the ratio; log-probs include it anyway (SquashedGaussianLogProb).
  torch::Tensor ActorLoss(const RolloutBatch& b, PpoStepStats* stats) {
    const PpoConfig& p = cfg_.ppo;
    const torch::Tensor log_std = EffectiveLogStd();
    const Surrogate sg = ClippedSurrogate(b, log_std);
    const torch::Tensor &logp = sg.logp, &ratio = sg.ratio, &surr = sg.surr;
    // Per agent: the squashed action's (mean over the live agents) or the pre-squash Gaussian's.
    const torch::Tensor entropy = p.entropy == "squashed" ? MaskedMean(SquashedGaussianEntropy(sg.mean, log_std), b.alive)
                                                          : (0.5 + 0.5 * kLog2Pi + log_std).sum();
    const torch::Tensor policy_loss = -MaskedMean(surr, b.alive);
    {
      torch::NoGradGuard no_grad;
      const torch::Tensor log_ratio = logp - b.logp_old;
      stats->policy_loss = policy_loss.item<double>();
      stats->approx_kl = MaskedMean(torch::exp(log_ratio) - 1.0 - log_ratio, b.alive).item<double>();
      stats->clip_frac = MaskedMean(((ratio - 1.0).abs() > p.clip).to(torch::kFloat32), b.alive).item<double>();
    }
    return policy_loss - p.entropy_coef * entropy;
  }

  // Critic: normalized targets (the normalizer first takes this minibatch's returns, as in MAPPO; `norm` is a
  // copy the caller keeps only if the step goes ahead), clipped Huber loss around the acting-time prediction.
  torch::Tensor ValueLoss(const RolloutBatch& b, ValueNormalizer* norm) {
    if (cfg_.ppo.value_norm) UpdateNormalizer(b, norm);
    return cfg_.ppo.value_coef * MaskedMean(ValueError(b, *norm), b.alive);
  }

  // The value normalizer takes a minibatch's returns (of its live agents).
  static void UpdateNormalizer(const RolloutBatch& b, ValueNormalizer* norm) {
    const double cnt = std::max(b.alive.sum().item<double>(), 1.0);
    norm->Update((b.ret * b.alive).sum().item<double>() / cnt, (b.ret * b.ret * b.alive).sum().item<double>() / cnt);
  }

  // fn(0), ..., fn(n - 1) in order, or two at a time on the update pool (nn::RunUpdateTasks).
  void RunTasks(int n, const std::function<void(int)>& fn) { nn::RunUpdateTasks(n, fn, update_pool_.get()); }
  // a() then b(), or both at once on the update pool.
  void RunPair(const std::function<void()>& a, const std::function<void()>& b) {
    RunTasks(2, [&](int task) { task == 0 ? a() : b(); });
  }

  void SyncActing() override {
    nn::HardUpdate(*actor_acting_, *actor_);
    torch::NoGradGuard no_grad;
    acting_log_std_ = EffectiveLogStd().detach().clone();
  }

  torch::nn::Module& actor() override { return *actor_; }

  // The log std acted and learned with: the parameter, clamped to [ppo.log_std_min, ppo.log_std_max] unless
  // those are the defaults (then no op at all, so unbounded runs are unchanged bit for bit).
  torch::Tensor EffectiveLogStd() const {
    const PpoConfig& p = cfg_.ppo;
    const PpoConfig d;
    if (p.log_std_min == d.log_std_min && p.log_std_max == d.log_std_max) return log_std_->log_std;
    return torch::clamp(log_std_->log_std, p.log_std_min, p.log_std_max);
  }

  // Root keys: mappo (networks, optimizers, value normalizer), rollout (the partial rollout), rng_noise
  // (sampling), rng_minibatch (minibatch permutations).
  void Save(torch::serialize::OutputArchive& checkpoint) const override {
    torch::serialize::OutputArchive a, actor, acting, critic, log_std, aopt, copt, ro;
    actor_->save(actor);
    actor_acting_->save(acting);
    critic_->save(critic);
    log_std_->save(log_std);
    actor_opt_.save(aopt);
    critic_opt_.save(copt);
    a.write("actor", actor);
    a.write("actor_acting", acting);
    a.write("critic", critic);
    a.write("log_std", log_std);
    a.write("acting_log_std", acting_log_std_);
    a.write("actor_opt", aopt);
    a.write("critic_opt", copt);
    std::vector<double> ns = norm_.state();
    a.write("value_norm", torch::from_blob(ns.data(), {3}, torch::kFloat64).clone());
    checkpoint.write("mappo", a);
    Rollout& r = const_cast<Rollout&>(rollout_);  // Fields() hands out pointers; nothing is changed
    ro.write("shape", torch::tensor({int64_t{r.T}, int64_t{r.B}, int64_t{r.N}, int64_t{r.D}, int64_t{r.L}}));
    ro.write("t", torch::tensor({int64_t{r.t}, int64_t{r.with_msgs ? 1 : 0}}));
    for (auto& [name, v] : r.Fields()) {
      const int64_t per_step = static_cast<int64_t>(v->size()) / r.T;
      ro.write(name, torch::from_blob(v->data(), {r.t * per_step}, torch::kFloat32).clone());
    }
    checkpoint.write("rollout", ro);
    checkpoint.write("rng_noise", RngToTensor(noise_rng_));
    checkpoint.write("rng_minibatch", RngToTensor(batch_rng_));
    if (cfg_.ppo.noise_hold > 1) {  // the held draws (absent before the first exploring Act: none held)
      torch::serialize::OutputArchive held;
      held.write("eps", torch::from_blob(const_cast<float*>(held_eps_.data()), {int64_t(held_eps_.size())},
                                         torch::kFloat32).clone());
      std::vector<int64_t> left(hold_left_.begin(), hold_left_.end());
      held.write("left", torch::from_blob(left.data(), {int64_t(left.size())}, torch::kInt64).clone());
      checkpoint.write("noise_hold", held);
    }
  }

  void Load(torch::serialize::InputArchive& checkpoint, const std::string& what) override {
    torch::serialize::InputArchive a, actor, acting, critic, log_std, aopt, copt, ro;
    if (!checkpoint.try_read("mappo", a)) throw InputError(what + ": no mappo state (a checkpoint of another learner)");
    a.read("actor", actor);
    a.read("actor_acting", acting);
    a.read("critic", critic);
    a.read("log_std", log_std);
    a.read("actor_opt", aopt);
    a.read("critic_opt", copt);
    nn::LoadChecked(*actor_, actor);
    nn::LoadChecked(*actor_acting_, acting);
    nn::LoadChecked(*critic_, critic);
    nn::LoadChecked(*log_std_, log_std);
    nn::LoadChecked(actor_opt_, aopt);
    nn::LoadChecked(critic_opt_, copt);
    acting_log_std_ = ReadTensor(a, "acting_log_std");
    if (acting_log_std_.sizes() != log_std_->log_std.sizes() || acting_log_std_.scalar_type() != torch::kFloat32) {
      throw InputError(what + ": mappo acting_log_std: not a float tensor of the actor's " +
                       std::to_string(log_std_->log_std.numel()) + " action dimensions");
    }
    const torch::Tensor ns = ReadTensor(a, "value_norm").to(torch::kFloat64).contiguous();
    if (ns.numel() != 3) throw InputError(what + ": mappo value_norm: expected 3 values");
    norm_.set_state({ns[0].item<double>(), ns[1].item<double>(), ns[2].item<double>()});
    checkpoint.read("rollout", ro);
    const torch::Tensor shape = ReadTensor(ro, "shape").to(torch::kInt64).contiguous();
    Rollout& r = rollout_;
    const std::vector<int64_t> want{r.T, r.B, r.N, r.D, r.L};
    if (shape.numel() != 5 || std::vector<int64_t>(shape.data_ptr<int64_t>(), shape.data_ptr<int64_t>() + 5) != want)
      throw InputError(what + ": mappo rollout: stored for another rollout shape (ppo.rollout_steps, num_envs, team)");
    const torch::Tensor tt = ReadTensor(ro, "t").to(torch::kInt64).contiguous();
    r.t = static_cast<int>(tt[0].item<int64_t>());
    r.with_msgs = tt[1].item<int64_t>() != 0;
    if (r.t < 0 || r.t >= r.T) throw InputError(what + ": mappo rollout: step count out of range");
    if (r.with_msgs && r.msgs.empty()) r.AllocateMsgs();
    for (auto& [name, v] : r.Fields()) {
      const torch::Tensor x = ReadTensor(ro, name).to(torch::kFloat32).contiguous();
      const int64_t n = r.t * (static_cast<int64_t>(v->size()) / r.T);
      if (x.numel() != n) throw InputError(what + ": mappo rollout: '" + name + "' has the wrong size");
      std::copy(x.data_ptr<float>(), x.data_ptr<float>() + n, v->begin());
    }
    RngFromTensor(ReadTensor(checkpoint, "rng_noise"), &noise_rng_);
    RngFromTensor(ReadTensor(checkpoint, "rng_minibatch"), &batch_rng_);
    held_eps_.clear();
    hold_left_.clear();
    if (cfg_.ppo.noise_hold > 1) {
      torch::serialize::InputArchive held;
      if (!checkpoint.try_read("noise_hold", held))
        throw InputError(what + ": no noise_hold state (a checkpoint of a run without ppo.noise_hold)");
      const torch::Tensor e = ReadTensor(held, "eps").to(torch::kFloat32).contiguous();
      const torch::Tensor l = ReadTensor(held, "left").to(torch::kInt64).contiguous();
      const int64_t want = int64_t{r.B} * N_ * env::kActionDim;
      if (!((e.numel() == 0 && l.numel() == 0) || (e.numel() == want && l.numel() == r.B)))
        throw InputError(what + ": mappo noise_hold: " + std::to_string(e.numel()) + " draws and " +
                         std::to_string(l.numel()) + " holds, where this run's " + std::to_string(r.B) + " envs of " +
                         std::to_string(N_) + " pursuers hold " + std::to_string(want) + " and " +
                         std::to_string(r.B) + " (or none)");
      for (int64_t b = 0; b < l.numel(); ++b) {
        const int64_t v = l[b].item<int64_t>();
        if (v < 0 || v >= cfg_.ppo.noise_hold)
          throw InputError(what + ": mappo noise_hold.left[" + std::to_string(b) + "] = " + std::to_string(v) +
                           ": must be in [0, ppo.noise_hold - 1 = " + std::to_string(cfg_.ppo.noise_hold - 1) + "]");
        hold_left_.push_back(static_cast<int>(v));
      }
      held_eps_.assign(e.data_ptr<float>(), e.data_ptr<float>() + e.numel());
    }
  }

 private:
  std::vector<torch::Tensor> ActorParameters() {
    std::vector<torch::Tensor> ps = actor_->parameters();
    ps.push_back(log_std_->log_std);
    return ps;
  }

  static void CopyTensor(const torch::Tensor& x, float* dst, size_t n) {
    const torch::Tensor c = x.to(torch::kFloat32).contiguous();
    UAVP_CHECK_EQ(static_cast<size_t>(c.numel()), n);
    std::memcpy(dst, c.data_ptr<float>(), n * sizeof(float));
  }

  // The policy's action for the pre-squash mean [B, N, 3]: tanh(mean) (deterministic), or a = tanh(u) with
  // u = mean + std * eps, eps from the sampling stream in tensor order, and its log-density.
  ActOutput Sample(const torch::Tensor& mean_in, bool explore) {
    ActOutput out;
    const torch::Tensor mean = mean_in.contiguous();
    if (!explore) {
      out.actions = torch::tanh(mean).contiguous();
      return out;
    }
    std::vector<float> eps(static_cast<size_t>(mean.numel()));
    const int hold = cfg_.ppo.noise_hold;
    if (hold <= 1) {
      for (float& e : eps) e = static_cast<float>(noise_rng_.Normal());
    } else {
      // ppo.noise_hold: env b's draws (its slice of the tensor, in order) redrawn when its hold has run out
      // (or its episode has just started: Observe), else the held ones. The same stream, in env order.
      const size_t B = static_cast<size_t>(mean.size(0)), per_env = eps.size() / B;
      if (held_eps_.size() != eps.size()) {  // first use (or another batch of envs): everything fresh
        held_eps_.assign(eps.size(), 0.0f);
        hold_left_.assign(B, 0);
      }
      for (size_t b = 0; b < B; ++b) {
        float* h = held_eps_.data() + b * per_env;
        if (hold_left_[b] <= 0) {
          for (size_t k = 0; k < per_env; ++k) h[k] = static_cast<float>(noise_rng_.Normal());
          hold_left_[b] = hold;
        }
        --hold_left_[b];
      }
      eps = held_eps_;
    }
    const torch::Tensor u = mean + torch::exp(acting_log_std_) * torch::from_blob(eps.data(), mean.sizes(), torch::kFloat32);
    out.pre_squash = u.contiguous();
    out.actions = torch::tanh(u).contiguous();
    out.log_prob = SquashedGaussianLogProb(u, mean, acting_log_std_).contiguous();
    return out;
  }

  TrainConfig cfg_;
  int N_, D_, L_;
  ActorT actor_;
  ActorT actor_acting_;  // the weights the envs act with; SyncActing copies actor_ into it
  nn::TeamValue critic_;
  LogStd log_std_;
  torch::Tensor acting_log_std_;  // log std the envs act with
  mutable torch::optim::Adam actor_opt_, critic_opt_;  // mutable: Optimizer::save is not const
  ValueNormalizer norm_;
  Rng noise_rng_;  // action sampling
  std::vector<float> held_eps_;  // ppo.noise_hold > 1: each env's held draws [B, N, 3]
  std::vector<int> hold_left_;   // ... and the decisions they are held for yet [B] (0: redraw)
  Rng batch_rng_;  // minibatch permutations
  Rollout rollout_;
  std::unique_ptr<ThreadPool> update_pool_;  // two update threads (SetUpdateThreads), or none
  std::unique_ptr<AsyncWorker> value_worker_;  // the rollout's critic forwards (SetUpdateThreads), or none
  torch::Tensor prefetch_obs_, prefetch_values_;  // PrefetchValues' input and result
  bool prefetch_pending_ = false;
};

// The defaults both methods share: MAPPO's (Yu et al. 2022, the reference implementation's) where they carry
// over, the rollout shape measured on this machine (docs/design.md "MAPPO").
TrainConfig MappoDefaults(const std::string& algo) {
  TrainConfig c;
  c.algo = algo;
  c.lr_actor = 5e-4;
  c.lr_critic = 5e-4;
  c.grad_clip = 10.0;
  c.num_envs = 16;
  // Rollouts of 16 envs x 128 steps, 5 epochs x 4 minibatches: with 3 epochs the fastest to 95 % training
  // success on 3v1_fan of the shapes measured (64 or 128 steps, 16 or 32 envs, 3/5/10 epochs), and with fewer
  // environment steps than 3 epochs (docs/performance.md "MAPPO").
  c.ppo.rollout_steps = 128;
  c.ppo.epochs = 5;
  c.ppo.minibatches = 4;
  c.lr_decay = 1.0;
  c.curriculum.enabled = false;
  return c;
}

// `train` without --config: validation every 500 episodes on 200 fixed episodes, and each minibatch in two
// parts (with train's default --threads 2 on two cores, 1.08-1.10x faster end to end; docs/performance.md
// "MAPPO on both cores") (LearnedMethod::TrainCommandConfig).
TrainConfig TrainCommandDefaults(TrainConfig c) {
  c.validation.every_episodes = 500;
  c.validation.episodes = 200;
  c.ppo.batch_parts = 2;
  // As the replay learners' (LearnedMethod::TrainCommandConfig): with `nearest` the first of several captures
  // takes back the approach reward; on 5v2 MAPPO then stopped at 95 % after 1.2-4.4 M steps (two seeds of five
  // below 95 % held out), with same_target after 0.55-0.64 M (seeds 4-5: 98.4 / 96.8 %; docs/performance.md).
  c.reward.closing = env::ClosingTarget::kSameTarget;
  return c;
}

// `train --algo mappo` also bounds the pre-squash std at 1 (ppo.log_std_max: 0): with the Gaussian's entropy
// bonus 5v2's std otherwise runs to 20-50 (the tanh then flies bang-bang) and one seed of three never passed
// 95 % validation in 20,000 episodes; bounded, five seeds of five stop at 95 % (docs/performance.md, "5v2").
// Runs whose std stays below 1 (every 3v1 run to 99 % measured) are the same bit for bit.
TrainConfig MappoTrainCommandDefaults(TrainConfig c) {
  c = TrainCommandDefaults(std::move(c));
  c.ppo.log_std_max = 0;
  return c;
}

class Mappo : public LearnedMethod {
 public:
  TrainConfig DefaultConfig() const override { return MappoDefaults("mappo"); }
  // On-policy: nothing to overlap; validated selection as for the other learners (and --until-success), the
  // minibatches in two parts, the std bounded at 1.
  TrainConfig TrainCommandConfig() const override { return MappoTrainCommandDefaults(DefaultConfig()); }
  bool OnPolicy() const override { return true; }
  std::unique_ptr<Learner> MakeLearner(const TrainConfig& cfg, int num_pursuers, int num_evaders, Rng& init_rng,
                                       const LearnerSeeds& seeds) const override {
    return MakeMappoLearner(cfg, num_pursuers, num_evaders, init_rng, seeds);
  }
  std::unique_ptr<ActorNetwork> MakeActor(int num_pursuers, int num_evaders, const nn::NetSizes& net) const override {
    return std::make_unique<ActorNetworkOf<nn::SharedMlpActor>>(
        nn::SharedMlpActor(env::ObservationDim(num_pursuers, num_evaders), net));
  }
};

class MappoBrnn : public LearnedMethod {
 public:
  TrainConfig DefaultConfig() const override { return MappoDefaults("mappo_brnn"); }
  TrainConfig TrainCommandConfig() const override { return TrainCommandDefaults(DefaultConfig()); }
  bool OnPolicy() const override { return true; }
  std::unique_ptr<Learner> MakeLearner(const TrainConfig& cfg, int num_pursuers, int num_evaders, Rng& init_rng,
                                       const LearnerSeeds& seeds) const override {
    return MakeMappoBrnnLearner(cfg, num_pursuers, num_evaders, init_rng, seeds);
  }
  std::unique_ptr<ActorNetwork> MakeActor(int, int num_evaders, const nn::NetSizes& net) const override {
    return std::make_unique<ActorNetworkOf<nn::BrnnActor>>(nn::BrnnActor(env::LocalObservationDim(num_evaders), net));
  }
};

const Mappo kMappo{};
const MappoBrnn kMappoBrnn{};

policy::MethodInfo MappoInfo() {
  policy::MethodInfo m;
  m.name = "mappo";
  m.summary = "MAPPO: shared Gaussian MLP actor on each pursuer's observation, centralized value (Yu et al. 2022)";
  m.rank = 120;
  m.team_size_independent = false;
  return m;
}

policy::MethodInfo MappoBrnnInfo() {
  policy::MethodInfo m;
  m.name = "mappo_brnn";
  m.summary = "MAPPO training the BRNN-RL BiGRU communication actor (on-policy, centralized value)";
  m.rank = 130;
  m.team_size_independent = true;
  return m;
}

}  // namespace

std::unique_ptr<Learner> MakeMappoLearner(const TrainConfig& cfg, int num_pursuers, int num_evaders, Rng& init_rng,
                                          const LearnerSeeds& seeds) {
  const int D = env::ObservationDim(num_pursuers, num_evaders);
  return std::make_unique<MappoLearner<nn::SharedMlpActor>>(cfg, num_pursuers, num_evaders,
                                                            nn::SharedMlpActor(D, cfg.net),
                                                            nn::SharedMlpActor(D, cfg.net), init_rng, seeds);
}

std::unique_ptr<Learner> MakeMappoBrnnLearner(const TrainConfig& cfg, int num_pursuers, int num_evaders,
                                              Rng& init_rng, const LearnerSeeds& seeds) {
  const int L = env::LocalObservationDim(num_evaders);
  return std::make_unique<MappoLearner<nn::BrnnActor>>(cfg, num_pursuers, num_evaders, nn::BrnnActor(L, cfg.net),
                                                       nn::BrnnActor(L, cfg.net), init_rng, seeds);
}

}  // namespace uavpursuit::rl

UAVP_REGISTER_LEARNED_METHOD(mappo, uavpursuit::rl::MappoInfo(), uavpursuit::rl::kMappo)
UAVP_REGISTER_LEARNED_METHOD(mappo_brnn, uavpursuit::rl::MappoBrnnInfo(), uavpursuit::rl::kMappoBrnn)
