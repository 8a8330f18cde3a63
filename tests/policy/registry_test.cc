// The method registry (policy/registry.h): the rules registered by the core, their lookup errors and
// MakePolicy's resolution of --policy values. Learned methods are covered in tests/rl/methods_test.cc.
#include "uavpursuit/policy/registry.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "uavpursuit/common/error.h"
#include "uavpursuit/eval/evaluator.h"

namespace uavpursuit::policy {
namespace {

env::Scenario Fan() { return env::LoadScenario(std::string(UAVP_SOURCE_DIR) + "/scenarios/3v1_fan.yaml"); }

std::vector<std::string> Names(const std::vector<const MethodInfo*>& ms) {
  std::vector<std::string> out;
  for (const MethodInfo* m : ms) out.push_back(m->name);
  return out;
}

TEST(MethodRegistryTest, CoreRegistersTheRulesInRankOrder) {
  const MethodRegistry& reg = MethodRegistry::Global();
  EXPECT_EQ(Names(reg.OfKind(MethodKind::kRule)),
            (std::vector<std::string>{"heuristic", "intercept", "pn", "encircle"}));
  for (const MethodInfo* m : reg.All()) {
    EXPECT_FALSE(m->summary.empty()) << m->name;
    EXPECT_EQ(m->kind == MethodKind::kRule, static_cast<bool>(m->make_rule)) << m->name;
    EXPECT_EQ(m->kind == MethodKind::kLearned, m->learned != nullptr) << m->name;
  }
}

TEST(MethodRegistryTest, EveryRuleRunsAShortEvaluation) {
  const env::Scenario sc = Fan();
  for (const MethodInfo* m : MethodRegistry::Global().OfKind(MethodKind::kRule)) {
    const auto pol = MakePolicy(m->name, sc);
    EXPECT_EQ(pol->name(), m->name);
    eval::EvalOptions o;
    o.episodes = 4;
    o.seed = 3;
    o.threads = 1;
    const eval::EvalSummary s = eval::Evaluate(sc, env::RewardConfig{}, *pol, o).summary;
    EXPECT_EQ(s.episodes, 4) << m->name;
    EXPECT_EQ(s.numerical_failures, 0) << m->name;
  }
}

TEST(MethodRegistryTest, UnknownNamesListTheRegisteredMethods) {
  const MethodRegistry& reg = MethodRegistry::Global();
  EXPECT_EQ(reg.Find("no_such_method"), nullptr);
  try {
    reg.Get("no_such_method", "x.yaml: methods[0].algo");
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("x.yaml: methods[0].algo: unknown method 'no_such_method'"), std::string::npos) << what;
    EXPECT_NE(what.find("heuristic, intercept, pn, encircle"), std::string::npos) << what;
  }
}

TEST(MethodRegistryTest, MakePolicyRejectsWhatIsNeitherARuleNorAFile) {
  const env::Scenario sc = Fan();
  try {
    MakePolicy("/no/such/policy.pt", sc);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("--policy /no/such/policy.pt: neither a registered rule (heuristic, intercept, pn, encircle)"),
              std::string::npos)
        << what;
  }
}

}  // namespace
}  // namespace uavpursuit::policy
