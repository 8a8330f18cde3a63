#include "uavpursuit/rl/learner.h"

#include <cmath>
#include <sstream>
#include <type_traits>

#include "uavpursuit/common/error.h"
#include "uavpursuit/env/pursuit_env.h"
#include "uavpursuit/nn/modules.h"
#include "uavpursuit/rl/learned_method.h"

namespace uavpursuit::rl {
namespace {

void SetLr(torch::optim::Adam& opt, double lr) {
  for (auto& g : opt.param_groups()) static_cast<torch::optim::AdamOptions&>(g.options()).lr(lr);
}

void CheckFinite(const torch::Tensor& loss, const char* what, int64_t step) {
  const double v = loss.item<double>();
  if (!std::isfinite(v)) {
    std::ostringstream os;
    os << what << " loss is " << v << " at update step " << step;
    throw NonFiniteLoss(os.str());
  }
}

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

// The shared DDPG-style learner; ActorT: obs [B,N,D] -> act [B,N,3]; CriticT: (obs, act) -> Q [B,N].
// MADDPG's centralized critics select MADDPG's actor objective (agent i's own action from the policy, the
// others' from the replay, maximising Q_i) instead of BiCNet's (all actions from the policy, sum of Q_i).
template <class ActorT, class CriticT>
class ActorCriticLearner : public Learner {
 public:
  static constexpr bool kPerAgentActorLoss = std::is_same_v<CriticT, nn::MaddpgCritic>;

  // make_critic() builds one critic; called two or four times (twin_critic).
  template <class MakeCritic>
  ActorCriticLearner(const TrainConfig& cfg, ActorT actor, ActorT actor_target, ActorT actor_acting,
                     MakeCritic make_critic, Rng& init_rng)
      : ActorCriticLearner(cfg, std::move(actor), std::move(actor_target), std::move(actor_acting), make_critic(),
                           make_critic(), init_rng) {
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

  ActorCriticLearner(const TrainConfig& cfg, ActorT actor, ActorT actor_target, ActorT actor_acting, CriticT critic,
                     CriticT critic_target, Rng& init_rng)
      : cfg_(cfg),
        actor_(std::move(actor)),
        actor_target_(std::move(actor_target)),
        actor_acting_(std::move(actor_acting)),
        critic_(std::move(critic)),
        critic_target_(std::move(critic_target)),
        actor_opt_(actor_->parameters(), torch::optim::AdamOptions(cfg.lr_actor)),
        critic_opt_(critic_->parameters(), torch::optim::AdamOptions(cfg.lr_critic)) {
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

  torch::Tensor Act(const torch::Tensor& obs) override {
    torch::NoGradGuard no_grad;
    return actor_acting_->forward(obs);
  }

  void SyncActing() override { nn::HardUpdate(*actor_acting_, *actor_); }

  UpdateStats Update(const Batch& b, bool update_actor, double lr_factor, int64_t step) override {
    UpdateStats st;
    SetLr(critic_opt_, cfg_.lr_critic * lr_factor);
    SetLr(actor_opt_, cfg_.lr_actor * lr_factor);
    if (critic2_opt_) SetLr(*critic2_opt_, cfg_.lr_critic * lr_factor);
    const torch::Tensor alive = (b.obs.select(2, kAliveFeature) > 0.5).to(torch::kFloat32);           // [B, N]
    const torch::Tensor alive_next = (b.next_obs.select(2, kAliveFeature) > 0.5).to(torch::kFloat32);  // [B, N]

    // Critic: TD target from the target networks; a pursuer lost in this step has no future value.
    torch::Tensor y;
    {
      torch::NoGradGuard no_grad;
      const torch::Tensor a_next = actor_target_->forward(b.next_obs);
      torch::Tensor q_next = critic_target_->forward(b.next_obs, a_next);
      if (critic2_) q_next = torch::min(q_next, critic2_target_->forward(b.next_obs, a_next));  // clipped double Q
      const torch::Tensor cont = (1.0 - b.terminated).unsqueeze(1) * alive_next;  // [B, N]
      y = b.rew + cfg_.gamma * cont * q_next;
    }
    st.critic_loss = CriticStep(critic_, critic_opt_, b, y, alive, "critic", step);
    if (critic2_) CriticStep(critic2_, *critic2_opt_, b, y, alive, "second critic", step);

    if (update_actor) {
      // The actor loss differentiates through the critic's inputs only: with the critic's weights frozen
      // while the graph is built, backward skips their gradients (about a sixth of an update's arithmetic).
      CriticFrozen frozen(*critic_);
      const torch::Tensor a = actor_->forward(b.obs);  // [B, N, 3]
      torch::Tensor q_pi;
      if constexpr (kPerAgentActorLoss) {
        q_pi = critic_->ForwardOwnActionReplaced(b.obs, b.act, a);  // [B, N]
      } else {
        q_pi = critic_->forward(b.obs, a);  // [B, N]
      }
      torch::Tensor actor_loss = -MaskedMean(q_pi, alive);
      if (cfg_.action_l2 > 0) actor_loss = actor_loss + cfg_.action_l2 * MaskedMean(a.pow(2).sum(2), alive);
      CheckFinite(actor_loss, "actor", step);
      actor_opt_.zero_grad();
      actor_loss.backward();
      if (cfg_.grad_clip > 0) torch::nn::utils::clip_grad_norm_(actor_->parameters(), cfg_.grad_clip);
      actor_opt_.step();
      st.actor_loss = actor_loss.item<double>();
      st.actor_updated = true;
      nn::SoftUpdate(*actor_target_, *actor_, cfg_.tau);
      nn::SoftUpdate(*critic_target_, *critic_, cfg_.tau);
      if (critic2_) nn::SoftUpdate(*critic2_target_, *critic2_, cfg_.tau);
    }
    return st;
  }

  // One regression step of `critic` toward the TD target y; returns the loss.
  double CriticStep(CriticT& critic, torch::optim::Adam& opt, const Batch& b, const torch::Tensor& y,
                    const torch::Tensor& alive, const char* what, int64_t step) {
    const torch::Tensor q = critic->forward(b.obs, b.act);
    const torch::Tensor td = cfg_.huber ? torch::nn::functional::huber_loss(
                                              q, y, torch::nn::functional::HuberLossFuncOptions().reduction(torch::kNone))
                                        : (q - y).pow(2);
    const torch::Tensor loss = MaskedMean(td, alive);
    CheckFinite(loss, what, step);
    opt.zero_grad();
    loss.backward();
    if (cfg_.grad_clip > 0) torch::nn::utils::clip_grad_norm_(critic->parameters(), cfg_.grad_clip);
    opt.step();
    return loss.item<double>();
  }

  torch::nn::Module& actor() override { return *actor_; }

  void Save(torch::serialize::OutputArchive& a) const override {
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

  void Load(torch::serialize::InputArchive& a) override {
    torch::serialize::InputArchive actor, actor_t, critic, critic_t, aopt, copt;
    a.read("actor", actor);
    a.read("actor_target", actor_t);
    a.read("critic", critic);
    a.read("critic_target", critic_t);
    a.read("actor_opt", aopt);
    a.read("critic_opt", copt);
    actor_->load(actor);
    actor_target_->load(actor_t);
    critic_->load(critic);
    critic_target_->load(critic_t);
    actor_opt_.load(aopt);
    critic_opt_.load(copt);
    if (critic2_) {
      torch::serialize::InputArchive c2, c2t, c2opt;
      a.read("critic2", c2);
      a.read("critic2_target", c2t);
      a.read("critic2_opt", c2opt);
      critic2_->load(c2);
      critic2_target_->load(c2t);
      critic2_opt_->load(c2opt);
    }
    // Checkpoints from before the acting copy existed acted with the current actor.
    torch::serialize::InputArchive actor_act;
    if (a.try_read("actor_acting", actor_act)) {
      actor_acting_->load(actor_act);
    } else {
      SyncActing();
    }
  }

 private:
  TrainConfig cfg_;
  ActorT actor_, actor_target_;
  ActorT actor_acting_;  // the weights the envs act with (Act); SyncActing copies actor_ into it
  CriticT critic_, critic_target_;
  CriticT critic2_{nullptr}, critic2_target_{nullptr};  // twin_critic only
  // mutable: torch's Optimizer::save is not const.
  mutable torch::optim::Adam actor_opt_, critic_opt_;
  mutable std::unique_ptr<torch::optim::Adam> critic2_opt_;  // twin_critic only
};

}  // namespace

/// BRNN-RL (BiCNet-style) learner.
class BrnnTrainer : public ActorCriticLearner<nn::BrnnActor, nn::BrnnCritic> {
 public:
  BrnnTrainer(const TrainConfig& cfg, int num_pursuers, int num_evaders, Rng& init_rng)
      : ActorCriticLearner(cfg, nn::BrnnActor(env::LocalObservationDim(num_evaders), cfg.net),
                           nn::BrnnActor(env::LocalObservationDim(num_evaders), cfg.net),
                           nn::BrnnActor(env::LocalObservationDim(num_evaders), cfg.net),
                           [&] { return nn::BrnnCritic(env::ObservationDim(num_pursuers, num_evaders), cfg.net); },
                           init_rng) {}
};

/// MADDPG learner.
class MaddpgTrainer : public ActorCriticLearner<nn::MaddpgActor, nn::MaddpgCritic> {
 public:
  MaddpgTrainer(const TrainConfig& cfg, int num_pursuers, int num_evaders, Rng& init_rng)
      : ActorCriticLearner(cfg, nn::MaddpgActor(num_pursuers, env::ObservationDim(num_pursuers, num_evaders), cfg.net),
                           nn::MaddpgActor(num_pursuers, env::ObservationDim(num_pursuers, num_evaders), cfg.net),
                           nn::MaddpgActor(num_pursuers, env::ObservationDim(num_pursuers, num_evaders), cfg.net),
                           [&] { return nn::MaddpgCritic(num_pursuers, env::ObservationDim(num_pursuers, num_evaders),
                                                          cfg.net); },
                           init_rng) {}
};

std::unique_ptr<Learner> MakeBrnnRlLearner(const TrainConfig& cfg, int num_pursuers, int num_evaders, Rng& init_rng) {
  return std::make_unique<BrnnTrainer>(cfg, num_pursuers, num_evaders, init_rng);
}

std::unique_ptr<Learner> MakeMaddpgLearner(const TrainConfig& cfg, int num_pursuers, int num_evaders, Rng& init_rng) {
  return std::make_unique<MaddpgTrainer>(cfg, num_pursuers, num_evaders, init_rng);
}

std::unique_ptr<Learner> MakeLearner(const TrainConfig& cfg, int num_pursuers, int num_evaders, Rng& init_rng) {
  return GetLearnedMethod(cfg.algo, "algo").MakeLearner(cfg, num_pursuers, num_evaders, init_rng);
}

}  // namespace uavpursuit::rl
