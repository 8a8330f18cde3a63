// Policy files across team sizes (rl/policy_file.h): the per-agent layout decides. A BRNN-RL policy runs on
// any number of pursuers with its number of evaders; MADDPG (networks sized for N) and another number of
// evaders are refused with one line naming the key.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "uavpursuit/common/error.h"
#include "uavpursuit/env/pursuit_env.h"
#include "uavpursuit/env/scenario.h"
#include "uavpursuit/rl/policy_file.h"

namespace uavpursuit::rl {
namespace {

std::string Src(const std::string& rel) { return std::string(UAVP_SOURCE_DIR) + "/" + rel; }

std::string LoadError(const std::string& policy, const std::string& scenario) {
  try {
    LoadPolicyFile(Src(policy), env::LoadScenario(Src(scenario)));
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(TeamSizeTest, BrnnPolicyActsOnEveryTeamSizeOfItsEvaderCount) {
  for (const char* file : {"scenarios/teams/2v1_fan.yaml", "scenarios/3v1_fan.yaml", "scenarios/teams/5v1_fan.yaml"}) {
    const env::Scenario sc = env::LoadScenario(Src(file));
    const env::RewardConfig reward;
    env::PursuitEnv e(&sc, &reward);
    e.Reset(3);
    const int N = sc.num_pursuers;
    auto policy = LoadPolicyFile(Src("models/3v1_fan/brnn/policy.pt"), sc);
    std::vector<float> obs(N * e.obs_dim()), act(N * env::kActionDim, 9.0f);
    e.Observe(obs.data());
    const env::PursuitEnv* envs[] = {&e};
    policy->Act(envs, 1, obs.data(), act.data());
    for (float a : act) {
      ASSERT_TRUE(std::isfinite(a)) << file;
      ASSERT_LE(std::fabs(a), 1.0f) << file;
    }
  }
}

TEST(TeamSizeTest, SizedNetworksAndOtherEvaderCountsAreRefusedWithTheKey) {
  const std::string maddpg = LoadError("models/3v1_fan/maddpg/policy.pt", "scenarios/teams/4v1_fan.yaml");
  EXPECT_NE(maddpg.find("policy.pt: num_pursuers"), std::string::npos) << maddpg;
  EXPECT_NE(maddpg.find("3v1"), std::string::npos) << maddpg;
  EXPECT_NE(maddpg.find("brnn"), std::string::npos) << maddpg;  // names what would run
  const std::string evaders = LoadError("models/5v2/brnn/policy.pt", "scenarios/3v1_fan.yaml");
  EXPECT_NE(evaders.find("policy.pt: num_evaders"), std::string::npos) << evaders;
  // The same team as trained, another scenario: accepted (the name is provenance only).
  EXPECT_EQ(LoadError("models/3v1_fan/maddpg/policy.pt", "scenarios/3v1_triangle.yaml"), "");
}

}  // namespace
}  // namespace uavpursuit::rl
