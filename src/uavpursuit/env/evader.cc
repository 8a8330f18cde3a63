#include "uavpursuit/env/evader.h"

#include <algorithm>
#include <cmath>

#include "uavpursuit/env/learned_evader.h"

namespace uavpursuit::env {
namespace {
constexpr double kDeg = 3.14159265358979323846 / 180.0;
}

sim::AutopilotCommand ThreatAwareEvader::Command(const Scenario& sc, const EnvState& state, int k,
                                                int* level) const {
  return EvaderCommand(sc, state, k, level);
}

const EvaderModel& DefaultEvaderModel() {
  static const ThreatAwareEvader kThreatAware;
  return kThreatAware;
}

const EvaderModel& ScenarioEvaderModel(const Scenario& sc) {
  static const GapSeekingEvader kGapSeeking;
  static const LearnedEvader kLearned;
  switch (sc.evader_model) {
    case EvaderModelKind::kGapSeeking: return kGapSeeking;
    case EvaderModelKind::kLearned: return kLearned;
    case EvaderModelKind::kThreatTable: break;
  }
  return DefaultEvaderModel();
}

sim::AutopilotCommand GapSeekingEvader::Command(const Scenario& sc, const EnvState& state, int k,
                                               int* level) const {
  // The table's command gives the level, its speed, vertical rule, overload cap and the wall handling.
  sim::AutopilotCommand c = EvaderCommand(sc, state, k, level);
  const ThreatLevel& L = sc.threat_levels[*level];
  if (L.heading != HeadingRule::kFlee) return c;  // keep course, or the break turn (a juke) up close
  const sim::UavState& s = state.uav[k];
  constexpr double kTwoPi = 6.283185307179586;
  constexpr int kHeadings = 72;
  const double v_e = std::max(L.speed_mps * state.draw.evader_speed_scale, 1.0);  // the episode's scale
  const double v_p = sc.pursuer_type.max_speed_mps;
  const double R = sc.capture_radius_m, R2 = sc.evader_gap_radius_m * sc.evader_gap_radius_m;
  const double A = sc.arena_half_width_m, inner = A - sc.evader_wall_margin_m;
  int threats[PursuitEnv::kMaxUavs];
  int n = 0;
  for (int i = 0; i < sc.num_pursuers; ++i) {
    if (state.status[i] != Status::kActive) continue;
    const double dx = state.uav[i].x_m - s.x_m, dy = state.uav[i].y_m - s.y_m, dz = state.uav[i].z_m - s.z_m;
    if (dx * dx + dy * dy + dz * dz <= R2) threats[n++] = i;
  }
  if (n == 0) return c;
  // Score of a heading u: the earliest time any threat at full speed could meet the evader flying straight
  // along u at the level's speed (|e + v_e u t - p| = v_p t + R), capped by the time to the wall margin.
  double best = -1, best_psi = s.psi_rad;
  for (int h = 0; h < kHeadings; ++h) {
    const double psi = s.psi_rad + kTwoPi * ((h + 1) / 2) / kHeadings * (h % 2 ? 1 : -1);  // nearest turns first
    const double ux = std::cos(psi), uy = std::sin(psi);
    double t_wall = 1e9;
    if (ux > 1e-9) t_wall = std::min(t_wall, (inner - s.x_m) / (v_e * ux));
    if (ux < -1e-9) t_wall = std::min(t_wall, (-inner - s.x_m) / (v_e * ux));
    if (uy > 1e-9) t_wall = std::min(t_wall, (inner - s.y_m) / (v_e * uy));
    if (uy < -1e-9) t_wall = std::min(t_wall, (-inner - s.y_m) / (v_e * uy));
    double score = std::max(t_wall, 0.0);
    for (int q = 0; q < n && score > best; ++q) {
      const sim::UavState& p = state.uav[threats[q]];
      const double dx = s.x_m - p.x_m, dy = s.y_m - p.y_m, dz = s.z_m - p.z_m;
      const double qa = v_e * v_e - v_p * v_p;
      const double qb = 2 * (v_e * (dx * ux + dy * uy) - v_p * R);
      const double qc = dx * dx + dy * dy + dz * dz - R * R;
      double t = 1e9;
      if (qc <= 0) {
        t = 0;
      } else if (qa < -1e-9) {
        t = (-qb - std::sqrt(std::max(qb * qb - 4 * qa * qc, 0.0))) / (2 * qa);
      } else {  // evader not slower: caught only if the pursuer is ahead (a root exists)
        const double disc = qb * qb - 4 * qa * qc;
        if (disc >= 0 && std::fabs(qa) > 1e-9) {
          const double t1 = (-qb - std::sqrt(disc)) / (2 * qa), t2 = (-qb + std::sqrt(disc)) / (2 * qa);
          const double lo = std::min(t1, t2);
          if (lo > 0) t = lo;
        } else if (std::fabs(qa) <= 1e-9 && qb < 0) {
          t = -qc / qb;
        }
      }
      score = std::min(score, t);
    }
    if (score > best + 1e-9) {
      best = score;
      best_psi = psi;
    }
  }
  const double best_mid = best_psi;
  // Replace the horizontal direction (blended back inside near a wall, as the table does), keep the vertical
  // component of the table's command.
  double hx = std::cos(best_mid), hy = std::sin(best_mid);
  BlendInsideArena(sc, s, &hx, &hy);
  const double h = std::sqrt(std::max(0.0, 1.0 - c.dz * c.dz));
  c.dx = h * hx;
  c.dy = h * hy;
  return c;
}

void BlendInsideArena(const Scenario& sc, const sim::UavState& s, double* hx, double* hy) {
  const double m = sc.evader_wall_margin_m;
  if (!(m > 0)) return;
  const double A = sc.arena_half_width_m;
  const double wx = std::clamp((std::fabs(s.x_m) - (A - m)) / m, 0.0, 1.0);
  const double wy = std::clamp((std::fabs(s.y_m) - (A - m)) / m, 0.0, 1.0);
  *hx -= 2.0 * wx * (s.x_m > 0 ? 1.0 : -1.0);
  *hy -= 2.0 * wy * (s.y_m > 0 ? 1.0 : -1.0);
  const double hn = std::sqrt(*hx * *hx + *hy * *hy);
  if (hn > 1e-9) {
    *hx /= hn;
    *hy /= hn;
  }
}

double LimitGammaNearFloorAndCeiling(const Scenario& sc, const sim::UavState& s, double gamma) {
  const double m = sc.evader_wall_margin_m;
  if (!(m > 0)) return gamma;
  const double floor_w = std::clamp((sc.altitude_floor_m + m - s.z_m) / m, 0.0, 1.0);
  const double ceil_w = std::clamp((s.z_m - (sc.arena_ceiling_m - m)) / m, 0.0, 1.0);
  const double g_lim = 0.9 * sc.evader_type.max_gamma_rad;
  if (floor_w > 0) gamma = std::max(gamma, (2.0 * floor_w - 1.0) * g_lim);
  if (ceil_w > 0) gamma = std::min(gamma, -(2.0 * ceil_w - 1.0) * g_lim);
  return gamma;
}

int ThreatLevelIndex(const Scenario& sc, double d_m) {
  const int n = static_cast<int>(sc.threat_levels.size());
  for (int l = 0; l < n; ++l)
    if (d_m < sc.threat_levels[l].below_m) return l;
  return n - 1;
}

sim::Control EvaderControl(const Scenario& sc, const sim::AutopilotGains& gains, const EnvState& state,
                           int k, int* level) {
  const sim::AutopilotCommand c = EvaderCommand(sc, state, k, level);
  return sim::Autopilot(ScaledEvaderType(sc, state.draw), gains, state.uav[k], c.dx, c.dy, c.dz, c.speed_mps,
                        c.max_nz, sc.decision_interval_s);
}

sim::AutopilotCommand EvaderCommand(const Scenario& sc, const EnvState& state, int k, int* level) {
  const sim::UavState& s = state.uav[k];
  const int n_p = sc.num_pursuers;
  // Nearest live pursuer.
  int near = -1;
  double d = 1e300;
  for (int i = 0; i < n_p; ++i) {
    if (state.status[i] != Status::kActive) continue;
    const double dx = s.x_m - state.uav[i].x_m, dy = s.y_m - state.uav[i].y_m, dz = s.z_m - state.uav[i].z_m;
    const double di = std::sqrt(dx * dx + dy * dy + dz * dz);
    if (di < d) {
      d = di;
      near = i;
    }
  }
  const int l = ThreatLevelIndex(sc, d);
  *level = l;
  const ThreatLevel& L = sc.threat_levels[l];

  // Horizontal desired direction (hx, hy), unit.
  double hx = std::cos(s.psi_rad), hy = std::sin(s.psi_rad);
  double rz = 0;  // pursuer altitude relative to the evader (m)
  if (near >= 0 && L.heading != HeadingRule::kKeep) {
    const sim::UavState& p = state.uav[near];
    double ax = s.x_m - p.x_m, ay = s.y_m - p.y_m;  // away from the pursuer
    const double an = std::sqrt(ax * ax + ay * ay);
    if (an > 1e-6) {
      ax /= an;
      ay /= an;
      if (L.heading == HeadingRule::kFlee) {
        hx = ax;
        hy = ay;
      } else {
        // Break: offset from the away direction, to the side needing the smaller turn from the current heading.
        const double off = L.break_offset_deg * kDeg;
        const double c = std::cos(off), sn = std::sin(off);
        const double lx = c * ax - sn * ay, ly = sn * ax + c * ay;   // rotated left (+)
        const double rx = c * ax + sn * ay, ry = -sn * ax + c * ay;  // rotated right (-)
        const double cur_x = std::cos(s.psi_rad), cur_y = std::sin(s.psi_rad);
        if (lx * cur_x + ly * cur_y >= rx * cur_x + ry * cur_y) {
          hx = lx;
          hy = ly;
        } else {
          hx = rx;
          hy = ry;
        }
      }
    }
  }
  if (near >= 0) rz = state.uav[near].z_m - s.z_m;

  // Vertical rule.
  double gamma = 0;
  switch (L.vertical) {
    case VerticalRule::kLevel: gamma = 0; break;
    case VerticalRule::kHold: gamma = s.gamma_rad; break;
    case VerticalRule::kAway: gamma = (rz > 0 ? -1.0 : 1.0) * L.gamma_deg * kDeg; break;
    case VerticalRule::kClimb: gamma = L.gamma_deg * kDeg; break;
    case VerticalRule::kDive: gamma = -L.gamma_deg * kDeg; break;
  }

  // Stay inside the arena: blend toward the centre near the walls, pull up near the floor, down near the ceiling.
  BlendInsideArena(sc, s, &hx, &hy);
  gamma = LimitGammaNearFloorAndCeiling(sc, s, gamma);

  const double cg = std::cos(gamma);
  sim::AutopilotCommand c;
  c.dx = cg * hx;
  c.dy = cg * hy;
  c.dz = std::sin(gamma);
  // The episode's scale factors (`randomize:`, EnvState::draw; exactly 1 without it, so the same bits).
  c.speed_mps = L.speed_mps * state.draw.evader_speed_scale;
  c.max_nz = L.max_nz * state.draw.evader_agility_scale;
  return c;
}

}  // namespace uavpursuit::env
