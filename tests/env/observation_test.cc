// Observation blocks (env/spaces.h, env/observation.h): Observe is the block writers' output at the layout's
// offsets, the named features hold what the layout table says, and lost UAVs leave zero blocks.
#include "uavpursuit/env/observation.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "uavpursuit/policy/heuristic.h"

namespace uavpursuit::env {
namespace {

double Dist(const sim::UavState& a, const sim::UavState& b) {
  return std::sqrt((a.x_m - b.x_m) * (a.x_m - b.x_m) + (a.y_m - b.y_m) * (a.y_m - b.y_m) +
                   (a.z_m - b.z_m) * (a.z_m - b.z_m));
}

TEST(ObservationTest, ObserveIsTheBlocksAtTheirOffsets) {
  const Scenario sc = LoadScenario(std::string(UAVP_SOURCE_DIR) + "/scenarios/5v2.yaml");
  const RewardConfig reward;
  PursuitEnv env(&sc, &reward);
  env.Reset(3);
  const int N = sc.num_pursuers, M = sc.num_evaders;
  std::vector<float> a(N * kActionDim), r(N);
  for (int d = 0; d < 5; ++d) {
    policy::HeuristicActions(env, a.data());
    env.Step(a.data(), r.data());
  }
  ASSERT_FALSE(env.done());
  env.mutable_state().status[1] = Status::kCrashed;
  env.mutable_state().status[N + 0] = Status::kCaptured;
  const int D = env.obs_dim();
  ASSERT_EQ(D, ObservationDim(N, M));
  std::vector<float> obs(N * D, -7.0f);
  env.Observe(obs.data());

  const EnvState& st = env.state();
  const ObservationContext ctx(sc, st);
  const float t_frac = static_cast<float>(st.t_s / sc.time_limit_s);
  float block[kRelFeatures];
  for (int i = 0; i < N; ++i) {
    const float* o = obs.data() + i * D;
    EXPECT_EQ(o[kOwnTime], t_frac);
    if (i == 1) {  // lost: only the time
      for (int f = 0; f < D; ++f) {
        if (f != kOwnTime) {
          EXPECT_EQ(o[f], 0.0f) << "feature " << f;
        }
      }
      continue;
    }
    EXPECT_EQ(o[kOwnAlive], 1.0f);
    EXPECT_EQ(o[kOwnSpeed], static_cast<float>(st.uav[i].v_mps / sc.pursuer_type.max_speed_mps));
    for (int j = 0; j < M; ++j) {
      EvaderFeatures(ctx, i, j, block);
      for (int f = 0; f < kEvaderFeatures; ++f) EXPECT_EQ(o[EvaderOffset(j) + f], block[f]) << i << " " << j;
      EXPECT_EQ(block[kRelPresent], j == 0 ? 0.0f : 1.0f);
    }
    EXPECT_NEAR(o[EvaderOffset(1) + kRelDistance], Dist(st.uav[i], st.uav[N + 1]) / ctx.distance_scale_m, 1e-6);
    for (int k = 0; k < N; ++k) {
      if (k == i) continue;
      TeammateFeatures(ctx, i, k, block);
      const float* m = o + MateOffset(M, MateSlot(i, k));
      for (int f = 0; f < kMateFeatures; ++f) EXPECT_EQ(m[f], block[f]) << i << " " << k;
      if (k == 1) {
        for (int f = 0; f < kMateFeatures; ++f) EXPECT_EQ(m[f], 0.0f) << "lost teammate";
      } else {
        EXPECT_EQ(m[kRelPresent], 1.0f);
        EXPECT_NEAR(m[kRelDistance], Dist(st.uav[i], st.uav[k]) / ctx.distance_scale_m, 1e-6);
        const double los_norm = std::hypot(m[kRelLosX], m[kRelLosY], m[kRelLosZ]);
        EXPECT_NEAR(los_norm, 1.0, 1e-6);
      }
    }
  }
}

}  // namespace
}  // namespace uavpursuit::env
