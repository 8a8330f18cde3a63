// The method registry (policy/registry.h): the rules registered by the core, their lookup errors and
// MakePolicy's resolution of --policy values. Learned methods are covered in tests/rl/methods_test.cc.
#include "uavpursuit/policy/registry.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "uavpursuit/common/error.h"
#include "uavpursuit/eval/evaluator.h"
#include "uavpursuit/policy/encircle.h"
#include "uavpursuit/policy/pn.h"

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
            (std::vector<std::string>{"heuristic", "intercept", "pn", "encircle", "voronoi"}));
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
    EXPECT_NE(what.find("heuristic, intercept, pn, encircle, voronoi"), std::string::npos) << what;
  }
}

TEST(MethodRegistryTest, MakePolicyRejectsWhatIsNeitherARuleNorAFile) {
  const env::Scenario sc = Fan();
  try {
    MakePolicy("/no/such/policy.pt", sc);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("--policy /no/such/policy.pt: neither a registered rule (heuristic, intercept, pn, encircle, "
                        "voronoi)"),
              std::string::npos)
        << what;
  }
}

}  // namespace
}  // namespace uavpursuit::policy

namespace uavpursuit::policy {
namespace {

std::string ErrorOf(const std::string& spec) {
  try {
    MakePolicy(spec, Fan());
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

// Rule parameters: "name:key=value,...", read by the rule's factory with range checks; anything else one line.
TEST(MethodRegistryTest, RuleParametersFromTheSpec) {
  const auto pn = MakePolicy("pn:nav_constant=4.5,variant=true", Fan());
  const auto* p = dynamic_cast<const PnPolicy*>(pn.get());
  ASSERT_NE(p, nullptr);
  EXPECT_EQ(p->nav_constant(), 4.5);
  EXPECT_EQ(p->variant(), PnVariant::kTrue);
  const auto plain = MakePolicy("pn", Fan());
  const auto* d = dynamic_cast<const PnPolicy*>(plain.get());
  ASSERT_NE(d, nullptr);
  EXPECT_EQ(d->nav_constant(), kDefaultNavigationConstant);
  EXPECT_EQ(d->variant(), PnVariant::kPure);
  const auto enc = MakePolicy("encircle:radius_fraction=0.3,handover_m=250", Fan());
  const auto* e = dynamic_cast<const EncirclePolicy*>(enc.get());
  ASSERT_NE(e, nullptr);
  EXPECT_EQ(e->params().radius_fraction, 0.3);
  EXPECT_EQ(e->params().handover_m, 250);
  EXPECT_EQ(e->params().max_radius_m, EncircleParams{}.max_radius_m);
  // A different N flies differently.
  eval::EvalOptions o;
  o.episodes = 4;
  o.seed = 3;
  o.threads = 1;
  const auto n3 = eval::Evaluate(Fan(), {}, *MakePolicy("pn", Fan()), o).summary;
  const auto n5 = eval::Evaluate(Fan(), {}, *MakePolicy("pn:nav_constant=5", Fan()), o).summary;
  EXPECT_NE(n3.mean_team_reward, n5.mean_team_reward);

  EXPECT_NE(ErrorOf("pn:nav_constant=0").find("--policy pn:nav_constant=0: nav_constant = 0: must be a number in (0, 10]"),
            std::string::npos) << ErrorOf("pn:nav_constant=0");
  EXPECT_NE(ErrorOf("pn:nav_constant=x").find("must be a number"), std::string::npos);
  EXPECT_NE(ErrorOf("pn:variant=fast").find("variant = fast: must be one of pure, true"), std::string::npos);
  EXPECT_NE(ErrorOf("pn:gain=2").find("unknown parameter gain (pn takes nav_constant, variant)"), std::string::npos)
      << ErrorOf("pn:gain=2");
  EXPECT_NE(ErrorOf("heuristic:speed=1").find("unknown parameter speed (heuristic takes no parameters)"),
            std::string::npos) << ErrorOf("heuristic:speed=1");
  EXPECT_NE(ErrorOf("pn:nav_constant").find("must be key=value"), std::string::npos);
  EXPECT_NE(ErrorOf("pn:nav_constant=3,nav_constant=4").find("given twice"), std::string::npos);
  EXPECT_NE(ErrorOf("nosuch:x=1").find("neither a registered rule"), std::string::npos);
}

}  // namespace
}  // namespace uavpursuit::policy
