// BRNN-RL (the paper's method): the BiGRU communication actor-critic with phased optimisation, registered as
// method "brnn". Its actor reads each pursuer's local observation (own + evaders) and communicates over the
// team through the BiGRU, so its parameters do not depend on the number of pursuers.
#include "uavpursuit/env/pursuit_env.h"
#include "uavpursuit/nn/modules.h"
#include "uavpursuit/rl/learned_method.h"

namespace uavpursuit::rl {
namespace {

class BrnnRl : public LearnedMethod {
 public:
  TrainConfig DefaultConfig() const override {
    TrainConfig c;
    c.algo = "brnn";
    // Phased optimisation: critic warm-up, delayed actor updates, learning-rate decay.
    c.critic_warmup_episodes = 50;
    c.actor_delay = 2;
    c.lr_decay = 0.3;
    return c;
  }
  std::unique_ptr<Learner> MakeLearner(const TrainConfig& cfg, int num_pursuers, int num_evaders, Rng& init_rng,
                                       const LearnerSeeds& seeds) const override {
    return MakeBrnnRlLearner(cfg, num_pursuers, num_evaders, init_rng, seeds);
  }
  std::unique_ptr<ActorNetwork> MakeActor(int, int num_evaders, const nn::NetSizes& net) const override {
    return std::make_unique<ActorNetworkOf<nn::BrnnActor>>(nn::BrnnActor(env::LocalObservationDim(num_evaders), net));
  }
};

const BrnnRl kBrnnRl{};

policy::MethodInfo BrnnRlInfo() {
  policy::MethodInfo m;
  m.name = "brnn";
  m.summary = "BRNN-RL: BiGRU-communicating actor-critic with phased optimisation (the paper's method)";
  m.rank = 110;
  m.team_size_independent = true;
  return m;
}

}  // namespace
}  // namespace uavpursuit::rl

UAVP_REGISTER_LEARNED_METHOD(brnn, uavpursuit::rl::BrnnRlInfo(), uavpursuit::rl::kBrnnRl)
