// Every registered method (policy/registry.h), rules and learners alike, through a short evaluation: a new
// method is listed here by registering it, and must then build, save, load and fly.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <vector>

#include "uavpursuit/common/error.h"
#include "uavpursuit/common/rng.h"
#include "uavpursuit/env/pursuit_env.h"
#include "uavpursuit/eval/evaluator.h"
#include "uavpursuit/policy/registry.h"
#include "uavpursuit/rl/learned_method.h"
#include "uavpursuit/rl/policy_file.h"

namespace uavpursuit::rl {
namespace {

namespace fs = std::filesystem;
using policy::MethodInfo;
using policy::MethodKind;
using policy::MethodRegistry;

TEST(MethodsTest, TheRegistryListsEveryMethod) {
  std::vector<std::string> names;
  for (const MethodInfo* m : MethodRegistry::Global().All()) names.push_back(m->name);
  EXPECT_EQ(names, (std::vector<std::string>{"heuristic", "intercept", "pn", "encircle", "voronoi", "maddpg", "brnn",
                                             "mappo", "mappo_brnn"}));
  EXPECT_EQ(MethodRegistry::Global().Names(MethodKind::kLearned), "maddpg, brnn, mappo, mappo_brnn");
}

TEST(MethodsTest, EveryMethodRunsAShortEvaluation) {
  const env::Scenario sc = env::LoadScenario(std::string(UAVP_SOURCE_DIR) + "/scenarios/3v1_fan.yaml");
  const std::string dir = (fs::temp_directory_path() / "uavp_methods_test").string();
  fs::create_directories(dir);
  for (const MethodInfo* m : MethodRegistry::Global().All()) {
    std::string spec = m->name;
    if (m->kind == MethodKind::kLearned) {
      // An untrained learner of the method's defaults, saved as a policy file and loaded by path.
      const TrainConfig cfg = m->learned->DefaultConfig();
      EXPECT_EQ(cfg.algo, m->name);
      std::string err;
      EXPECT_TRUE(cfg.IsValid(&err)) << m->name << ": " << err;
      Rng init(7);
      const auto learner = m->learned->MakeLearner(cfg, sc.num_pursuers, sc.num_evaders, init, {});
      PolicyHeader h;
      h.algo = m->name;
      h.scenario = sc.name;
      h.num_pursuers = sc.num_pursuers;
      h.num_evaders = sc.num_evaders;
      h.obs_dim = env::ObservationDim(sc.num_pursuers, sc.num_evaders);
      h.net = cfg.net;
      spec = dir + "/" + m->name + ".pt";
      SavePolicyFile(spec, h, learner->actor());
      // A learned method's name alone is not a policy.
      EXPECT_THROW(policy::MakePolicy(m->name, sc), InputError) << m->name;
    }
    const auto pol = policy::MakePolicy(spec, sc);
    eval::EvalOptions o;
    o.episodes = 3;
    o.seed = 5;
    o.threads = 1;
    const eval::EvalSummary s = eval::Evaluate(sc, env::RewardConfig{}, *pol, o).summary;
    EXPECT_EQ(s.episodes, 3) << m->name;
    EXPECT_EQ(s.numerical_failures, 0) << m->name;
    // Valid actions on live observations.
    const env::RewardConfig reward;
    env::PursuitEnv e(&sc, &reward);
    e.Reset(9);
    std::vector<float> obs(static_cast<size_t>(sc.num_pursuers) * e.obs_dim());
    std::vector<float> act(static_cast<size_t>(sc.num_pursuers) * env::kActionDim, NAN);
    e.Observe(obs.data());
    const env::PursuitEnv* envs[] = {&e};
    pol->Act(envs, 1, obs.data(), act.data());
    for (float a : act) EXPECT_TRUE(a >= -1.0f && a <= 1.0f) << m->name << ": action " << a;
  }
  fs::remove_all(dir);
}

TEST(MethodsTest, TrainConfigsNameOnlyLearnedMethods) {
  EXPECT_THROW(DefaultTrainConfig("heuristic"), InputError);
  EXPECT_THROW(ParseTrainConfig("algo: intercept\n", "t.yaml", "brnn"), InputError);
  EXPECT_EQ(DefaultTrainConfig("maddpg").algo, "maddpg");
}

}  // namespace
}  // namespace uavpursuit::rl
