// Env conformance (EnvPool's deterministic check, OpenSpiel's random-sim test): every scenario file under
// scenarios/ against every registered rule and a seeded random policy. A new scenario or rule is covered by
// adding the file or the registration; nothing here names one.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include "uavpursuit/common/rng.h"
#include "uavpursuit/env/pursuit_env.h"
#include "uavpursuit/policy/registry.h"

namespace uavpursuit::env {
namespace {

namespace fs = std::filesystem;

std::vector<std::string> ScenarioFiles() {
  std::vector<std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(std::string(UAVP_SOURCE_DIR) + "/scenarios"))
    if (e.is_regular_file() && e.path().extension() == ".yaml") out.push_back(e.path().string());
  std::sort(out.begin(), out.end());
  return out;
}

// One episode's observable record: observations, actions and rewards of every decision.
struct Trace {
  std::vector<float> obs, actions, rewards;
  EpisodeStats stats;
  int decisions = 0;
};

// Runs one episode from `seed` with `pol` (nullptr: uniform random actions from `seed`), checking the
// contract at every decision.
Trace RunEpisode(const Scenario& sc, policy::PursuerPolicy* pol, uint64_t seed, const std::string& what) {
  const RewardConfig reward;
  PursuitEnv env(&sc, &reward);
  env.Reset(seed);
  const int n = sc.num_pursuers, d = env.obs_dim();
  EXPECT_EQ(d, ObservationDim(sc.num_pursuers, sc.num_evaders)) << what;
  Rng rng(seed ^ 0x5eedULL);
  Trace t;
  std::vector<float> obs(static_cast<size_t>(n) * d), act(static_cast<size_t>(n) * kActionDim), rew(n);
  while (!env.done()) {
    env.Observe(obs.data());
    for (float x : obs) {
      if (!std::isfinite(x)) {
        ADD_FAILURE() << what << ": non-finite observation at decision " << t.decisions;
        return t;
      }
    }
    std::fill(act.begin(), act.end(), NAN);
    if (pol != nullptr) {
      const PursuitEnv* envs[] = {&env};
      pol->Act(envs, 1, obs.data(), act.data());
    } else {
      for (float& a : act) a = static_cast<float>(rng.Uniform(-1.0, 1.0));
    }
    for (float a : act) {
      if (!(a >= -1.0f && a <= 1.0f)) {
        ADD_FAILURE() << what << ": action " << a << " outside [-1, 1] at decision " << t.decisions;
        return t;
      }
    }
    const StepOutcome o = env.Step(act.data(), rew.data());
    ++t.decisions;
    for (float r : rew) EXPECT_TRUE(std::isfinite(r)) << what;
    // Termination vs truncation: exclusive, and only when the episode ends.
    EXPECT_FALSE(o.terminated && o.truncated) << what;
    EXPECT_EQ(o.terminated || o.truncated, env.done()) << what;
    if (env.done()) {
      const Outcome oc = env.stats().outcome;
      EXPECT_EQ(o.terminated, oc == Outcome::kSuccess || oc == Outcome::kPursuersLost || oc == Outcome::kEvadersLost)
          << what;
      EXPECT_EQ(o.truncated, oc == Outcome::kTimeout || oc == Outcome::kNumericalFailure) << what;
    }
    t.obs.insert(t.obs.end(), obs.begin(), obs.end());
    t.actions.insert(t.actions.end(), act.begin(), act.end());
    t.rewards.insert(t.rewards.end(), rew.begin(), rew.end());
    if (t.decisions > sc.max_decisions()) {
      ADD_FAILURE() << what << ": episode ran past its time limit";
      return t;
    }
  }
  t.stats = env.stats();
  EXPECT_EQ(t.stats.decisions, t.decisions) << what;
  EXPECT_NE(t.stats.outcome, Outcome::kRunning) << what;
  return t;
}

TEST(ConformanceTest, EveryScenarioWithEveryRuleAndRandomActions) {
  const std::vector<std::string> files = ScenarioFiles();
  ASSERT_GE(files.size(), 3u);
  const auto rules = policy::MethodRegistry::Global().OfKind(policy::MethodKind::kRule);
  ASSERT_FALSE(rules.empty());
  for (const std::string& file : files) {
    const Scenario sc = LoadScenario(file);
    std::vector<std::unique_ptr<policy::PursuerPolicy>> pols;
    std::vector<std::string> names;
    for (const policy::MethodInfo* m : rules) {
      pols.push_back(policy::MakePolicy(m->name, sc));
      names.push_back(m->name);
    }
    pols.push_back(nullptr);
    names.push_back("random");
    for (size_t k = 0; k < pols.size(); ++k) {
      const std::string what = sc.name + " / " + names[k];
      const Trace a = RunEpisode(sc, pols[k].get(), 11, what);
      // Determinism by seed: the same seed replays bitwise, another seed starts elsewhere.
      const Trace b = RunEpisode(sc, pols[k].get(), 11, what);
      EXPECT_EQ(a.obs, b.obs) << what << ": same seed, different observations";
      EXPECT_EQ(a.rewards, b.rewards) << what << ": same seed, different rewards";
      EXPECT_EQ(a.stats.outcome, b.stats.outcome) << what;
      const Trace c = RunEpisode(sc, pols[k].get(), 12, what);
      ASSERT_FALSE(a.obs.empty() || c.obs.empty()) << what;
      EXPECT_FALSE(std::equal(a.obs.begin(), a.obs.begin() + a.obs.size() / a.decisions, c.obs.begin()))
          << what << ": seeds 11 and 12 start from the same observation";
    }
  }
}

}  // namespace
}  // namespace uavpursuit::env
