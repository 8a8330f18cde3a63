// Cooperative encirclement pursuers (policy/encircle.h): slot assignment, balance across evaders, the
// intercept handover and closed-loop behaviour.
#include "uavpursuit/policy/encircle.h"

#include <gtest/gtest.h>

#include "rule_test_util.h"

#include <cmath>
#include <string>
#include <vector>

#include "uavpursuit/policy/heuristic.h"
#include "uavpursuit/policy/registry.h"

namespace uavpursuit::policy {
namespace {

using test::kPi;

sim::UavState At(double x, double y, double z, double psi, double v = 100) { return test::UavAt(x, y, z, psi, v); }

env::Scenario Load(const std::string& name) { return test::LoadShipped(name); }

// Bearing of pursuer i seen from the evader (rad).
double Bearing(const env::PursuitEnv& env, int i) {
  const sim::UavState& p = env.state().uav[i];
  const sim::UavState& e = env.state().uav[env.num_pursuers()];
  return std::atan2(p.y_m - e.y_m, p.x_m - e.x_m);
}

TEST(EncircleTest, TwoPursuersOnOneEvaderTakeOppositeSlots) {
  const env::Scenario sc = Load("3v1_fan");
  const env::RewardConfig reward;
  env::PursuitEnv env(&sc, &reward);
  std::vector<float> a(3 * env::kActionDim), b(3 * env::kActionDim);
  env.Reset(5);
  env::EnvState& st = env.mutable_state();
  // Two pursuers side by side 2 km west of a parked evader, heading east; the third is out.
  st.uav[0] = At(-2000, 100, 1500, 0.0);
  st.uav[1] = At(-2000, -100, 1500, 0.0);
  st.uav[2] = At(-9000, 0, 1500, 0.0);
  st.status[2] = env::Status::kCollided;
  st.uav[3] = At(0, 0, 1500, 0.0, 0.0);
  EncircleActions(env, EncircleParams{}, a.data());
  // Slots north and south of the evader (R = d / 2 = 1001.25 m): the northern pursuer turns left toward
  // (0, R), atan((R - 100) / 2000), the southern one right by the same angle.
  EXPECT_GT(a[0], 0.2f);
  EXPECT_LT(a[3], -0.2f);
  EXPECT_NEAR(a[0], -a[3], 1e-5);
  EXPECT_NEAR(a[0] * 90.0, std::atan2(0.5 * std::hypot(2000.0, 100.0) - 100, 2000.0) * 180 / kPi, 0.5);
  EXPECT_EQ(a[6], 0.0f);  // the inactive pursuer: neutral action
  EXPECT_EQ(a[8], 1.0f);
  // Deterministic, in bounds.
  EncircleActions(env, EncircleParams{}, b.data());
  for (size_t k = 0; k < a.size(); ++k) {
    EXPECT_EQ(a[k], b[k]);
    EXPECT_GE(a[k], -1.0f);
    EXPECT_LE(a[k], 1.0f);
  }
  // Within the handover distance both fly the intercept rule.
  st.uav[0] = At(-300, 100, 1500, 0.0);
  st.uav[1] = At(-300, -100, 1500, 0.0);
  EncircleActions(env, EncircleParams{}, a.data());
  InterceptActions(env, b.data());
  for (int k = 0; k < 6; ++k) EXPECT_NEAR(a[k], b[k], 1e-6) << k;
}

TEST(EncircleTest, ClosedLoopTheyEndOnOppositeSides) {
  // Closed loop against the threat-aware evader: two pursuers starting on the same side spread out to
  // bearings more than 90 deg apart before the capture.
  const env::Scenario sc = Load("3v1_fan");
  const env::RewardConfig reward;
  env::PursuitEnv env(&sc, &reward);
  std::vector<float> a(3 * env::kActionDim), r(3);
  env.Reset(2);
  env::EnvState& st = env.mutable_state();
  st.uav[0] = At(-2500, 150, 1500, 0.0, 70);
  st.uav[1] = At(-2500, -150, 1500, 0.0, 70);
  st.uav[2] = At(-9000, 0, 1500, 0.0, 70);
  st.status[2] = env::Status::kCollided;
  st.uav[3] = At(0, 0, 1500, 0.0, 50);
  double max_sep = 0;
  while (!env.done()) {
    EncircleActions(env, EncircleParams{}, a.data());
    env.Step(a.data(), r.data());
    if (env.done()) break;
    const double sep = std::abs(sim::WrapPi(Bearing(env, 0) - Bearing(env, 1)));
    max_sep = std::max(max_sep, sep);
  }
  EXPECT_TRUE(env.stats().success());
  EXPECT_GT(max_sep, kPi / 2) << "largest bearing separation (rad)";
}

TEST(EncircleTest, BalancesPursuersAcrossEvaders) {
  // 5v2: all five pursuers are nearest to evader A, but at most ceil(5 / 2) = 3 go to it; the two closest
  // to B (pursuers 3, 4) turn north toward B.
  const env::Scenario sc = Load("5v2");
  const env::RewardConfig reward;
  env::PursuitEnv env(&sc, &reward);
  env.Reset(3);
  env::EnvState& st = env.mutable_state();
  for (int i = 0; i < 5; ++i) st.uav[i] = At(-1000, 100.0 * i, 1500, 0.0);
  // Parked evaders (v = 0, outside the type's limits): no lead, so the directions are plain geometry.
  st.uav[5] = At(0, 0, 1500, 0.0, 0.0);         // A, east of the pursuers
  st.uav[6] = At(-1000, 5000, 1500, 0.0, 0.0);  // B, north of them
  std::vector<float> a(5 * env::kActionDim);
  EncircleActions(env, EncircleParams{}, a.data());
  for (int i = 0; i < 3; ++i) EXPECT_LT(a[i * 3], 0.6f) << "pursuer " << i << " goes east to A";
  for (int i = 3; i < 5; ++i) EXPECT_GT(a[i * 3], 0.7f) << "pursuer " << i << " goes north to B";
  // Evader A captured: everyone goes to B.
  st.status[5] = env::Status::kCaptured;
  EncircleActions(env, EncircleParams{}, a.data());
  for (int i = 0; i < 5; ++i) EXPECT_GT(a[i * 3], 0.7f) << "pursuer " << i;
}

TEST(EncircleTest, RegisteredAsARuleAndCapturesOnTheFan) {
  const env::Scenario sc = Load("3v1_fan");
  const MethodInfo* m = MethodRegistry::Global().Find("encircle");
  ASSERT_NE(m, nullptr);
  EXPECT_EQ(m->kind, MethodKind::kRule);
  EXPECT_TRUE(m->team_size_independent);
  EXPECT_GT(m->rank, 10);
  EXPECT_LT(m->rank, 100);
  const auto pol = MakePolicy("encircle", sc);
  EXPECT_EQ(pol->name(), "encircle");
  EXPECT_FALSE(pol->needs_observations());
  const env::RewardConfig reward;
  env::PursuitEnv env(&sc, &reward);
  std::vector<float> a(3 * env::kActionDim), b(3 * env::kActionDim), r(3);
  const auto clone = pol->Clone();
  int successes = 0;
  for (uint64_t seed = 0; seed < 20; ++seed) {
    env.Reset(seed);
    while (!env.done()) {
      const env::PursuitEnv* envs[1] = {&env};
      pol->Act(envs, 1, nullptr, a.data());
      clone->Act(envs, 1, nullptr, b.data());
      for (size_t k = 0; k < a.size(); ++k) {
        ASSERT_EQ(a[k], b[k]);
        ASSERT_GE(a[k], -1.0f);
        ASSERT_LE(a[k], 1.0f);
      }
      env.Step(a.data(), r.data());
    }
    successes += env.stats().success();
  }
  EXPECT_GE(successes, 17);
}

}  // namespace
}  // namespace uavpursuit::policy

namespace uavpursuit::policy {
namespace {

// Through a channel each pursuer plans on its own picture of the team: lossless = the perfect channel's
// plan, total loss = every pursuer alone = the intercept rule.
TEST(EncircleChannelTest, PlansOnTheTeamAsHeardOf) {
  const env::Scenario perfect = env::LoadScenario(std::string(UAVP_SOURCE_DIR) + "/scenarios/5v2.yaml");
  env::Scenario lossless = perfect, silent = perfect;
  lossless.comms = env::ParseCommsOverride("loss: 0", {}, "t");
  silent.comms = env::ParseCommsOverride("loss: 1", {}, "t");
  const env::RewardConfig reward;
  env::PursuitEnv a(&perfect, &reward), b(&lossless, &reward), c(&silent, &reward);
  const int N = perfect.num_pursuers;
  std::vector<float> pa(N * env::kActionDim), pb(pa.size()), pc(pa.size()), pi(pa.size()), r(N);
  int steps = 0;
  for (uint64_t seed = 1; seed <= 3; ++seed) {
    a.Reset(seed), b.Reset(seed), c.Reset(seed);
    for (int d = 0; d < 120 && !a.done() && !c.done(); ++d, ++steps) {
      bool all_alive = true;
      for (int i = 0; i < N; ++i) all_alive &= a.state().status[i] == env::Status::kActive;
      if (!all_alive) break;  // a lost teammate stays in the lossless picture until its message ages out
      EncircleActions(a, {}, pa.data());
      EncircleActions(b, {}, pb.data());
      EncircleActions(c, {}, pc.data());
      InterceptActions(c, pi.data());
      ASSERT_EQ(pa, pb) << "decision " << d;
      ASSERT_EQ(pc, pi) << "decision " << d;
      a.Step(pa.data(), r.data());
      b.Step(pb.data(), r.data());
      c.Step(pc.data(), r.data());
    }
  }
  EXPECT_GT(steps, 200);
}

}  // namespace
}  // namespace uavpursuit::policy
