// MADDPG (Lowe et al. 2017), the paper's learning baseline, registered as method "maddpg": per-pursuer
// actors on their own full observations (teammate blocks included) and per-pursuer centralized critics, so
// a policy is tied to its team size.
#include "uavpursuit/env/pursuit_env.h"
#include "uavpursuit/nn/modules.h"
#include "uavpursuit/rl/learned_method.h"

namespace uavpursuit::rl {
namespace {

class Maddpg : public LearnedMethod {
 public:
  TrainConfig DefaultConfig() const override {
    TrainConfig c;
    c.algo = "maddpg";
    // Plain MADDPG: no phased optimisation.
    c.critic_warmup_episodes = 0;
    c.actor_delay = 1;
    c.lr_decay = 1.0;
    c.curriculum.enabled = false;
    return c;
  }
  std::unique_ptr<Learner> MakeLearner(const TrainConfig& cfg, int num_pursuers, int num_evaders, Rng& init_rng,
                                       const LearnerSeeds& seeds) const override {
    return MakeMaddpgLearner(cfg, num_pursuers, num_evaders, init_rng, seeds);
  }
  std::unique_ptr<ActorNetwork> MakeActor(int num_pursuers, int num_evaders, const nn::NetSizes& net) const override {
    return std::make_unique<ActorNetworkOf<nn::MaddpgActor>>(
        nn::MaddpgActor(num_pursuers, env::ObservationDim(num_pursuers, num_evaders), net));
  }
};

const Maddpg kMaddpg{};

policy::MethodInfo MaddpgInfo() {
  policy::MethodInfo m;
  m.name = "maddpg";
  m.summary = "MADDPG: per-pursuer actors with centralized critics (the paper's learning baseline)";
  m.rank = 100;
  m.team_size_independent = false;
  return m;
}

}  // namespace
}  // namespace uavpursuit::rl

UAVP_REGISTER_LEARNED_METHOD(maddpg, uavpursuit::rl::MaddpgInfo(), uavpursuit::rl::kMaddpg)
