// Proportional navigation pursuers (policy/pn.h): the law's direction on open-loop geometries and its
// closed-loop behaviour against a straight-flying target.
#include "uavpursuit/policy/pn.h"

#include <gtest/gtest.h>

#include "rule_test_util.h"

#include <cmath>
#include <string>
#include <vector>

#include "uavpursuit/env/evader.h"
#include "uavpursuit/policy/heuristic.h"
#include "uavpursuit/policy/registry.h"

namespace uavpursuit::policy {
namespace {

using test::kPi;

sim::UavState At(double x, double y, double z, double psi, double v = 100) { return test::UavAt(x, y, z, psi, v); }

env::Scenario Fan() { return env::LoadScenario(std::string(UAVP_SOURCE_DIR) + "/scenarios/3v1_fan.yaml"); }

// Level flight due north at 40 m/s: a non-manoeuvring target.
class StraightEvader final : public env::EvaderModel {
 public:
  sim::AutopilotCommand Command(const env::Scenario&, const env::EnvState&, int, int* level) const override {
    *level = -1;
    sim::AutopilotCommand c;
    c.dx = 0, c.dy = 1, c.dz = 0;
    c.speed_mps = 40;
    c.max_nz = 3;
    return c;
  }
};

// |Omega| = |r x v_r| / |r|^2 of pursuer i to the single evader (rad/s).
double LosRate(const env::PursuitEnv& env, int i) {
  const sim::UavState& p = env.state().uav[i];
  const sim::UavState& e = env.state().uav[env.num_pursuers()];
  auto vel = [](const sim::UavState& s, double* v) {
    v[0] = s.v_mps * std::cos(s.gamma_rad) * std::cos(s.psi_rad);
    v[1] = s.v_mps * std::cos(s.gamma_rad) * std::sin(s.psi_rad);
    v[2] = s.v_mps * std::sin(s.gamma_rad);
  };
  double vp[3], ve[3];
  vel(p, vp);
  vel(e, ve);
  const double r[3] = {e.x_m - p.x_m, e.y_m - p.y_m, e.z_m - p.z_m};
  const double v[3] = {ve[0] - vp[0], ve[1] - vp[1], ve[2] - vp[2]};
  const double c[3] = {r[1] * v[2] - r[2] * v[1], r[2] * v[0] - r[0] * v[2], r[0] * v[1] - r[1] * v[0]};
  const double r2 = r[0] * r[0] + r[1] * r[1] + r[2] * r[2];
  return std::sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2]) / r2;
}

TEST(PnTest, TurnsTowardTheLeadAndHoldsACollisionCourse) {
  const env::Scenario sc = Fan();
  const env::RewardConfig reward;
  env::PursuitEnv env(&sc, &reward);
  std::vector<float> a(3 * env::kActionDim), b(3 * env::kActionDim);
  env.Reset(5);
  env::EnvState& st = env.mutable_state();
  st.uav[0] = At(0, 0, 1500, 0.0);
  st.uav[1] = At(-5000, 0, 1500, kPi / 2);
  st.uav[2] = At(-5000, 3000, 1500, kPi / 2);
  // Evader dead ahead crossing to the left: the LOS turns left, so PN turns left; level, at max speed.
  st.uav[3] = At(2000, 0, 1500, kPi / 2, 50);
  PnActions(env, 3.0, PnVariant::kPure, a.data());
  EXPECT_GT(a[0], 0.0f);
  EXPECT_NEAR(a[1], 0.0f, 1e-6);
  EXPECT_EQ(a[2], 1.0f);
  // A larger N turns harder (not saturated here).
  PnActions(env, 5.0, PnVariant::kPure, b.data());
  EXPECT_GT(b[0], a[0]);
  // True PN turns the same way (V_c = 100 m/s here, V_p = 100 m/s: nearly the same command).
  PnActions(env, 3.0, PnVariant::kTrue, b.data());
  EXPECT_GT(b[0], 0.0f);
  EXPECT_NEAR(b[0], a[0], 0.05);
  // Crossing to the right: mirror image.
  st.uav[3] = At(2000, 0, 1500, -kPi / 2, 50);
  PnActions(env, 3.0, PnVariant::kPure, b.data());
  EXPECT_NEAR(b[0], -a[0], 1e-6);
  // On the collision course (heading at the 30 deg meeting point of a 50 m/s crossing target) the LOS
  // does not rotate: no turn command.
  st.uav[0] = At(0, 0, 1500, kPi / 6);
  st.uav[3] = At(2000, 0, 1500, kPi / 2, 50);
  PnActions(env, 3.0, PnVariant::kPure, a.data());
  EXPECT_NEAR(a[0], 0.0f, 1e-6);
  EXPECT_NEAR(a[1], 0.0f, 1e-6);
  // Not closing (target behind, flying away): pure pursuit, the heuristic's action.
  st.uav[3] = At(-1000, 300, 1700, kPi, 60);
  PnActions(env, 3.0, PnVariant::kPure, a.data());
  HeuristicActions(env, b.data());
  for (int k = 0; k < 3; ++k) EXPECT_EQ(a[k], b[k]) << k;
  // Bounds and determinism.
  PnActions(env, 3.0, PnVariant::kPure, b.data());
  for (size_t k = 0; k < a.size(); ++k) {
    EXPECT_EQ(a[k], b[k]);
    EXPECT_GE(a[k], -1.0f);
    EXPECT_LE(a[k], 1.0f);
  }
}

TEST(PnTest, NullsTheLosRateAndCapturesAStraightTargetBeforePurePursuit) {
  // Pursuer 0 starts heading along the LOS to a target crossing at 40 m/s (the others far behind). Pure
  // pursuit keeps the LOS rotating and ends in a tail chase; PN turns to the lead and nulls the LOS rate.
  const env::Scenario sc = Fan();
  const env::RewardConfig reward;
  const StraightEvader straight;
  env::PursuitEnv env(&sc, &reward, &straight);
  std::vector<float> a(3 * env::kActionDim), r(3);
  double capture_s[2] = {0, 0}, los_20s[2] = {0, 0}, initial = 0;
  for (int mode = 0; mode < 2; ++mode) {
    env.Reset(1);
    env::EnvState& st = env.mutable_state();
    st.uav[0] = At(-2500, -1500, 1500, std::atan2(1500.0, 2500.0), 80);
    st.uav[1] = At(-9000, -9000, 1500, 0.0, 80);
    st.uav[2] = At(-9500, -8500, 1500, 0.0, 80);
    st.uav[3] = At(0, 0, 1500, kPi / 2, 40);
    initial = LosRate(env, 0);
    int decisions = 0;
    while (!env.done()) {
      if (mode == 0) {
        PnActions(env, 3.0, PnVariant::kPure, a.data());
      } else {
        HeuristicActions(env, a.data());
      }
      for (float x : a) {
        ASSERT_GE(x, -1.0f);
        ASSERT_LE(x, 1.0f);
      }
      env.Step(a.data(), r.data());
      if (++decisions == 80) los_20s[mode] = LosRate(env, 0);
    }
    ASSERT_TRUE(env.stats().success()) << "mode " << mode;
    capture_s[mode] = decisions * sc.decision_interval_s;
  }
  EXPECT_LT(los_20s[0], 0.5 * initial) << "PN: LOS rate after 20 s vs at the start (rad/s)";
  EXPECT_GT(los_20s[1], initial) << "pure pursuit: LOS rate after 20 s vs at the start (rad/s)";
  EXPECT_LT(capture_s[0], capture_s[1]) << "capture time (s): PN vs pure pursuit";
}

TEST(PnTest, RegisteredAsARuleAndCapturesOnTheFan) {
  const env::Scenario sc = Fan();
  const MethodInfo* m = MethodRegistry::Global().Find("pn");
  ASSERT_NE(m, nullptr);
  EXPECT_EQ(m->kind, MethodKind::kRule);
  EXPECT_TRUE(m->team_size_independent);
  EXPECT_GT(m->rank, 10);
  EXPECT_LT(m->rank, 100);
  const auto pol = MakePolicy("pn", sc);
  EXPECT_EQ(pol->name(), "pn");
  EXPECT_FALSE(pol->needs_observations());
  EXPECT_EQ(static_cast<const PnPolicy&>(*pol).nav_constant(), 3.0);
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
      for (size_t k = 0; k < a.size(); ++k) ASSERT_EQ(a[k], b[k]);
      env.Step(a.data(), r.data());
    }
    successes += env.stats().success();
  }
  EXPECT_GE(successes, 17);
}

}  // namespace
}  // namespace uavpursuit::policy
