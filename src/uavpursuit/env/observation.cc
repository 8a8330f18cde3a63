// The observation code of the env: the block writers and PursuitEnv::Observe, in one translation unit so that
// the per-block calls inline.
#include "uavpursuit/env/observation.h"

#include <algorithm>
#include <cmath>

#include "uavpursuit/common/error.h"
#include "uavpursuit/sim/fast_math.h"

namespace uavpursuit::env {
namespace {

// Relative block of UAV k in pursuer i's heading frame (x forward-horizontal, y left, z up).
void RelativeFeatures(const ObservationContext& ctx, int i, int k, double prox_scale, float* b) {
  const sim::UavState& s = ctx.state.uav[i];
  const sim::UavState& q = ctx.state.uav[k];
  const UavKinematics& ks = ctx.kin[i];
  const UavKinematics& kq = ctx.kin[k];
  const double cp = ks.cos_psi, sp = ks.sin_psi;
  const double vmax = ctx.speed_scale_mps;
  const double rx = q.x_m - s.x_m, ry = q.y_m - s.y_m, rz = q.z_m - s.z_m;
  const double d = std::sqrt(rx * rx + ry * ry + rz * rz);
  const double inv = d > 1e-9 ? 1.0 / d : 0.0;
  const double wx = kq.v_W[0] - ks.v_W[0], wy = kq.v_W[1] - ks.v_W[1], wz = kq.v_W[2] - ks.v_W[2];
  b[kRelLosX] = static_cast<float>((cp * rx + sp * ry) * inv);
  b[kRelLosY] = static_cast<float>((-sp * rx + cp * ry) * inv);
  b[kRelLosZ] = static_cast<float>(rz * inv);
  b[kRelDistance] = static_cast<float>(d / ctx.distance_scale_m);
  b[kRelProximity] = static_cast<float>(std::exp(-d / prox_scale));
  b[kRelVelX] = static_cast<float>((cp * wx + sp * wy) / vmax);
  b[kRelVelY] = static_cast<float>((-sp * wx + cp * wy) / vmax);
  b[kRelVelZ] = static_cast<float>(wz / vmax);
  b[kRelPresent] = 1.0f;
}

}  // namespace

ObservationContext::ObservationContext(const Scenario& scenario, const EnvState& env_state)
    : sc(scenario),
      state(env_state),
      time_fraction(env_state.t_s / scenario.time_limit_s),
      speed_scale_mps(scenario.pursuer_type.max_speed_mps),
      distance_scale_m(2.0 * scenario.init.distance_m.second),
      evader_proximity_m(10.0 * scenario.capture_radius_m),
      mate_proximity_m(20.0 * std::max(scenario.collision_radius_m, 5.0)) {
  const int n = static_cast<int>(env_state.uav.size());
  UAVP_DCHECK(n <= PursuitEnv::kMaxUavs);
  for (int k = 0; k < n; ++k) {
    const sim::UavState& q = env_state.uav[k];
    double sg, cg;
    UavKinematics& c = kin[k];
    sim::FastSinCos(q.gamma_rad, &sg, &cg);
    sim::FastSinCos(q.psi_rad, &c.sin_psi, &c.cos_psi);
    c.v_W[0] = q.v_mps * cg * c.cos_psi;
    c.v_W[1] = q.v_mps * cg * c.sin_psi;
    c.v_W[2] = q.v_mps * sg;
  }
}

void OwnFeatures(const ObservationContext& ctx, int i, float* o) {
  const Scenario& sc = ctx.sc;
  const float time = static_cast<float>(ctx.time_fraction);
  if (ctx.state.status[i] != Status::kActive) {
    std::fill(o, o + kOwnFeatures, 0.0f);
    o[kOwnTime] = time;
    return;
  }
  const sim::UavState& s = ctx.state.uav[i];
  const double A = sc.arena_half_width_m;
  const double H = sc.arena_ceiling_m - sc.altitude_floor_m;
  o[kOwnX] = static_cast<float>(s.x_m / A);
  o[kOwnY] = static_cast<float>(s.y_m / A);
  o[kOwnAltitude] = static_cast<float>((s.z_m - sc.altitude_floor_m) / H);
  o[kOwnSpeed] = static_cast<float>(s.v_mps / ctx.speed_scale_mps);
  o[kOwnGamma] = static_cast<float>(s.gamma_rad / sc.pursuer_type.max_gamma_rad);
  o[kOwnCosPsi] = static_cast<float>(ctx.kin[i].cos_psi);
  o[kOwnSinPsi] = static_cast<float>(ctx.kin[i].sin_psi);
  o[kOwnAlive] = 1.0f;
  o[kOwnTime] = time;
}

void EvaderFeatures(const ObservationContext& ctx, int i, int j, float* out) {
  const int k = ctx.sc.num_pursuers + j;
  if (ctx.state.status[k] != Status::kActive) {
    std::fill(out, out + kEvaderFeatures, 0.0f);
    return;
  }
  RelativeFeatures(ctx, i, k, ctx.evader_proximity_m, out);
}

void TeammateFeatures(const ObservationContext& ctx, int receiver, int sender, float* out) {
  if (ctx.state.status[sender] != Status::kActive) {
    std::fill(out, out + kMateFeatures, 0.0f);
    return;
  }
  RelativeFeatures(ctx, receiver, sender, ctx.mate_proximity_m, out);
}

void PursuitEnv::Observe(float* obs) const {
  const int D = obs_dim();
  const ObservationContext ctx(*scenario_, state_);
  // Per pursuer: own block, evader blocks, teammate blocks (env/spaces.h); a lost pursuer sees only the time.
  for (int i = 0; i < n_p_; ++i) {
    float* o = obs + static_cast<size_t>(i) * D;
    OwnFeatures(ctx, i, o);
    if (state_.status[i] != Status::kActive) {
      std::fill(o + kOwnFeatures, o + D, 0.0f);
      continue;
    }
    for (int j = 0; j < n_e_; ++j) EvaderFeatures(ctx, i, j, o + EvaderOffset(j));
    for (int k = 0; k < n_p_; ++k) {
      if (k != i) TeammateFeatures(ctx, i, k, o + MateOffset(n_e_, MateSlot(i, k)));
    }
  }
  // A state corrupted from outside (the env itself never keeps non-finite values) must not leak NaN.
  bool finite = std::isfinite(ctx.time_fraction);
  for (int k = 0; k < n_p_ + n_e_; ++k) finite &= sim::IsFinite(state_.uav[k]);
  if (!finite) {
    for (int f = 0; f < n_p_ * D; ++f)
      if (!std::isfinite(obs[f])) obs[f] = 0.0f;
  }
}

}  // namespace uavpursuit::env
