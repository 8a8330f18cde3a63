#include "uavpursuit/policy/heuristic.h"

#include "uavpursuit/policy/registry.h"

#include "uavpursuit/sim/autopilot.h"  // FastAtan2Many
#include "uavpursuit/sim/fast_math.h"

#include <algorithm>
#include <cmath>

namespace uavpursuit::policy {

namespace {
constexpr int kMaxP = env::PursuitEnv::kMaxUavs;
}  // namespace

int LinesOfSight(const env::PursuitEnv& env, float* actions, int* who, int* target, double (*r)[3]) {
  const env::EnvState& st = env.state();
  const int n_p = env.num_pursuers();
  int m = 0;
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
    who[m] = i;
    target[m] = n_p + j;
    r[m][0] = e.x_m - p.x_m, r[m][1] = e.y_m - p.y_m, r[m][2] = e.z_m - p.z_m;
    ++m;
  }
  return m;
}

void PointAlong(const env::PursuitEnv& env, int m, const int* who, const double (*aim)[3], float* actions) {
  if (m == 0) return;
  const env::EnvState& st = env.state();
  double ys[2 * kMaxP] = {}, xs[2 * kMaxP] = {}, angles[2 * kMaxP];  // zeroed: -Wmaybe-uninitialized
  for (int q = 0; q < m; ++q) {
    ys[q] = aim[q][1], xs[q] = aim[q][0];
    ys[m + q] = aim[q][2], xs[m + q] = std::sqrt(aim[q][0] * aim[q][0] + aim[q][1] * aim[q][1]);
  }
  sim::FastAtan2Many(2 * m, ys, xs, angles);
  for (int q = 0; q < m; ++q) {
    const int i = who[q];
    float* a = actions + i * env::kActionDim;
    const double dpsi = sim::WrapPi(angles[q] - st.uav[i].psi_rad);
    const double elev = angles[m + q];
    a[0] = static_cast<float>(std::clamp(dpsi / env::kMaxHeadingOffset_rad, -1.0, 1.0));
    a[1] = static_cast<float>(std::clamp(elev / env.scenario().pursuer_type.max_gamma_rad, -1.0, 1.0));
  }
}

void HeuristicActions(const env::PursuitEnv& env, float* actions) {
  // Pure pursuit: point the velocity along the line of sight.
  int who[kMaxP], target[kMaxP];
  double r[kMaxP][3];
  const int m = LinesOfSight(env, actions, who, target, r);
  PointAlong(env, m, who, r, actions);
}

void InterceptActions(const env::PursuitEnv& env, float* actions) {
  const env::EnvState& st = env.state();
  const double v_p = env.scenario().pursuer_type.max_speed_mps;
  int who[kMaxP], target[kMaxP];
  double r[kMaxP][3];
  const int m = LinesOfSight(env, actions, who, target, r);
  for (int q = 0; q < m; ++q) LeadPoint(r[q], st.uav[target[q]], v_p, r[q]);
  PointAlong(env, m, who, r, actions);
}

void VelocityW(const sim::UavState& s, double* v) {
  const double cg = std::cos(s.gamma_rad);
  v[0] = s.v_mps * cg * std::cos(s.psi_rad);
  v[1] = s.v_mps * cg * std::sin(s.psi_rad);
  v[2] = s.v_mps * std::sin(s.gamma_rad);
}

void LeadPoint(const double* r, const sim::UavState& e, double v_p, double* out) {
  double ve[3];
  VelocityW(e, ve);
  // (|v_e|^2 - v_p^2) t^2 + 2 (r . v_e) t + |r|^2 = 0 with a < 0 < c: one positive root; aim at r + v_e t.
  const double qa = ve[0] * ve[0] + ve[1] * ve[1] + ve[2] * ve[2] - v_p * v_p;
  const double qb = 2 * (r[0] * ve[0] + r[1] * ve[1] + r[2] * ve[2]);
  const double qc = r[0] * r[0] + r[1] * r[1] + r[2] * r[2];
  for (int k = 0; k < 3; ++k) out[k] = r[k];
  if (qa < -1e-9) {
    const double t = (-qb - std::sqrt(std::max(qb * qb - 4 * qa * qc, 0.0))) / (2 * qa);
    if (t > 0) {
      for (int k = 0; k < 3; ++k) out[k] += ve[k] * t;
    }
  }
}

void AssignNearestBalanced(const env::PursuitEnv& env, int m, const int* who, int* assigned, double* dist,
                           int* count, const double* bias) {
  struct Pair {
    double d;
    int q, j;  // index into the LinesOfSight list, evader index (0..n_e)
    double key;  // what orders the pairs: d, less the bias
  };
  constexpr int kMaxP = env::PursuitEnv::kMaxUavs;
  const env::EnvState& st = env.state();
  const int n_p = env.num_pursuers(), n_e = env.num_evaders();
  Pair pairs[kMaxP * kMaxP];
  int np = 0, live_e = 0;
  for (int j = 0; j < n_e; ++j) {
    count[j] = 0;
    if (st.status[n_p + j] != env::Status::kActive) continue;
    ++live_e;
    const sim::UavState& e = st.uav[n_p + j];
    for (int q = 0; q < m; ++q) {
      const sim::UavState& p = st.uav[who[q]];
      const double dx = e.x_m - p.x_m, dy = e.y_m - p.y_m, dz = e.z_m - p.z_m;
      const double d = std::sqrt(dx * dx + dy * dy + dz * dz);
      pairs[np++] = {d, q, j, bias != nullptr ? d - bias[q * n_e + j] : d};
    }
  }
  std::fill(assigned, assigned + m, -1);
  std::fill(dist, dist + m, 0.0);
  if (live_e == 0) return;
  std::sort(pairs, pairs + np, [](const Pair& a, const Pair& b) {
    if (a.key != b.key) return a.key < b.key;
    return a.q != b.q ? a.q < b.q : a.j < b.j;
  });
  const int cap = (m + live_e - 1) / live_e;
  for (int k = 0, left = m; k < np && left > 0; ++k) {
    const Pair& pr = pairs[k];
    if (assigned[pr.q] >= 0 || count[pr.j] >= cap) continue;
    assigned[pr.q] = pr.j;
    dist[pr.q] = pr.d;
    ++count[pr.j];
    --left;
  }
}

namespace {

MethodInfo HeuristicMethod() {
  MethodInfo m;
  m.name = "heuristic";
  m.kind = MethodKind::kRule;
  m.summary = "the paper's rule-based baseline: pure pursuit of the nearest evader at maximum speed";
  m.rank = 0;
  m.team_size_independent = true;
  m.make_rule = [](const env::Scenario&, RuleParams&) { return std::make_unique<HeuristicPolicy>(); };
  return m;
}

MethodInfo InterceptMethod() {
  MethodInfo m;
  m.name = "intercept";
  m.kind = MethodKind::kRule;
  m.summary = "lead pursuit: fly at the nearest evader's constant-velocity intercept point (not in the paper)";
  m.rank = 10;
  m.team_size_independent = true;
  m.make_rule = [](const env::Scenario&, RuleParams&) { return std::make_unique<InterceptPolicy>(); };
  return m;
}

}  // namespace
}  // namespace uavpursuit::policy

UAVP_REGISTER_METHOD(heuristic, uavpursuit::policy::HeuristicMethod())
UAVP_REGISTER_METHOD(intercept, uavpursuit::policy::InterceptMethod())
