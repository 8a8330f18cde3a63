// Heuristic pure-pursuit pursuers: each points at its nearest live evader at maximum speed.
#include "uavpursuit/policy/heuristic.h"

#include <gtest/gtest.h>

#include "rule_test_util.h"

#include <cmath>
#include <string>
#include <vector>

namespace uavpursuit::policy {
namespace {

using test::kPi;

sim::UavState At(double x, double y, double z, double psi, double v = 60) { return test::UavAt(x, y, z, psi, v); }

env::Scenario Load(const std::string& name) { return test::LoadShipped(name); }

TEST(HeuristicTest, PointsAtTargetSideAtMaxSpeed) {
  const env::Scenario sc = Load("3v1_fan");
  const env::RewardConfig reward;
  env::PursuitEnv env(&sc, &reward);
  std::vector<float> a(3 * env::kActionDim);
  struct Case {
    double ex, ey, ez;
    int sign0, sign1;
  } cases[] = {{1000, 500, 1500, +1, 0}, {1000, -500, 1500, -1, 0}, {1000, 0, 1800, 0, +1},
               {1000, 0, 1200, 0, -1},   {-1000, 10, 1500, +1, 0}, {-1000, -10, 1500, -1, 0}};
  for (const auto& c : cases) {
    env.Reset(5);
    env::EnvState& st = env.mutable_state();
    // Pursuer 0 at the origin heading +x; pursuers 1, 2 heading +y elsewhere; evader at (ex, ey, ez).
    st.uav[0] = At(0, 0, 1500, 0.0);
    st.uav[1] = At(-5000, 0, 1500, kPi / 2);
    st.uav[2] = At(-5000, 3000, 1500, kPi / 2);
    st.uav[3] = At(c.ex, c.ey, c.ez, 0.0, 50);
    HeuristicActions(env, a.data());
    const std::string where = "evader at (" + std::to_string(c.ex) + ", " + std::to_string(c.ey) + ", " +
                              std::to_string(c.ez) + ")";
    auto sign = [](float v) { return v > 0 ? 1 : v < 0 ? -1 : 0; };
    EXPECT_EQ(sign(a[0]), c.sign0) << where << ": a0 = " << a[0];
    EXPECT_EQ(sign(a[1]), c.sign1) << where << ": a1 = " << a[1];
    for (int i = 0; i < 3; ++i) {
      EXPECT_EQ(a[i * 3 + 2], 1.0f) << "pursuer " << i << " at max speed";
      for (int k = 0; k < 3; ++k) {
        EXPECT_GE(a[i * 3 + k], -1.0f);
        EXPECT_LE(a[i * 3 + k], 1.0f);
      }
    }
    // Pursuer 1 (heading north, evader to its east) must turn right.
    EXPECT_LT(a[3], 0.0f) << where;
  }
  // Magnitude: 45 deg to the left is half the maximum heading offset (90 deg).
  env.Reset(5);
  env.mutable_state().uav[0] = At(0, 0, 1500, 0.0);
  env.mutable_state().uav[3] = At(1000, 1000, 1500, 0.0, 50);
  HeuristicActions(env, a.data());
  EXPECT_NEAR(a[0], 0.5f, 1e-6);
  // Behind: saturated.
  env.mutable_state().uav[3] = At(-1000, 1, 1500, 0.0, 50);
  HeuristicActions(env, a.data());
  EXPECT_EQ(a[0], 1.0f);
}

TEST(HeuristicTest, IgnoresCapturedEvadersAndIdlesInactivePursuers) {
  const env::Scenario sc = Load("5v2");
  const env::RewardConfig reward;
  env::PursuitEnv env(&sc, &reward);
  env.Reset(3);
  env::EnvState& st = env.mutable_state();
  for (int i = 0; i < 5; ++i) st.uav[i] = At(0, 3000.0 * i, 1500, 0.0);
  st.uav[5] = At(1000, 200, 1500, 0.0, 50);     // near pursuer 0, to its left
  st.uav[6] = At(1000, -3000, 1500, 0.0, 50);   // far, to its right
  std::vector<float> a(5 * env::kActionDim);
  HeuristicActions(env, a.data());
  EXPECT_GT(a[0], 0.0f) << "targets the near evader on the left";
  st.status[5] = env::Status::kCaptured;
  HeuristicActions(env, a.data());
  EXPECT_LT(a[0], 0.0f) << "captured evader ignored: targets the one on the right";
  // An inactive pursuer gets the neutral action.
  st.status[2] = env::Status::kCollided;
  HeuristicActions(env, a.data());
  EXPECT_EQ(a[6], 0.0f);
  EXPECT_EQ(a[7], 0.0f);
  EXPECT_EQ(a[8], 1.0f);
  // The policy object writes the same actions for a batch.
  HeuristicPolicy pol;
  EXPECT_FALSE(pol.needs_observations());
  EXPECT_EQ(pol.name(), "heuristic");
  const env::PursuitEnv* envs[2] = {&env, &env};
  std::vector<float> batch(2 * 5 * env::kActionDim, -7.0f);
  pol.Act(envs, 2, nullptr, batch.data());
  for (int k = 0; k < 5 * env::kActionDim; ++k) {
    EXPECT_EQ(batch[k], a[k]);
    EXPECT_EQ(batch[5 * env::kActionDim + k], a[k]);
  }
}

TEST(HeuristicTest, CatchesAStraightFlyingTarget) {
  // Closed loop: pure pursuit at max speed against a slower evader ends in a capture.
  const env::Scenario sc = Load("3v1_fan");
  const env::RewardConfig reward;
  env::PursuitEnv env(&sc, &reward);
  std::vector<float> a(3 * env::kActionDim), r(3);
  int successes = 0;
  for (uint64_t seed = 0; seed < 10; ++seed) {
    env.Reset(seed);
    while (!env.done()) {
      HeuristicActions(env, a.data());
      env.Step(a.data(), r.data());
    }
    successes += env.stats().success();
  }
  EXPECT_GE(successes, 5);
}

TEST(InterceptTest, LeadsACrossingTargetAndMatchesPurePursuitOnAParkedOne) {
  const env::Scenario sc = Load("3v1_fan");
  const env::RewardConfig reward;
  env::PursuitEnv env(&sc, &reward);
  std::vector<float> pure(3 * env::kActionDim), lead(3 * env::kActionDim);
  env.Reset(5);
  env::EnvState& st = env.mutable_state();
  st.uav[0] = At(0, 0, 1500, 0.0);
  st.uav[1] = At(-5000, 0, 1500, kPi / 2);
  st.uav[2] = At(-5000, 3000, 1500, kPi / 2);
  // Evader 2000 m ahead, crossing to the left (+y) at 50 m/s: the meeting point is to the left of the line
  // of sight, at the angle asin(50/100 * sin 90 deg) = 30 deg for a pursuer at 100 m/s.
  st.uav[3] = At(2000, 0, 1500, kPi / 2, 50);
  HeuristicActions(env, pure.data());
  InterceptActions(env, lead.data());
  EXPECT_NEAR(pure[0], 0.0f, 1e-6);
  EXPECT_NEAR(lead[0] * 90.0, 30.0, 0.01) << "heading offset (deg) toward the meeting point";
  EXPECT_NEAR(lead[1], 0.0f, 1e-6);
  EXPECT_EQ(lead[2], 1.0f);
  // Parked evader (v = 0 is outside the type's limits but makes the point: no lead): the same command.
  st.uav[3] = At(1000, 700, 1800, 0.0, 0.0);
  HeuristicActions(env, pure.data());
  InterceptActions(env, lead.data());
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(lead[k], pure[k], 1e-5) << "component " << k;
}

TEST(InterceptTest, CapturesWherePurePursuitOvershoots) {
  // Closed loop on the paper's fan scenario: lead pursuit succeeds at least as often as pure pursuit.
  const env::Scenario sc = Load("3v1_fan");
  const env::RewardConfig reward;
  env::PursuitEnv env(&sc, &reward);
  std::vector<float> a(3 * env::kActionDim), r(3);
  int pure = 0, lead = 0;
  for (uint64_t seed = 0; seed < 40; ++seed) {
    for (int mode = 0; mode < 2; ++mode) {
      env.Reset(seed);
      while (!env.done()) {
        (mode == 0 ? HeuristicActions : InterceptActions)(env, a.data());
        env.Step(a.data(), r.data());
      }
      (mode == 0 ? pure : lead) += env.stats().success();
    }
  }
  EXPECT_GE(lead, 36);
  EXPECT_GE(lead, pure);
}

}  // namespace
}  // namespace uavpursuit::policy
