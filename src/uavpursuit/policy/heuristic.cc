#include "uavpursuit/policy/heuristic.h"

#include "uavpursuit/sim/fast_math.h"

#include <algorithm>
#include <cmath>

namespace uavpursuit::policy {

void HeuristicActions(const env::PursuitEnv& env, float* actions) {
  const env::Scenario& sc = env.scenario();
  const env::EnvState& st = env.state();
  const int n_p = env.num_pursuers();
  for (int i = 0; i < n_p; ++i) {
    float* a = actions + i * env::kActionDim;
    a[0] = 0;
    a[1] = 0;
    a[2] = 1;  // maximum speed
    if (st.status[i] != env::Status::kActive) continue;
    double d;
    const int j = env.NearestEvader(i, &d);
    if (j < 0) continue;
    const sim::UavState& p = st.uav[i];
    const sim::UavState& e = st.uav[n_p + j];
    const double rx = e.x_m - p.x_m, ry = e.y_m - p.y_m, rz = e.z_m - p.z_m;
    // Pure pursuit: point the velocity along the line of sight.
    const double dpsi = sim::WrapPi(sim::FastAtan2(ry, rx) - p.psi_rad);
    const double elev = sim::FastAtan2(rz, std::sqrt(rx * rx + ry * ry));
    a[0] = static_cast<float>(std::clamp(dpsi / env::kMaxHeadingOffset_rad, -1.0, 1.0));
    a[1] = static_cast<float>(std::clamp(elev / sc.pursuer_type.max_gamma_rad, -1.0, 1.0));
  }
}

void AddHeuristicActions(const env::PursuitEnv& env, float* actions) {
  constexpr int kMax = env::PursuitEnv::kMaxUavs * env::kActionDim;
  float h[kMax];
  HeuristicActions(env, h);
  const int n = env.num_pursuers() * env::kActionDim;
  for (int k = 0; k < n; ++k) actions[k] = std::clamp(actions[k] + h[k], -1.0f, 1.0f);
}

void HeuristicPolicy::Act(const env::PursuitEnv* const* envs, int n, const float*, float* actions) {
  for (int b = 0; b < n; ++b) {
    HeuristicActions(*envs[b], actions + static_cast<size_t>(b) * envs[b]->num_pursuers() * env::kActionDim);
  }
}

}  // namespace uavpursuit::policy
