// Residual actions on a rule (policy/residual.h): clamp(rule + scale x learned) per pursuer, for every rule
// that reads the envs' states; the older heuristic/intercept residual is the same bits; bad specs are one-line
// InputErrors naming the key.
#include "uavpursuit/policy/residual.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <string>
#include <vector>

#include "rule_test_util.h"
#include "uavpursuit/common/error.h"
#include "uavpursuit/common/rng.h"
#include "uavpursuit/policy/heuristic.h"
#include "uavpursuit/policy/registry.h"

namespace uavpursuit::policy {
namespace {

// The rule's own actions for one env (its policy from the registry).
std::vector<float> RuleActions(const std::string& spec, const env::Scenario& sc, const env::PursuitEnv& e) {
  std::unique_ptr<PursuerPolicy> p = MakePolicy(spec, sc);
  std::vector<float> a(static_cast<size_t>(e.num_pursuers()) * env::kActionDim);
  const env::PursuitEnv* ptr = &e;
  p->Act(&ptr, 1, nullptr, a.data());
  return a;
}

TEST(ResidualRuleTest, AddsTheScaledActionToEveryStateRule) {
  const env::Scenario sc = test::LoadShipped("hard/4v1_fan");
  const env::RewardConfig reward;
  env::PursuitEnv e(&sc, &reward);
  Rng rng(5);
  for (const std::string spec : {"heuristic", "intercept", "pn", "pn:nav_constant=4,variant=true", "encircle", "voronoi"}) {
    SCOPED_TRACE(spec);
    for (const double scale : {1.0, 0.3}) {
      e.Reset(11);
      for (int k = 0; k < 30; ++k) {  // a few decisions in, so the rules do not all point the same way
        std::vector<float> fly = RuleActions(spec, sc, e), rewards(sc.num_pursuers);
        e.Step(fly.data(), rewards.data());
        if (e.done()) e.Reset(12 + k);
      }
      const ResidualRule r(spec, scale, sc, "residual_on");
      EXPECT_EQ(r.spec(), spec);
      const std::vector<float> rule = RuleActions(spec, sc, e);
      std::vector<float> zero(rule.size(), 0.0f);
      r.Apply(e, zero.data());
      EXPECT_EQ(zero, rule) << "a zero residual flies the rule";
      std::vector<float> learned(rule.size()), got;
      for (float& x : learned) x = static_cast<float>(rng.Uniform(-1, 1));
      got = learned;
      r.Apply(e, got.data());
      int clamped = 0;
      for (size_t k = 0; k < got.size(); ++k) {
        const float want = std::clamp(rule[k] + static_cast<float>(scale) * learned[k], -1.0f, 1.0f);
        EXPECT_EQ(got[k], want) << "k " << k;
        clamped += std::abs(rule[k] + static_cast<float>(scale) * learned[k]) > 1.0f;
      }
      if (scale == 1.0) {
        EXPECT_GT(clamped, 0) << "the clamp is exercised";
      }
    }
  }
}

// The keys before residual_on flew clamp(actions[k] + rule[k], -1, 1) (the trainer's and the policy file's
// AddRuleActions before ResidualRule): the same bits through ResidualRule at scale 1.
TEST(ResidualRuleTest, HeuristicAndInterceptAtScaleOneAreTheOlderResidual) {
  const env::Scenario sc = test::LoadShipped("3v1_fan");
  const env::RewardConfig reward;
  env::PursuitEnv e(&sc, &reward);
  e.Reset(3);
  Rng rng(9);
  for (const bool intercept : {false, true}) {
    const ResidualRule r(intercept ? "intercept" : "heuristic", 1.0, sc, "residual_on");
    for (int rep = 0; rep < 50; ++rep) {
      std::vector<float> a(static_cast<size_t>(sc.num_pursuers) * env::kActionDim);
      for (float& x : a) x = static_cast<float>(rng.Uniform(-1.5, 1.5));
      std::vector<float> old = a, rule(a.size());
      (intercept ? InterceptActions : HeuristicActions)(e, rule.data());
      for (size_t k = 0; k < a.size(); ++k) old[k] = std::clamp(old[k] + rule[k], -1.0f, 1.0f);
      r.Apply(e, a.data());
      ASSERT_EQ(a, old);
    }
  }
}

TEST(ResidualRuleTest, BadSpecsAreOneLineInputErrors) {
  const env::Scenario sc = test::LoadShipped("3v1_fan");
  auto expect_error = [&](const std::string& spec, double scale, const std::string& needle) {
    try {
      ResidualRule r(spec, scale, sc, "cfg.yaml: residual_on");
      ADD_FAILURE() << "no error for " << spec;
    } catch (const InputError& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find(needle), std::string::npos) << what;
      EXPECT_NE(what.find("cfg.yaml: residual_on"), std::string::npos) << what;
      EXPECT_EQ(what.find('\n'), std::string::npos) << what;
    }
  };
  expect_error("no_such_rule", 1, "registered rule");
  expect_error("brnn", 1, "registered rule");  // a learned method is not a rule
  expect_error("models/3v1_fan/brnn/policy.pt", 1, "registered rule");  // nor a policy file
  expect_error("pn:nav_constant=99", 1, "nav_constant");
  expect_error("voronoi:no_such_key=1", 1, "no_such_key");
  expect_error("voronoi\n", 1, "registered rule");
  expect_error("voronoi", 0, "residual_scale");
  expect_error("voronoi", 11, "residual_scale");
}

}  // namespace
}  // namespace uavpursuit::policy
