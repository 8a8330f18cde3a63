// Learners over team sizes drawn per episode (`randomize: pursuers:`, docs/design.md "Team sizes"): a
// team-size independent policy acts on a drawn team exactly as on that team's scenario (absent pursuers are
// left out of its communication layer), the communication learners train there and resume exactly, also
// with checkpoints taken while envs are mid-episode (the episode's draw is in the checkpoint), and the
// learners sized for the team run on the largest one.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "uavpursuit/common/atomic_file.h"
#include "uavpursuit/common/error.h"
#include "uavpursuit/env/pursuit_env.h"
#include "uavpursuit/env/scenario.h"
#include "uavpursuit/rl/policy_file.h"
#include "uavpursuit/rl/train_config.h"
#include "uavpursuit/rl/trainer.h"
#include "../test_util.h"

namespace uavpursuit::rl {
namespace {

std::string Scn(const std::string& rel) { return std::string(UAVP_SOURCE_DIR) + "/scenarios/" + rel; }
env::Scenario Multi() { return env::LoadScenario(Scn("teams/2to6v1_fan.yaml")); }
env::Scenario OfSize(int k) {
  return env::LoadScenario(Scn(k == 3 ? "3v1_fan.yaml" : "teams/" + std::to_string(k) + "v1_fan.yaml"));
}

// The shipped 3v1 BRNN-RL policy on 2to6v1_fan episodes and on the drawn size's own scenario from the same
// seeds, both flown with the actions it takes on the latter: at every decision the present pursuers' actions
// agree to float rounding (decentralized forward with the absent ones masked vs one pass over the team).
TEST(TeamSizesPolicyTest, ActsOnADrawnTeamAsOnThatTeamsScenario) {
  const std::string model = std::string(UAVP_SOURCE_DIR) + "/models/3v1_fan/brnn/policy.pt";
  const env::Scenario multi = Multi();
  const env::RewardConfig reward;
  auto on_multi = LoadPolicyFile(model, multi);
  int sizes_seen = 0, last_k = -1;
  for (uint64_t seed = 1; seed <= 8; ++seed) {
    env::PursuitEnv m(&multi, &reward);
    m.Reset(seed);
    const int K = m.present();
    sizes_seen += K != last_k;
    last_k = K;
    const env::Scenario fixed = OfSize(K);
    auto on_fixed = LoadPolicyFile(model, fixed);
    env::PursuitEnv f(&fixed, &reward);
    f.Reset(seed);
    const int N = multi.num_pursuers;
    std::vector<float> obs_m(static_cast<size_t>(N) * m.obs_dim()), obs_f(static_cast<size_t>(K) * f.obs_dim());
    std::vector<float> a_m(N * env::kActionDim), a_f(K * env::kActionDim), r(N);
    int decisions = 0;
    for (; decisions < 60 && !f.done(); ++decisions) {
      const env::PursuitEnv* ms[] = {&m};
      const env::PursuitEnv* fs[] = {&f};
      m.Observe(obs_m.data());
      f.Observe(obs_f.data());
      on_multi->Act(ms, 1, obs_m.data(), a_m.data());
      on_fixed->Act(fs, 1, obs_f.data(), a_f.data());
      for (int k = 0; k < K * env::kActionDim; ++k)
        ASSERT_NEAR(a_m[k], a_f[k], 1e-5f) << "seed " << seed << " K " << K << " decision " << decisions;
      std::copy(a_f.begin(), a_f.end(), a_m.begin());  // both fly the fixed team's actions
      f.Step(a_f.data(), r.data());
      m.Step(a_m.data(), r.data());
      ASSERT_EQ(m.done(), f.done());
    }
    EXPECT_GT(decisions, 10);
  }
  EXPECT_GE(sizes_seen, 3);
}

// A 2to6v1_fan copy whose episodes end at different times (a capture radius most random starts reach within
// seconds) and whose evader speed is randomized too: checkpoints fall inside other envs' episodes.
env::Scenario Staggered() {
  env::Scenario sc = Multi();
  sc.capture_radius_m = 1400;
  sc.time_limit_s = 8;
  sc.randomize.evader_speed_scale = {1.0, 1.3};
  return sc;
}

void ExpectResumeExact(const env::Scenario& sc, const TrainConfig& cfg, const std::string& name) {
  torch::set_num_threads(1);
  TrainOptions opt;
  opt.episodes = 24;
  opt.seed = 4;
  opt.out_dir = test::FreshTempDir("team_sizes_" + name + "_full");
  const TrainResult full = Train(sc, cfg, opt);
  ASSERT_GT(full.updates, 0);
  TrainOptions part = opt;
  part.out_dir = test::FreshTempDir("team_sizes_" + name + "_part");
  part.stop_after_episodes = 11;
  Train(sc, cfg, part);
  part.stop_after_episodes = 0;
  part.resume = true;
  Train(sc, cfg, part);
  EXPECT_EQ(ReadFile(part.out_dir + "/metrics.csv"), ReadFile(opt.out_dir + "/metrics.csv")) << name;
  EXPECT_EQ(ReadFile(part.out_dir + "/policy.pt"), ReadFile(opt.out_dir + "/policy.pt")) << name;
}

TrainConfig Tiny(const std::string& algo) {
  TrainConfig c = DefaultTrainConfig(algo);
  c.net = {16, 8};
  c.num_envs = 4;
  c.checkpoint_every_episodes = 5;
  if (algo == "mappo" || algo == "mappo_brnn") {
    c.ppo.rollout_steps = 8;
    c.ppo.epochs = 2;
    c.ppo.minibatches = 2;
  } else {
    c.batch_size = 32;
    c.replay_capacity = 3000;
    c.learning_starts = 64;
    c.critic_warmup_episodes = 2;
  }
  return c;
}

TEST(TeamSizesTrainTest, MappoBrnnResumesExactlyWithCheckpointsInsideEpisodes) {
  ExpectResumeExact(Staggered(), Tiny("mappo_brnn"), "mappo_brnn");
}

TEST(TeamSizesTrainTest, BrnnWithHeldMessageUpdatesResumesExactly) {
  TrainConfig cfg = Tiny("brnn");
  cfg.held_message_updates = true;  // allowed on the perfect channel when the team varies
  ExpectResumeExact(Staggered(), cfg, "brnn_held");
  env::Scenario fixed = Staggered();
  fixed.randomize.pursuers.clear();
  TrainOptions opt;
  opt.episodes = 2;
  opt.out_dir = test::FreshTempDir("team_sizes_refused");
  try {
    Train(fixed, cfg, opt);
    ADD_FAILURE() << "held_message_updates accepted on a fixed team over the perfect channel";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("held_message_updates"), std::string::npos) << e.what();
  }
}

// Learners sized for the team (MADDPG, the MLP MAPPO) train on the largest team, absent pursuers included as
// lost ones; their policy files are for that team alone.
TEST(TeamSizesTrainTest, LearnersSizedForTheTeamTrainOnTheLargestOne) {
  torch::set_num_threads(1);
  const env::Scenario sc = Staggered();
  for (const std::string algo : {"maddpg", "mappo"}) {
    TrainOptions opt;
    opt.episodes = 60;
    opt.seed = 2;
    opt.out_dir = test::FreshTempDir("team_sizes_sized_" + algo);
    EXPECT_GT(Train(sc, Tiny(algo), opt).updates, 0) << algo;
    EXPECT_NO_THROW(LoadPolicyFile(opt.out_dir + "/policy.pt", sc)) << algo;
    try {
      LoadPolicyFile(opt.out_dir + "/policy.pt", OfSize(4));
      ADD_FAILURE() << algo << " policy for 6 pursuers accepted on 4v1";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("num_pursuers"), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace uavpursuit::rl
