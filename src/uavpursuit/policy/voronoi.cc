#include "uavpursuit/policy/voronoi.h"

#include <algorithm>
#include <cmath>

#include "uavpursuit/common/error.h"
#include "uavpursuit/policy/heuristic.h"  // LinesOfSight, PointAlong, LeadPoint, VelocityW
#include "uavpursuit/policy/pn.h"
#include "uavpursuit/policy/registry.h"

namespace uavpursuit::policy {

namespace {

constexpr int kMaxP = env::PursuitEnv::kMaxUavs;

// VoronoiParams::guide_assign: bias[q * n_e + j] for the m pursuers who[0..m) -- pursuer q's k-th guide
// component, times scale and the arena's half width, on its k-th nearest live evader (k < kActionDim); 0 else.
void GuideBias(const env::PursuitEnv& env, int m, const int* who, const float* guide, double scale, double* bias) {
  const env::EnvState& st = env.state();
  const int n_p = env.num_pursuers(), n_e = env.num_evaders();
  const double unit = scale * env.scenario().arena_half_width_m;
  for (int q = 0; q < m; ++q) {
    const sim::UavState& p = st.uav[who[q]];
    double d[kMaxP];
    int order[kMaxP], live = 0;
    for (int j = 0; j < n_e; ++j) {
      bias[q * n_e + j] = 0;
      if (st.status[n_p + j] != env::Status::kActive) continue;
      const sim::UavState& e = st.uav[n_p + j];
      d[j] = std::hypot(std::hypot(e.x_m - p.x_m, e.y_m - p.y_m), e.z_m - p.z_m);
      order[live++] = j;
    }
    std::sort(order, order + live, [&](int a, int b) { return d[a] != d[b] ? d[a] < d[b] : a < b; });
    for (int k = 0; k < std::min(live, env::kActionDim); ++k)
      bias[q * n_e + order[k]] = unit * guide[who[q] * env::kActionDim + k];
  }
}

// The plan for the whole team from `env`'s state as it stands.
void TeamPlan(const env::PursuitEnv& env, const VoronoiParams& params, float* actions, const float* guide,
              double scale) {
  const env::EnvState& st = env.state();
  const env::Scenario& sc = env.scenario();
  const int n_p = env.num_pursuers(), n_e = env.num_evaders();
  const double v_p = sc.pursuer_type.max_speed_mps;
  int who[kMaxP], nearest[kMaxP];
  double r[kMaxP][3];
  const int m = LinesOfSight(env, actions, who, nearest, r);  // neutral actions; the live pursuers
  if (m == 0) return;

  // 1. Balanced nearest-first assignment.
  int assigned[kMaxP], count[kMaxP];
  double dist[kMaxP];
  double bias[kMaxP * kMaxP];
  if (guide != nullptr) GuideBias(env, m, who, guide, scale, bias);
  AssignNearestBalanced(env, m, who, assigned, dist, count, guide != nullptr ? bias : nullptr);

  // 2. Per evader: its cell against its pursuers; edge midpoints as aims.
  const double half = std::max(sc.arena_half_width_m - params.wall_inset_m, 1.0);
  double aim[kMaxP][3];
  for (int j = 0; j < n_e; ++j) {
    if (count[j] == 0) continue;
    const sim::UavState& e = st.uav[n_p + j];
    double ve[3];
    VelocityW(e, ve);
    double ec[2] = {e.x_m + ve[0] * params.lead_s, e.y_m + ve[1] * params.lead_s};
    ec[0] = std::clamp(ec[0], -half, half);
    ec[1] = std::clamp(ec[1], -half, half);
    int group[kMaxP];
    double pxy[kMaxP][2];
    int k = 0;
    for (int q = 0; q < m; ++q) {
      if (assigned[q] != j) continue;
      group[k] = q;
      pxy[k][0] = st.uav[who[q]].x_m, pxy[k][1] = st.uav[who[q]].y_m;
      ++k;
    }
    double vert[kMaxP + 4][2];
    int label[kMaxP + 4];
    const int nv = VoronoiCell(ec, pxy, k, half, vert, label);
    for (int g = 0; g < k; ++g) {
      const int q = group[g];
      const sim::UavState& p = st.uav[who[q]];
      const double d[3] = {e.x_m - p.x_m, e.y_m - p.y_m, e.z_m - p.z_m};
      LeadPoint(d, e, v_p, aim[q]);
      if (dist[q] < params.handover_m) continue;
      // The midpoint of its shared edge (a pursuer's bisector gives at most one edge of a convex cell).
      for (int v = 0; v < nv; ++v) {
        if (label[v] != g) continue;
        const double* a = vert[v];
        const double* b = vert[(v + 1) % nv];
        const double mx = 0.5 * (a[0] + b[0]) - p.x_m, my = 0.5 * (a[1] + b[1]) - p.y_m;
        if (mx * mx + my * my < 1e-6) break;  // on the edge already: keep the intercept aim
        aim[q][0] = mx, aim[q][1] = my, aim[q][2] = e.z_m - p.z_m;
        break;
      }
    }
  }
  PointAlong(env, m, who, aim, actions);
  if (params.endgame_pn) {
    // Within the handover distance: proportional navigation at the nearest evader instead of the lead point.
    bool any = false;
    for (int q = 0; q < m; ++q) any = any || dist[q] < params.handover_m;
    if (!any) return;
    float pn[kMaxP * env::kActionDim];
    PnActions(env, params.nav_constant, PnVariant::kPure, pn);
    for (int q = 0; q < m; ++q)
      if (dist[q] < params.handover_m)
        std::copy_n(pn + who[q] * env::kActionDim, env::kActionDim, actions + who[q] * env::kActionDim);
  }
}

}  // namespace

int VoronoiCell(const double* e, const double (*p)[2], int n, double half_width, double (*vertex)[2], int* label) {
  // Sutherland-Hodgman: the square, clipped by each pursuer's half-plane {x : (p - e) . x <= (|p|^2 - |e|^2) / 2}
  // (the side of the perpendicular bisector holding e). Each output vertex carries the label of the edge
  // leaving it.
  double buf[2][kMaxP + 4][2];
  int lab[2][kMaxP + 4];
  const double h = half_width;
  const double square[4][2] = {{-h, -h}, {h, -h}, {h, h}, {-h, h}};
  int cnt = 4, cur = 0;
  for (int v = 0; v < 4; ++v) {
    buf[0][v][0] = square[v][0], buf[0][v][1] = square[v][1];
    lab[0][v] = -1;
  }
  for (int i = 0; i < n && cnt > 0; ++i) {
    const double nx = p[i][0] - e[0], ny = p[i][1] - e[1];
    if (nx * nx + ny * ny < 1e-12) {  // a pursuer on top of the evader: nothing is closer to the evader
      cnt = 0;
      break;
    }
    const double c = 0.5 * (p[i][0] * p[i][0] + p[i][1] * p[i][1] - e[0] * e[0] - e[1] * e[1]);
    const int nxt = 1 - cur;
    int out = 0;
    for (int v = 0; v < cnt; ++v) {
      const double* a = buf[cur][v];
      const double* b = buf[cur][(v + 1) % cnt];
      const double fa = nx * a[0] + ny * a[1] - c, fb = nx * b[0] + ny * b[1] - c;
      const bool ina = fa <= 0, inb = fb <= 0;
      if (ina) {
        buf[nxt][out][0] = a[0], buf[nxt][out][1] = a[1];
        lab[nxt][out++] = lab[cur][v];
      }
      if (ina != inb) {
        const double t = fa / (fa - fb);
        buf[nxt][out][0] = a[0] + t * (b[0] - a[0]);
        buf[nxt][out][1] = a[1] + t * (b[1] - a[1]);
        // Entering: the rest of the original edge follows; leaving: the bisector follows.
        lab[nxt][out++] = ina ? i : lab[cur][v];
      }
    }
    cnt = out;
    cur = nxt;
  }
  // Drop zero-length edges (a vertex on the clip line is emitted twice).
  int k = 0;
  for (int v = 0; v < cnt; ++v) {
    const double* a = buf[cur][v];
    const double* b = buf[cur][(v + 1) % cnt];
    if (std::fabs(a[0] - b[0]) + std::fabs(a[1] - b[1]) < 1e-9 && cnt > 1) continue;
    vertex[k][0] = a[0], vertex[k][1] = a[1];
    label[k++] = lab[cur][v];
  }
  return k;
}

void VoronoiActions(const env::PursuitEnv& env, const VoronoiParams& params, float* actions, const float* guide,
                    double scale) {
  PlanOnOwnPictures(env, [&](const env::PursuitEnv& e, float* out) { TeamPlan(e, params, out, guide, scale); },
                    actions);
}

VoronoiPolicy::VoronoiPolicy(const VoronoiParams& params) : params_(params) {
  UAVP_CHECK(params.handover_m >= 0 && params.lead_s >= 0 && params.wall_inset_m >= 0 && params.nav_constant > 0);
}

namespace {

MethodInfo VoronoiMethod() {
  MethodInfo m;
  m.name = "voronoi";
  m.kind = MethodKind::kRule;
  m.summary =
      "cooperative Voronoi pursuit: each pursuer flies to the midpoint of the edge it shares with its evader's "
      "Voronoi cell, shrinking the region the evader reaches first (Zhou et al. 2016; not in the paper); "
      "parameters handover_m (800), endgame=pn|intercept, nav_constant (3), lead_s (0), wall_inset_m (0), "
      "guide=none|assign (as a residual's base: the learner biases the assignment instead of adding to the actions)";
  m.rank = 35;
  m.team_size_independent = true;
  m.make_rule = [](const env::Scenario& sc, RuleParams& params) {
    VoronoiParams v;
    v.handover_m = params.Double("handover_m", v.handover_m, 0, 1e6);
    v.lead_s = params.Double("lead_s", v.lead_s, 0, 60);
    v.wall_inset_m = params.Double("wall_inset_m", v.wall_inset_m, 0, sc.arena_half_width_m);
    v.endgame_pn = params.Enum("endgame", {"intercept", "pn"}, v.endgame_pn ? "pn" : "intercept") == "pn";
    v.nav_constant = params.Double("nav_constant", v.nav_constant, 0, 10, /*lo_open=*/true);
    v.guide_assign = params.Enum("guide", {"none", "assign"}, "none") == "assign";
    return std::make_unique<VoronoiPolicy>(v);
  };
  return m;
}

}  // namespace
}  // namespace uavpursuit::policy

UAVP_REGISTER_METHOD(voronoi, uavpursuit::policy::VoronoiMethod())
