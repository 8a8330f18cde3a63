// Rule-based heuristic pursuer (the paper's baseline, its ref. [35]): each pursuer selects the closest live
// evader and flies straight at it (pure pursuit) at maximum speed, turning as hard as its overloads allow.
#pragma once

#include <algorithm>

#include "uavpursuit/env/pursuit_env.h"
#include "uavpursuit/policy/pursuer_policy.h"

namespace uavpursuit::policy {

/// Writes num_pursuers * kActionDim heuristic actions for one env.
void HeuristicActions(const env::PursuitEnv& env, float* actions);
/// Intercept (lead) pursuit, a stronger rule-based reference than the paper's: each pursuer aims at the point
/// where it would meet its nearest evader if that evader kept its current velocity and the pursuer flew at
/// maximum speed (the earliest positive root of |r + v_e t| = v_max t), at maximum speed; pure pursuit when
/// the evader is as fast as the pursuer. Not in the paper; `uavpursuit eval --policy intercept`.
void InterceptActions(const env::PursuitEnv& env, float* actions);

// ---- Shared by the rules (heuristic, intercept, pn, encircle, voronoi) ----
/// Sets every pursuer's action to (0, 0, max speed) and lists the live pursuers with a live target: who[q],
/// its nearest evader's UAV index target[q] and the line of sight r[q] to it (world frame, m). Returns how
/// many (<= num_pursuers). The arrays hold at least num_pursuers entries.
int LinesOfSight(const env::PursuitEnv& env, float* actions, int* who, int* target, double (*r)[3]);
/// Points pursuer who[q] along aim[q] (world frame, any length > 0), q < m: writes its heading offset and
/// flight-path angle actions (speed untouched). The azimuths (in [0, m)) and elevations (in [m, 2m)) go
/// through one FastAtan2Many call (bitwise the scalar values).
void PointAlong(const env::PursuitEnv& env, int m, const int* who, const double (*aim)[3], float* actions);

/// A UAV's velocity in the world frame (m/s).
void VelocityW(const sim::UavState& s, double* v);
/// The intercept aim: out = r + v_e t, the point where a pursuer at top speed v_p meets evader `e` (line of
/// sight r) if it keeps its velocity -- the earliest positive root of |r + v_e t| = v_p t; out = r when the
/// evader is not slower. out may be r.
void LeadPoint(const double* r, const sim::UavState& e, double v_p, double* out);

/// Balanced nearest-first assignment of the m pursuers who[0..m) (from LinesOfSight) to the live evaders:
/// pairs in order of 3D distance (ties: lower q, then lower evader), at most ceil(m / live evaders) pursuers
/// per evader. Writes assigned[q] (evader index 0..n_e, -1 none), dist[q] (m, to that evader) and count[j]
/// (pursuers per evader; zeroed first, num_evaders entries). The cooperative rules (encircle, voronoi) share it.
/// `bias` (optional, m * num_evaders, m): subtracted from pair (q, j)'s distance when the pairs are ordered.
void AssignNearestBalanced(const env::PursuitEnv& env, int m, const int* who, int* assigned, double* dist,
                           int* count, const double* bias = nullptr);

/// A cooperative rule through the channel: with the perfect channel `team_plan(env, actions)` once; otherwise
/// every active pursuer runs `team_plan` on its own picture of the team -- itself as it is, each teammate as
/// last heard of (env::PursuitEnv::TeammateState), teammates it holds nothing of left out -- and flies its own
/// part of that plan; a lost pursuer gets (0, 0, 1) as LinesOfSight writes. Two pursuers may plan differently.
/// `TeamPlan`: any callable (const env::PursuitEnv&, float* actions).
template <class TeamPlan>
void PlanOnOwnPictures(const env::PursuitEnv& env, const TeamPlan& team_plan, float* actions) {
  if (env.perfect_channel()) {
    team_plan(env, actions);
    return;
  }
  const int n_p = env.num_pursuers();
  env::PursuitEnv view = env;
  env::EnvState& vs = view.mutable_state();
  const env::EnvState& st = env.state();
  float plan[env::PursuitEnv::kMaxUavs * env::kActionDim];
  for (int i = 0; i < n_p; ++i) {
    float* a = actions + i * env::kActionDim;
    if (st.status[i] != env::Status::kActive) {
      a[0] = 0, a[1] = 0, a[2] = 1;
      continue;
    }
    for (int k = 0; k < n_p; ++k) {
      vs.uav[k] = st.uav[k];
      vs.status[k] = st.status[k];
      if (k == i) continue;
      int age;
      vs.status[k] = env.TeammateState(i, k, &vs.uav[k], &age) ? env::Status::kActive : env::Status::kCollided;
    }
    team_plan(view, plan);
    std::copy_n(plan + i * env::kActionDim, env::kActionDim, a);
  }
}

class HeuristicPolicy : public StateRulePolicy {
 public:
  std::unique_ptr<PursuerPolicy> Clone() const override { return std::make_unique<HeuristicPolicy>(); }
  std::string name() const override { return "heuristic"; }

 private:
  void ActOne(const env::PursuitEnv& env, float* actions) const override { HeuristicActions(env, actions); }
};

class InterceptPolicy : public StateRulePolicy {
 public:
  std::unique_ptr<PursuerPolicy> Clone() const override { return std::make_unique<InterceptPolicy>(); }
  std::string name() const override { return "intercept"; }

 private:
  void ActOne(const env::PursuitEnv& env, float* actions) const override { InterceptActions(env, actions); }
};

}  // namespace uavpursuit::policy
