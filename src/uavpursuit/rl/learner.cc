#include "uavpursuit/rl/learner.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <type_traits>
#include <vector>

#include "uavpursuit/common/error.h"
#include "uavpursuit/common/parallel.h"
#include "uavpursuit/env/pursuit_env.h"
#include "uavpursuit/nn/modules.h"
#include "uavpursuit/nn/threads.h"
#include "uavpursuit/rl/checkpoint.h"
#include "uavpursuit/rl/learned_method.h"

namespace uavpursuit::rl {
double CheckFiniteLoss(const torch::Tensor& loss, const char* what, int64_t step) {
  const double v = loss.item<double>();
  if (!std::isfinite(v)) {
    std::ostringstream os;
    os << what << " loss is " << v << " at update step " << step;
    throw NonFiniteLoss(os.str());
  }
  return v;
}

void SetLearningRate(torch::optim::Adam& opt, double lr) {
  for (auto& g : opt.param_groups()) static_cast<torch::optim::AdamOptions&>(g.options()).lr(lr);
}

namespace {

// Sets requires_grad(false) on a module's parameters for its lifetime, then back to true.
class CriticFrozen {
 public:
  explicit CriticFrozen(torch::nn::Module& m) : params_(m.parameters()) {
    for (auto& p : params_) p.set_requires_grad(false);
  }
  ~CriticFrozen() {
    for (auto& p : params_) p.set_requires_grad(true);
  }
  CriticFrozen(const CriticFrozen&) = delete;
  CriticFrozen& operator=(const CriticFrozen&) = delete;

 private:
  std::vector<torch::Tensor> params_;
};

// Mean of x over the entries where mask is 1 (mask [B, N] of 0/1 floats).
torch::Tensor MaskedMean(const torch::Tensor& x, const torch::Tensor& mask) {
  return (x * mask).sum() / mask.sum().clamp_min(1.0);
}

// Sets the parameters' gradients (undefined = the loss does not reach the parameter: zero). A gradient that
// autograd returned as a view is copied: the optimizers' zero_grad detaches .grad in place, which a view refuses.
void SetGrads(const std::vector<torch::Tensor>& params, const std::vector<torch::Tensor>& grads) {
  for (size_t i = 0; i < params.size(); ++i) {
    torch::Tensor param = params[i];
    const torch::Tensor& g = grads[i];
    param.mutable_grad() = !g.defined() ? torch::zeros_like(param) : g.is_view() ? g.clone() : g;
  }
}

// One block of replay updates (updates_per_step of them), fixed when it is due: batches sampled, phases decided.
class ReplayUpdateWork : public UpdateWork {
 public:
  ReplayUpdateWork(OffPolicyLearner* learner, double lr_factor, int64_t first_step)
      : learner_(learner), lr_factor_(lr_factor), first_step_(first_step) {}
  void Add(Batch batch, bool update_actor) {
    batches_.push_back(std::move(batch));
    actor_.push_back(update_actor ? 1 : 0);
  }
  void Run() override {
    for (size_t u = 0; u < batches_.size(); ++u) {
      const torch::Tensor y = u < targets_.size() ? targets_[u] : torch::Tensor();
      const UpdateStats st =
          learner_->UpdateWithTarget(batches_[u], actor_[u] != 0, lr_factor_, first_step_ + static_cast<int64_t>(u), y);
      if (st.detailed) detailed_ = st;
      ++done_;
    }
  }
  UpdateCounts scheduled() const override { return Counts(batches_.size()); }
  UpdateCounts applied() const override { return Counts(done_); }
  // While `previous` runs: the TD targets of this work's leading updates, when nothing before them can change the
  // target networks — `previous` holds no actor update (critic-only updates leave the targets alone) and
  // neither do this work's updates before them. With actor_delay 2 that is the TD target of every actor update.
  // Same operations on the same networks and batch as in Update, so the same values.
  void RunAhead(const UpdateWork& previous) override {
    const auto* prev = dynamic_cast<const ReplayUpdateWork*>(&previous);
    if (prev == nullptr || prev->learner_ != learner_ || prev->scheduled().actor > 0) return;
    for (size_t u = 0; u < batches_.size(); ++u) {
      targets_.push_back(learner_->TdTargetNow(batches_[u]));
      if (actor_[u] != 0) break;  // its soft updates change the targets of the updates after it
    }
  }
  // One learner.csv row when this work held an update of step k * kReplayStatsEvery: that update's statistics.
  std::vector<std::pair<std::string, double>> diagnostics() const override {
    if (!detailed_.detailed) return {};
    const UpdateStats& d = detailed_;
    const double nan = std::numeric_limits<double>::quiet_NaN();
    return {{"critic_loss", d.critic_loss},
            {"q_mean", d.q_mean},
            {"target_mean", d.target_mean},
            {"critic_grad_norm", d.critic_grad_norm},
            {"actor_loss", d.actor_updated ? d.actor_loss : nan},
            {"actor_grad_norm", d.actor_grad_norm},
            {"action_saturation", d.action_saturation}};
  }

 private:
  UpdateCounts Counts(size_t n) const {
    return {static_cast<int64_t>(n), std::count(actor_.begin(), actor_.begin() + static_cast<std::ptrdiff_t>(n), 1)};
  }
  OffPolicyLearner* learner_;
  std::vector<Batch> batches_;
  std::vector<char> actor_;  // update the actor in update k?
  std::vector<torch::Tensor> targets_;  // RunAhead's TD targets of the leading updates (may be empty)
  double lr_factor_;
  int64_t first_step_;       // update step number of batches_[0]
  size_t done_ = 0;          // updates applied (a NonFiniteLoss stops the block)
  UpdateStats detailed_;     // the statistics of its update of step k * kReplayStatsEvery, if it held one
};

// The shared DDPG-style learner; ActorT: obs [B,N,D] -> act [B,N,3]; CriticT: (obs, act) -> Q [B,N].
// MADDPG's centralized critics select MADDPG's actor objective (agent i's own action from the policy, the
// others' from the replay, maximising Q_i) instead of BiCNet's (all actions from the policy, sum of Q_i).
// Acting: the acting copy's actions plus Gaussian noise of std clock.noise from its own Rng, clamped to the box.
// Updates: every steps_per_update VecEnv steps once the replay holds max(learning_starts, batch_size)
// transitions; critic-only before critic_warmup_episodes, then one actor update per actor_delay critic updates.
template <class ActorT, class CriticT>
class DeterministicActorCritic : public OffPolicyLearner {
 public:
  static constexpr bool kPerAgentActorLoss = std::is_same_v<CriticT, nn::MaddpgCritic>;
  // Message dropout needs the per-receiver masked forwards of the BRNN-RL networks.
  static constexpr bool kMaskable = std::is_same_v<CriticT, nn::BrnnCritic>;

  // make_critic() builds one critic; called two or four times (twin_critic).
  template <class MakeCritic>
  DeterministicActorCritic(const TrainConfig& cfg, int num_pursuers, int obs_dim, const LearnerSeeds& seeds,
                           ActorT actor, ActorT actor_target, ActorT actor_acting, MakeCritic make_critic,
                           Rng& init_rng)
      : DeterministicActorCritic(cfg, num_pursuers, obs_dim, seeds, std::move(actor), std::move(actor_target),
                                 std::move(actor_acting), make_critic(), make_critic(), init_rng) {
    if (cfg.twin_critic) {
      critic2_ = make_critic();
      critic2_target_ = make_critic();
      nn::InitParameters(*critic2_, init_rng);
      nn::HardUpdate(*critic2_target_, *critic2_);
      for (auto& p : critic2_target_->parameters()) p.set_requires_grad(false);
      critic2_opt_ = std::make_unique<torch::optim::Adam>(critic2_->parameters(),
                                                          torch::optim::AdamOptions(cfg.lr_critic));
    }
  }

  DeterministicActorCritic(const TrainConfig& cfg, int num_pursuers, int obs_dim, const LearnerSeeds& seeds,
                           ActorT actor, ActorT actor_target, ActorT actor_acting, CriticT critic,
                           CriticT critic_target, Rng& init_rng)
      : cfg_(cfg),
        actor_(std::move(actor)),
        actor_target_(std::move(actor_target)),
        actor_acting_(std::move(actor_acting)),
        critic_(std::move(critic)),
        critic_target_(std::move(critic_target)),
        actor_opt_(actor_->parameters(), torch::optim::AdamOptions(cfg.lr_actor)),
        critic_opt_(critic_->parameters(), torch::optim::AdamOptions(cfg.lr_critic)),
        replay_(cfg.replay_capacity, num_pursuers, obs_dim, seeds.replay),
        noise_rng_(seeds.noise),
        dropout_rng_(seeds.dropout) {
    if (!kMaskable && cfg.message_dropout > 0)
      throw InputError("message_dropout: " + cfg.algo + " has no communication layer to drop messages from");
    if constexpr (kMaskable) {
      if (cfg.held_message_updates) replay_.KeepMessages(actor_->local_dim());
    } else if (cfg.held_message_updates) {
      throw InputError("held_message_updates: " + cfg.algo + " has no communication layer to run on held messages");
    }
    nn::InitParameters(*actor_, init_rng);
    nn::InitParameters(*critic_, init_rng);
    nn::HardUpdate(*actor_target_, *actor_);
    nn::HardUpdate(*actor_acting_, *actor_);
    nn::HardUpdate(*critic_target_, *critic_);
    for (auto& p : actor_target_->parameters()) p.set_requires_grad(false);
    for (auto& p : actor_acting_->parameters()) p.set_requires_grad(false);
    for (auto& p : critic_target_->parameters()) p.set_requires_grad(false);
  }

  std::string algo() const override { return cfg_.algo; }

  using Learner::Act;
  ActOutput Act(const torch::Tensor& obs, const TrainClock& clock, bool explore) override {
    ActOutput out;
    {
      torch::NoGradGuard no_grad;
      out.actions = actor_acting_->forward(obs).contiguous();
    }
    AddNoise(&out, clock, explore);
    return out;
  }

  bool ActsOnMessages() const override { return kMaskable; }
  ActOutput ActOnMessages(const torch::Tensor& msgs, const torch::Tensor& mask, const TrainClock& clock,
                          bool explore) override {
    if constexpr (kMaskable) {
      ActOutput out;
      {
        torch::NoGradGuard no_grad;
        out.actions = actor_acting_->ForwardDecentralized(msgs, mask).contiguous();
      }
      if (replay_.keeps_messages()) {  // for Observe, in the same step (the caller's buffers, not copies)
        out.msgs = msgs;
        out.mask = mask;
      }
      AddNoise(&out, clock, explore);
      return out;
    } else {
      return Learner::ActOnMessages(msgs, mask, clock, explore);
    }
  }

  // Exploration: Gaussian noise of std clock.noise from the noise stream, clamped to the box.
  void AddNoise(ActOutput* out_p, const TrainClock& clock, bool explore) {
    ActOutput& out = *out_p;
    if (explore) {
      float* a = out.actions.data_ptr<float>();
      for (int64_t k = 0; k < out.actions.numel(); ++k) {
        a[k] = static_cast<float>(std::clamp(a[k] + clock.noise * noise_rng_.Normal(), -1.0, 1.0));
      }
    }
  }

  void Observe(const Transitions& t) override {
    if (!replay_.keeps_messages()) {
      replay_.Add(t.n, t.obs, t.act, t.rew, t.next_obs, t.terminated);
      return;
    }
    // held_message_updates: the step was acted on messages (the trainer refuses the option on a perfect channel).
    UAVP_CHECK(t.acted != nullptr && t.acted->msgs.defined() && t.acted->mask.defined());
    replay_.Add(t.n, t.obs, t.act, t.rew, t.next_obs, t.terminated, t.acted->msgs.contiguous().data_ptr<float>(),
                t.acted->mask.contiguous().data_ptr<float>());
  }

  bool UpdateDue(const TrainClock& clock) const override {
    return replay_.size() >= std::max(cfg_.learning_starts, cfg_.batch_size) &&
           clock.env_steps % cfg_.steps_per_update == 0 && cfg_.updates_per_step > 0;
  }

  std::unique_ptr<UpdateWork> PrepareUpdate(const TrainClock& clock) override {
    auto work = std::make_unique<ReplayUpdateWork>(this, clock.lr_factor, clock.updates.critic + 1);
    int64_t critic_updates = clock.updates.critic;
    for (int u = 0; u < cfg_.updates_per_step; ++u) {
      const bool actor = clock.episodes_done >= cfg_.critic_warmup_episodes && (critic_updates + 1) % cfg_.actor_delay == 0;
      work->Add(replay_.Sample(cfg_.batch_size), actor);
      ++critic_updates;
    }
    return work;
  }

  void SyncActing() override { nn::HardUpdate(*actor_acting_, *actor_); }

  ReplayBuffer& replay() override { return replay_; }

  torch::Tensor TdTargetNow(const Batch& b) override {
    return TdTarget(b, (b.next_obs.select(2, kAliveFeature) > 0.5).to(torch::kFloat32));
  }

  UpdateStats UpdateWithTarget(const Batch& b, bool update_actor, double lr_factor, int64_t step,
                               const torch::Tensor& td_target) override {
    UpdateStats st;
    st.detailed = step % kReplayStatsEvery == 0;
    SetLearningRate(critic_opt_, cfg_.lr_critic * lr_factor);
    SetLearningRate(actor_opt_, cfg_.lr_actor * lr_factor);
    if (critic2_opt_) SetLearningRate(*critic2_opt_, cfg_.lr_critic * lr_factor);
    if (cfg_.parallel_actor_critic && update_actor) return UpdateSideBySide(b, step, st, td_target);
    const torch::Tensor alive = (b.obs.select(2, kAliveFeature) > 0.5).to(torch::kFloat32);           // [B, N]
    const torch::Tensor y = td_target.defined() ? td_target : TdTargetNow(b);
    // Message dropout: one block mask for the critic regression (both critics), one for the actor's forward.
    const torch::Tensor critic_mask = DropoutMask(b.obs.size(0), b.obs.size(1));
    st.critic_loss = CriticStep(critic_, critic_opt_, b, y, alive, "critic", step, critic_mask, &st);
    if (critic2_) CriticStep(critic2_, *critic2_opt_, b, y, alive, "second critic", step, critic_mask);
    if (st.detailed) st.target_mean = MaskedMean(y, alive).item<double>();

    if (update_actor) {
      // The actor loss differentiates through the critic's inputs only: with the critic's weights frozen
      // while the graph is built, backward skips their gradients (about a sixth of an update's arithmetic).
      CriticFrozen frozen(*critic_);
      const torch::Tensor actor_mask = DropoutMask(b.obs.size(0), b.obs.size(1));
      const torch::Tensor a = ActorForward(b, actor_mask);  // [B, N, 3]
      torch::Tensor q_pi;
      if constexpr (kPerAgentActorLoss) {
        q_pi = critic_->ForwardOwnActionReplaced(b.obs, b.act, a);  // [B, N]
      } else {
        q_pi = critic_->forward(b.obs, a);  // [B, N]
      }
      torch::Tensor actor_loss = -MaskedMean(q_pi, alive);
      if (cfg_.action_l2 > 0) actor_loss = actor_loss + cfg_.action_l2 * MaskedMean(a.pow(2).sum(2), alive);
      CheckFiniteLoss(actor_loss, "actor", step);
      actor_opt_.zero_grad();
      actor_loss.backward();
      if (cfg_.grad_clip > 0) {
        const double norm = torch::nn::utils::clip_grad_norm_(actor_->parameters(), cfg_.grad_clip);
        if (st.detailed) st.actor_grad_norm = norm;
      }
      actor_opt_.step();
      if (st.detailed) {
        torch::NoGradGuard no_grad;
        const torch::Tensor at_face = (a.detach().abs() > 0.99).to(torch::kFloat32).mean(2);  // [B, N]
        st.action_saturation = MaskedMean(at_face, alive).item<double>();
      }
      st.actor_loss = actor_loss.item<double>();
      st.actor_updated = true;
      nn::SoftUpdate(*actor_target_, *actor_, cfg_.tau);
      nn::SoftUpdate(*critic_target_, *critic_, cfg_.tau);
      if (critic2_) nn::SoftUpdate(*critic2_target_, *critic2_, cfg_.tau);
    }
    return st;
  }

  // parallel_actor_critic: the critic's and the actor's gradients both from the networks as they are before
  // this update's steps — two independent tasks, side by side with two update threads (RunTasks) — then the
  // two steps, each followed by its targets' soft update (again two tasks). The actor's gradient asks
  // autograd::grad for the actor's parameters only, so nothing flows into the critic's weights while the other
  // task differentiates them. Message dropout draws the critic's mask, then the actor's, as the sequential
  // update; every loss is checked before any network steps.
  UpdateStats UpdateSideBySide(const Batch& b, int64_t step, UpdateStats st, const torch::Tensor& td_target) {
    const int64_t M = b.obs.size(0), N = b.obs.size(1);
    torch::Tensor alive, count;
    {
      torch::NoGradGuard no_grad;
      alive = (b.obs.select(2, kAliveFeature) > 0.5).to(torch::kFloat32);  // [M, N]
      count = alive.sum().clamp_min(1.0);
    }
    const torch::Tensor critic_mask = DropoutMask(M, N);
    const torch::Tensor actor_mask = DropoutMask(M, N);
    const std::vector<torch::Tensor> critic_params = critic_->parameters(), actor_params = actor_->parameters();
    const std::vector<torch::Tensor> critic2_params = critic2_ ? critic2_->parameters() : std::vector<torch::Tensor>{};
    std::vector<torch::Tensor> critic_grads, critic2_grads, actor_grads;
    double critic_loss = 0, critic2_loss = 0, actor_loss = 0, q_sum = 0, y_sum = 0, saturated = 0;
    RunTasks(2, [&](int task) {
      if (task == 0) {  // the critic(s): TD target and regression gradient
        const torch::Tensor y = td_target.defined() ? td_target : TdTargetNow(b);
        if (st.detailed) y_sum = (y * alive).sum().item<double>();
        critic_grads = CriticGrads(critic_, critic_params, b, y, alive, count, critic_mask, &critic_loss,
                                   st.detailed ? &q_sum : nullptr);
        if (critic2_) critic2_grads = CriticGrads(critic2_, critic2_params, b, y, alive, count, critic_mask, &critic2_loss);
      } else {  // the actor, through the critic's inputs
        const torch::Tensor a = ActorForward(b, actor_mask);
        torch::Tensor q_pi;
        if constexpr (kPerAgentActorLoss) {
          q_pi = critic_->ForwardOwnActionReplaced(b.obs, b.act, a);
        } else {
          q_pi = critic_->forward(b.obs, a);
        }
        torch::Tensor l = -(q_pi * alive).sum() / count;
        if (cfg_.action_l2 > 0) l = l + cfg_.action_l2 * (a.pow(2).sum(2) * alive).sum() / count;
        actor_loss = l.item<double>();
        if (st.detailed) {
          torch::NoGradGuard no_grad;
          saturated = ((a.detach().abs() > 0.99).to(torch::kFloat32).mean(2) * alive).sum().item<double>();
        }
        actor_grads = torch::autograd::grad({l}, actor_params, {}, false, false, /*allow_unused=*/true);
      }
    });
    CheckFiniteLoss(torch::tensor(critic_loss, torch::kFloat64), "critic", step);
    if (critic2_) CheckFiniteLoss(torch::tensor(critic2_loss, torch::kFloat64), "second critic", step);
    CheckFiniteLoss(torch::tensor(actor_loss, torch::kFloat64), "actor", step);
    RunTasks(2, [&](int task) {
      torch::NoGradGuard no_grad;
      if (task == 0) {
        StepWith(critic_opt_, critic_params, critic_grads, st.detailed ? &st.critic_grad_norm : nullptr);
        nn::SoftUpdate(*critic_target_, *critic_, cfg_.tau);
        if (critic2_) {
          StepWith(*critic2_opt_, critic2_params, critic2_grads, nullptr);
          nn::SoftUpdate(*critic2_target_, *critic2_, cfg_.tau);
        }
      } else {
        StepWith(actor_opt_, actor_params, actor_grads, st.detailed ? &st.actor_grad_norm : nullptr);
        nn::SoftUpdate(*actor_target_, *actor_, cfg_.tau);
      }
    });
    const double cnt = count.item<double>();
    st.critic_loss = critic_loss;
    st.actor_loss = actor_loss;
    st.actor_updated = true;
    if (st.detailed) st.q_mean = q_sum / cnt, st.target_mean = y_sum / cnt, st.action_saturation = saturated / cnt;
    return st;
  }

  // The TD target [B, N] from the target networks (clipped double Q with twin_critic); a pursuer lost in the
  // step (alive_next 0) or a terminated episode has no future value.
  torch::Tensor TdTarget(const Batch& b, const torch::Tensor& alive_next) {
    torch::NoGradGuard no_grad;
    const torch::Tensor a_next = actor_target_->forward(b.next_obs);
    torch::Tensor q_next = critic_target_->forward(b.next_obs, a_next);
    if (critic2_) q_next = torch::min(q_next, critic2_target_->forward(b.next_obs, a_next));
    const torch::Tensor cont = (1.0 - b.terminated).unsqueeze(1) * alive_next;  // [B, N]
    return b.rew + cfg_.gamma * cont * q_next;
  }

  // The actor's actions [B, N, 3] on a minibatch: on the messages each pursuer held (held_message_updates,
  // with dropout's mask) or on the observations, masked by message dropout's mask.
  torch::Tensor ActorForward(const Batch& s, const torch::Tensor& mask) {
    if constexpr (kMaskable) {
      if (s.msgs.defined()) return actor_->ForwardDecentralized(s.msgs, mask.defined() ? s.mask * mask : s.mask);
      return mask.defined() ? actor_->ForwardMasked(s.obs, mask) : actor_->forward(s.obs);
    } else {
      return actor_->forward(s.obs);
    }
  }

  // `critic`'s per-entry TD loss toward y [B, N] (Huber or squared), and its Q (*q). mask: message dropout's
  // [B, N, N] block mask, or undefined (the unmasked forward).
  torch::Tensor TdError(CriticT& critic, const Batch& b, const torch::Tensor& y, const torch::Tensor& mask,
                        torch::Tensor* q) {
    if constexpr (kMaskable) {
      *q = mask.defined() ? critic->ForwardMasked(b.obs, b.act, mask) : critic->forward(b.obs, b.act);
    } else {
      *q = critic->forward(b.obs, b.act);
    }
    return cfg_.huber ? torch::nn::functional::huber_loss(
                            *q, y, torch::nn::functional::HuberLossFuncOptions().reduction(torch::kNone))
                      : (*q - y).pow(2);
  }

  // `critic`'s regression loss toward y (the masked sum over the live `count`) and its gradient; *loss its
  // value, *q_sum (if given) the masked sum of Q.
  std::vector<torch::Tensor> CriticGrads(CriticT& critic, const std::vector<torch::Tensor>& params, const Batch& s,
                                         const torch::Tensor& y, const torch::Tensor& alive, const torch::Tensor& count,
                                         const torch::Tensor& mask, double* loss, double* q_sum = nullptr) {
    torch::Tensor q;
    const torch::Tensor td = TdError(critic, s, y, mask, &q);
    const torch::Tensor l = (td * alive).sum() / count;
    *loss = l.item<double>();
    if (q_sum != nullptr) *q_sum = (q.detach() * alive).sum().item<double>();
    return torch::autograd::grad({l}, params, {}, false, false, /*allow_unused=*/true);
  }

  // Sets the gradients, clips them (grad_clip; *norm the norm before clipping, if given) and steps `opt`.
  void StepWith(torch::optim::Adam& opt, const std::vector<torch::Tensor>& params,
                const std::vector<torch::Tensor>& grads, double* norm) {
    SetGrads(params, grads);
    if (cfg_.grad_clip > 0) {
      const double n = torch::nn::utils::clip_grad_norm_(params, cfg_.grad_clip);
      if (norm != nullptr) *norm = n;
    }
    opt.step();
  }

  // fn(0), ..., fn(n - 1): here in order, or two at a time on the update pool (sequential updates), or shared
  // with the acting thread while it waits for the overlapped update (SharedTasks, HelpUpdate); nn::RunUpdateTasks.
  void RunTasks(int n, const std::function<void(int)>& fn) { nn::RunUpdateTasks(n, fn, pool_.get(), shared_.get()); }

  // --threads 2 with parallel_actor_critic: the critic's and the actor's halves of an update two at a time.
  // Overlapped, the learner thread shares them with the acting thread once its envs have stepped (no third
  // thread on two cores); else a pool of two runs them.
  void SetUpdateThreads(int threads) override {
    shared_.reset();
    pool_.reset();
    if (threads < 2 || !cfg_.parallel_actor_critic) return;
    if (cfg_.overlap_updates) {
      shared_ = std::make_unique<SharedTasks>();
    } else {
      pool_ = std::make_unique<ThreadPool>(2);
    }
  }

  void HelpUpdate(const std::function<bool()>& done) override {
    if (shared_) shared_->HelpUntil(done);
  }

  // One regression step of `critic` toward the TD target y; returns the loss. mask: message dropout's
  // [B, N, N] block mask, or undefined (the unmasked forward). With `stats` (a detailed update): its mean Q
  // and gradient norm.
  double CriticStep(CriticT& critic, torch::optim::Adam& opt, const Batch& b, const torch::Tensor& y,
                    const torch::Tensor& alive, const char* what, int64_t step, const torch::Tensor& mask,
                    UpdateStats* stats = nullptr) {
    torch::Tensor q;
    const torch::Tensor td = TdError(critic, b, y, mask, &q);
    const torch::Tensor loss = MaskedMean(td, alive);
    CheckFiniteLoss(loss, what, step);
    opt.zero_grad();
    loss.backward();
    const bool detailed = stats != nullptr && stats->detailed;
    if (cfg_.grad_clip > 0) {
      const double norm = torch::nn::utils::clip_grad_norm_(critic->parameters(), cfg_.grad_clip);
      if (detailed) stats->critic_grad_norm = norm;
    }
    opt.step();
    if (detailed) stats->q_mean = MaskedMean(q.detach(), alive).item<double>();
    return loss.item<double>();
  }

  // Message dropout's block mask [B, N, N]: each off-diagonal (receiver, sender) entry 0 with probability
  // message_dropout, from the dropout stream (receiver-major, then sender); undefined when it is off.
  torch::Tensor DropoutMask(int64_t B, int64_t N) {
    if (cfg_.message_dropout <= 0) return torch::Tensor();
    std::vector<float> m(static_cast<size_t>(B * N * N), 1.0f);
    for (int64_t i = 0; i < B * N * N; ++i) {
      if ((i / N) % N != i % N && dropout_rng_.Uniform() < cfg_.message_dropout) m[static_cast<size_t>(i)] = 0.0f;
    }
    return torch::from_blob(m.data(), {B, N, N}, torch::kFloat32).clone();
  }

  torch::nn::Module& actor() override { return *actor_; }

  // Root keys: learner (networks, optimizers), replay, rng_replay, rng_noise.
  void Save(torch::serialize::OutputArchive& checkpoint) const override {
    torch::serialize::OutputArchive learner, replay;
    SaveNetworks(learner);
    checkpoint.write("learner", learner);
    replay_.Save(replay);
    checkpoint.write("replay", replay);
    checkpoint.write("rng_replay", RngToTensor(replay_.rng()));
    checkpoint.write("rng_noise", RngToTensor(noise_rng_));
    if (cfg_.message_dropout > 0) checkpoint.write("rng_dropout", RngToTensor(dropout_rng_));
  }

  void Load(torch::serialize::InputArchive& checkpoint, const std::string& what) override {
    torch::serialize::InputArchive learner, replay;
    checkpoint.read("learner", learner);
    LoadNetworks(learner);
    checkpoint.read("replay", replay);
    replay_.Load(replay, what);
    RngFromTensor(ReadTensor(checkpoint, "rng_replay"), &replay_.rng());
    RngFromTensor(ReadTensor(checkpoint, "rng_noise"), &noise_rng_);
    if (cfg_.message_dropout > 0) RngFromTensor(ReadTensor(checkpoint, "rng_dropout"), &dropout_rng_);
  }

 private:
  void SaveNetworks(torch::serialize::OutputArchive& a) const {
    torch::serialize::OutputArchive actor, actor_t, actor_act, critic, critic_t, aopt, copt;
    actor_->save(actor);
    actor_target_->save(actor_t);
    actor_acting_->save(actor_act);
    critic_->save(critic);
    critic_target_->save(critic_t);
    actor_opt_.save(aopt);
    critic_opt_.save(copt);
    a.write("actor", actor);
    a.write("actor_target", actor_t);
    a.write("actor_acting", actor_act);
    a.write("critic", critic);
    a.write("critic_target", critic_t);
    a.write("actor_opt", aopt);
    a.write("critic_opt", copt);
    if (critic2_) {
      torch::serialize::OutputArchive c2, c2t, c2opt;
      critic2_->save(c2);
      critic2_target_->save(c2t);
      critic2_opt_->save(c2opt);
      a.write("critic2", c2);
      a.write("critic2_target", c2t);
      a.write("critic2_opt", c2opt);
    }
  }

  void LoadNetworks(torch::serialize::InputArchive& a) {
    torch::serialize::InputArchive actor, actor_t, critic, critic_t, aopt, copt;
    a.read("actor", actor);
    a.read("actor_target", actor_t);
    a.read("critic", critic);
    a.read("critic_target", critic_t);
    a.read("actor_opt", aopt);
    a.read("critic_opt", copt);
    nn::LoadChecked(*actor_, actor);
    nn::LoadChecked(*actor_target_, actor_t);
    nn::LoadChecked(*critic_, critic);
    nn::LoadChecked(*critic_target_, critic_t);
    nn::LoadChecked(actor_opt_, aopt);
    nn::LoadChecked(critic_opt_, copt);
    if (critic2_) {
      torch::serialize::InputArchive c2, c2t, c2opt;
      a.read("critic2", c2);
      a.read("critic2_target", c2t);
      a.read("critic2_opt", c2opt);
      nn::LoadChecked(*critic2_, c2);
      nn::LoadChecked(*critic2_target_, c2t);
      nn::LoadChecked(*critic2_opt_, c2opt);
    }
    // Checkpoints from before the acting copy existed acted with the current actor.
    torch::serialize::InputArchive actor_act;
    if (a.try_read("actor_acting", actor_act)) {
      nn::LoadChecked(*actor_acting_, actor_act);
    } else {
      SyncActing();
    }
  }

  TrainConfig cfg_;
  ActorT actor_, actor_target_;
  ActorT actor_acting_;  // the weights the envs act with (Act); SyncActing copies actor_ into it
  CriticT critic_, critic_target_;
  CriticT critic2_{nullptr}, critic2_target_{nullptr};  // twin_critic only
  // mutable: torch's Optimizer::save is not const.
  mutable torch::optim::Adam actor_opt_, critic_opt_;
  mutable std::unique_ptr<torch::optim::Adam> critic2_opt_;  // twin_critic only
  ReplayBuffer replay_;
  Rng noise_rng_;
  Rng dropout_rng_;  // message dropout's block masks (drawn only when message_dropout > 0)
  // parallel_actor_critic with --threads 2: the update's two halves shared with the acting thread (overlapped),
  // or two at a time on a pool (sequential).
  std::unique_ptr<SharedTasks> shared_;
  std::unique_ptr<ThreadPool> pool_;
};

/// BRNN-RL (BiCNet-style) learner.
class BrnnRlLearner : public DeterministicActorCritic<nn::BrnnActor, nn::BrnnCritic> {
 public:
  BrnnRlLearner(const TrainConfig& cfg, int num_pursuers, int num_evaders, Rng& init_rng, const LearnerSeeds& seeds)
      : DeterministicActorCritic(cfg, num_pursuers, env::ObservationDim(num_pursuers, num_evaders), seeds,
                                 nn::BrnnActor(env::LocalObservationDim(num_evaders), cfg.net),
                                 nn::BrnnActor(env::LocalObservationDim(num_evaders), cfg.net),
                                 nn::BrnnActor(env::LocalObservationDim(num_evaders), cfg.net),
                                 [&] { return nn::BrnnCritic(env::ObservationDim(num_pursuers, num_evaders), cfg.net); },
                                 init_rng) {}
};

/// MADDPG learner.
class MaddpgLearner : public DeterministicActorCritic<nn::MaddpgActor, nn::MaddpgCritic> {
 public:
  MaddpgLearner(const TrainConfig& cfg, int num_pursuers, int num_evaders, Rng& init_rng, const LearnerSeeds& seeds)
      : DeterministicActorCritic(cfg, num_pursuers, env::ObservationDim(num_pursuers, num_evaders), seeds,
                                 nn::MaddpgActor(num_pursuers, env::ObservationDim(num_pursuers, num_evaders), cfg.net),
                                 nn::MaddpgActor(num_pursuers, env::ObservationDim(num_pursuers, num_evaders), cfg.net),
                                 nn::MaddpgActor(num_pursuers, env::ObservationDim(num_pursuers, num_evaders), cfg.net),
                                 [&] {
                                   return nn::MaddpgCritic(num_pursuers, env::ObservationDim(num_pursuers, num_evaders),
                                                           cfg.net);
                                 },
                                 init_rng) {}
};

}  // namespace

std::unique_ptr<OffPolicyLearner> MakeBrnnRlLearner(const TrainConfig& cfg, int num_pursuers, int num_evaders,
                                                    Rng& init_rng, const LearnerSeeds& seeds) {
  return std::make_unique<BrnnRlLearner>(cfg, num_pursuers, num_evaders, init_rng, seeds);
}

std::unique_ptr<OffPolicyLearner> MakeMaddpgLearner(const TrainConfig& cfg, int num_pursuers, int num_evaders,
                                                    Rng& init_rng, const LearnerSeeds& seeds) {
  return std::make_unique<MaddpgLearner>(cfg, num_pursuers, num_evaders, init_rng, seeds);
}

std::unique_ptr<Learner> MakeLearner(const TrainConfig& cfg, int num_pursuers, int num_evaders, Rng& init_rng,
                                     const LearnerSeeds& seeds) {
  return GetLearnedMethod(cfg.algo, "algo").MakeLearner(cfg, num_pursuers, num_evaders, init_rng, seeds);
}

std::unique_ptr<OffPolicyLearner> MakeOffPolicyLearner(const TrainConfig& cfg, int num_pursuers, int num_evaders,
                                                       Rng& init_rng, const LearnerSeeds& seeds) {
  std::unique_ptr<Learner> learner = MakeLearner(cfg, num_pursuers, num_evaders, init_rng, seeds);
  auto* off = dynamic_cast<OffPolicyLearner*>(learner.get());
  if (off == nullptr) throw InputError("algo '" + cfg.algo + "': not a replay-based learner");
  learner.release();
  return std::unique_ptr<OffPolicyLearner>(off);
}

}  // namespace uavpursuit::rl
