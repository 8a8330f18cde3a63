#include "uavpursuit/policy/encircle.h"

#include <algorithm>
#include <cmath>

#include "uavpursuit/common/error.h"
#include "uavpursuit/policy/heuristic.h"  // LinesOfSight, PointAlong, LeadPoint
#include "uavpursuit/policy/registry.h"

namespace uavpursuit::policy {

namespace {

constexpr int kMaxP = env::PursuitEnv::kMaxUavs;
constexpr double kTwoPi = 6.283185307179586;

// The plan for the whole team from `env`'s state as it stands (EncircleActions with the perfect channel).
void TeamPlan(const env::PursuitEnv& env, const EncircleParams& params, float* actions) {
  const env::EnvState& st = env.state();
  const int n_p = env.num_pursuers(), n_e = env.num_evaders();
  const double v_p = env.scenario().pursuer_type.max_speed_mps;
  int who[kMaxP], target[kMaxP];
  double r[kMaxP][3];
  const int m = LinesOfSight(env, actions, who, target, r);
  if (m == 0) return;

  // 1. Balanced nearest-first assignment.
  int assigned[kMaxP], count[kMaxP];
  double dist[kMaxP];
  AssignNearestBalanced(env, m, who, assigned, dist, count);

  // 2.-3. Slots per evader and aim points.
  double aim[kMaxP][3];
  int group[kMaxP];
  double bearing[kMaxP];
  for (int j = 0; j < n_e; ++j) {
    if (count[j] == 0) continue;
    const sim::UavState& e = st.uav[n_p + j];
    int k = 0;
    for (int q = 0; q < m; ++q) {
      if (assigned[q] != j) continue;
      const sim::UavState& p = st.uav[who[q]];
      group[k] = q;
      bearing[q] = std::atan2(p.y_m - e.y_m, p.x_m - e.x_m);
      ++k;
    }
    std::sort(group, group + k,
              [&](int a, int b) { return bearing[a] != bearing[b] ? bearing[a] < bearing[b] : a < b; });
    double sx = 0, sy = 0;
    for (int s = 0; s < k; ++s) {
      const double off = bearing[group[s]] - kTwoPi * s / k;
      sx += std::cos(off), sy += std::sin(off);
    }
    const double phi0 = (sx == 0 && sy == 0) ? bearing[group[0]] : std::atan2(sy, sx);
    for (int s = 0; s < k; ++s) {
      const int q = group[s];
      const double d[3] = {e.x_m - st.uav[who[q]].x_m, e.y_m - st.uav[who[q]].y_m, e.z_m - st.uav[who[q]].z_m};
      LeadPoint(d, e, v_p, aim[q]);
      if (k == 1 || dist[q] < params.handover_m) continue;
      const double rad = std::min(params.radius_fraction * dist[q], params.max_radius_m);
      const double slot = phi0 + kTwoPi * s / k;
      aim[q][0] += rad * std::cos(slot);
      aim[q][1] += rad * std::sin(slot);
    }
  }
  PointAlong(env, m, who, aim, actions);
}

}  // namespace

void EncircleActions(const env::PursuitEnv& env, const EncircleParams& params, float* actions) {
  PlanOnOwnPictures(env, [&](const env::PursuitEnv& e, float* out) { TeamPlan(e, params, out); }, actions);
}

EncirclePolicy::EncirclePolicy(const EncircleParams& params) : params_(params) {
  UAVP_CHECK(params.radius_fraction >= 0 && params.radius_fraction <= 1);
  UAVP_CHECK(params.max_radius_m >= 0 && params.handover_m >= 0);
}

namespace {

MethodInfo EncircleMethod() {
  MethodInfo m;
  m.name = "encircle";
  m.kind = MethodKind::kRule;
  m.summary =
      "cooperative encirclement: evenly spread bearing slots on a shrinking circle, then intercept (not in the paper); "
      "parameters radius_fraction, max_radius_m, handover_m";
  m.rank = 30;
  m.team_size_independent = true;
  m.make_rule = [](const env::Scenario&, RuleParams& params) {
    EncircleParams e;
    e.radius_fraction = params.Double("radius_fraction", e.radius_fraction, 0, 1);
    e.max_radius_m = params.Double("max_radius_m", e.max_radius_m, 0, 1e6);
    e.handover_m = params.Double("handover_m", e.handover_m, 0, 1e6);
    return std::make_unique<EncirclePolicy>(e);
  };
  return m;
}

}  // namespace
}  // namespace uavpursuit::policy

UAVP_REGISTER_METHOD(encircle, uavpursuit::policy::EncircleMethod())
