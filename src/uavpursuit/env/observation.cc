// The observation code of the env: the block writers and PursuitEnv::Observe, in one translation unit so that
// the per-block calls inline.
#include "uavpursuit/env/observation.h"

#include <algorithm>
#include <cmath>

#include "uavpursuit/common/error.h"
#include "uavpursuit/sim/autopilot.h"  // FastSinCosMany
#include "uavpursuit/sim/fast_math.h"

namespace uavpursuit::env {
namespace {

// Relative block of UAV q (kinematics kq) in the heading frame of UAV s (ks): x forward-horizontal, y left, z up.
// `proximity`: the block's proximity feature when already known (nullptr: computed here), for the perfect
// channel's teammate pairs, whose two blocks share it (the distance is the same to the bit both ways).
void RelativeFeatures(const ObservationContext& ctx, const sim::UavState& s, const UavKinematics& ks,
                      const sim::UavState& q, const UavKinematics& kq, double prox_scale, float* b,
                      const float* proximity = nullptr) {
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
  b[kRelProximity] = proximity != nullptr ? *proximity : static_cast<float>(std::exp(-d / prox_scale));
  b[kRelVelX] = static_cast<float>((cp * wx + sp * wy) / vmax);
  b[kRelVelY] = static_cast<float>((-sp * wx + cp * wy) / vmax);
  b[kRelVelZ] = static_cast<float>(wz / vmax);
  b[kRelPresent] = 1.0f;
}

void RelativeFeatures(const ObservationContext& ctx, int i, int k, double prox_scale, float* b) {
  RelativeFeatures(ctx, ctx.state.uav[i], ctx.kin[i], ctx.state.uav[k], ctx.kin[k], prox_scale, b);
}

void KinematicsOf(const sim::UavState& q, UavKinematics* c) {
  const sim::UavState* uavs[1] = {&q};
  KinematicsMany(1, uavs, c);
}

// Pursuer i's local observation (own + evader blocks, LocalObservationDim floats), as Observe writes it.
void LocalFeatures(const ObservationContext& ctx, int i, float* o) {
  OwnFeatures(ctx, i, o);
  const int n_e = ctx.sc.num_evaders;
  if (ctx.state.status[i] != Status::kActive) {
    std::fill(o + kOwnFeatures, o + LocalObservationDim(n_e), 0.0f);
    return;
  }
  for (int j = 0; j < n_e; ++j) EvaderFeatures(ctx, i, j, o + EvaderOffset(j));
}

}  // namespace

ObservationContext::ObservationContext(const Scenario& scenario, const EnvState& env_state,
                                       const UavKinematics* kinematics)
    : sc(scenario),
      state(env_state),
      time_fraction(env_state.t_s / scenario.time_limit_s),
      speed_scale_mps(scenario.pursuer_type.max_speed_mps),
      distance_scale_m(2.0 * scenario.init.distance_m.second),
      evader_proximity_m(10.0 * scenario.capture_radius_m),
      mate_proximity_m(20.0 * std::max(scenario.collision_radius_m, 5.0)) {
  const int n = static_cast<int>(env_state.uav.size());
  UAVP_DCHECK(n <= PursuitEnv::kMaxUavs);
  if (kinematics) {
    std::copy_n(kinematics, n, kin);
    return;
  }
  const sim::UavState* uavs[PursuitEnv::kMaxUavs];
  for (int k = 0; k < n; ++k) uavs[k] = &env_state.uav[k];
  KinematicsMany(n, uavs, kin);
}

ObservationContext::ObservationContext(const Scenario& scenario, const EnvState& env_state)
    : ObservationContext(scenario, env_state, nullptr) {}

void KinematicsMany(int n, const sim::UavState* const* uavs, UavKinematics* out) {
  // Flight-path angles in [0, n), headings in [n, 2n) of one call; then KinematicsOf's products.
  constexpr int kMax = sim::kMaxBatch;
  UAVP_CHECK(n >= 0 && n <= kMax);
  double a[2 * kMax] = {}, sn[2 * kMax], cs[2 * kMax];
  for (int k = 0; k < n; ++k) a[k] = uavs[k]->gamma_rad, a[n + k] = uavs[k]->psi_rad;
  sim::FastSinCosMany(2 * n, a, sn, cs);
  for (int k = 0; k < n; ++k) {
    const sim::UavState& q = *uavs[k];
    UavKinematics& c = out[k];
    const double sg = sn[k], cg = cs[k];
    c.sin_psi = sn[n + k], c.cos_psi = cs[n + k];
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
  const CommsConfig& cfg = ctx.sc.comms;
  if (!cfg.enabled) {  // the perfect channel: the true current state of a live teammate
    if (ctx.state.status[sender] != Status::kActive) {
      std::fill(out, out + kMateFeatures, 0.0f);
      return;
    }
    RelativeFeatures(ctx, receiver, sender, ctx.mate_proximity_m, out);
    return;
  }
  const CommState& c = ctx.state.comm;
  const HeldMessage* h = c.Usable(cfg, ctx.sc.decision_interval_s, receiver, sender);
  if (h == nullptr) {
    std::fill(out, out + kMateFeatures, 0.0f);
    return;
  }
  UavKinematics kq;
  KinematicsOf(h->uav, &kq);
  RelativeFeatures(ctx, ctx.state.uav[receiver], ctx.kin[receiver], h->uav, kq, ctx.mate_proximity_m, out);
  out[kRelPresent] = Freshness(c.Age(receiver, sender) * ctx.sc.decision_interval_s);
}

void PursuitEnv::ExchangeMessages() {
  const CommsConfig& cfg = scenario_->comms;
  if (!cfg.enabled) return;
  CommState& c = state_.comm;
  const int N = n_p_, L = c.local_dim, D = c.depth;
  const int t = state_.stats.decisions;
  const double dt = scenario_->decision_interval_s;
  c.now = t;
  const int slot = t % D;
  // 1. Every pursuer's message of this decision: its state and local observation.
  const ObservationContext ctx(*scenario_, state_);
  for (int s = 0; s < N; ++s) {
    c.hist_uav[static_cast<size_t>(slot) * N + s] = state_.uav[s];
    LocalFeatures(ctx, s, &c.hist_local[(static_cast<size_t>(slot) * N + s) * L]);
  }
  c.hist_sent[slot] = t;
  // 2. Each directed link s -> r: three draws per link and decision whatever happens (the same stream
  // positions for every outcome), Gilbert-Elliott step, loss, latency; then liveness and range.
  const int kmin = cfg.MinLatency(dt), kmax = cfg.MaxLatency(dt);
  const double range2 = cfg.range_m * cfg.range_m;
  for (int s = 0; s < N; ++s) {
    for (int r = 0; r < N; ++r) {
      if (r == s) continue;
      const size_t link = static_cast<size_t>(s) * N + r;
      const double u_state = c.rng.Uniform(), u_loss = c.rng.Uniform(), u_lat = c.rng.Uniform();
      double p_loss = cfg.loss;
      if (cfg.bursty) {
        uint8_t& bad = c.bad[link];
        bad = bad ? (u_state >= cfg.p_bad_good) : (u_state < cfg.p_good_bad);
        p_loss = bad ? cfg.loss_bad : cfg.loss_good;
      }
      const int k = kmin + std::min(static_cast<int>(u_lat * (kmax - kmin + 1)), kmax - kmin);
      bool ok = u_loss >= p_loss && state_.status[s] == Status::kActive && state_.status[r] == Status::kActive;
      if (ok && std::isfinite(cfg.range_m)) {
        const sim::UavState &a = state_.uav[s], &b = state_.uav[r];
        const double dx = a.x_m - b.x_m, dy = a.y_m - b.y_m, dz = a.z_m - b.z_m;
        ok = dx * dx + dy * dy + dz * dz <= range2;
      }
      c.arrival[link * D + slot] = ok ? t + k : -1;
    }
  }
  // 3. Deliveries due now; a receiver keeps the newest message per sender.
  for (int s = 0; s < N; ++s) {
    for (int r = 0; r < N; ++r) {
      if (r == s) continue;
      const size_t link = static_cast<size_t>(s) * N + r;
      const size_t held = static_cast<size_t>(r) * N + s;
      for (int q = 0; q < D; ++q) {
        int& a = c.arrival[link * D + q];
        if (a < 0 || a > t) continue;
        a = -1;
        const int sent = c.hist_sent[q];
        if (sent <= c.held[held].sent) continue;
        c.held[held].sent = sent;
        c.held[held].uav = c.hist_uav[static_cast<size_t>(q) * N + s];
        std::copy_n(&c.hist_local[(static_cast<size_t>(q) * N + s) * L], L, &c.held_local[held * L]);
        c.arrived_at[held] = t;
      }
    }
  }
}

void PursuitEnv::ReceivedMessages(float* msgs, float* mask) const {
  const int N = n_p_, L = LocalObservationDim(n_e_);
  const ObservationContext ctx(*scenario_, state_);
  for (int r = 0; r < N; ++r) LocalFeatures(ctx, r, msgs + (static_cast<size_t>(r) * N + r) * L);
  const CommsConfig& cfg = scenario_->comms;
  for (int r = 0; r < N; ++r) {
    for (int s = 0; s < N; ++s) {
      float* m = msgs + (static_cast<size_t>(r) * N + s) * L;
      float& k = mask[r * N + s];
      if (s == r) {
        k = 1.0f;
      } else if (state_.status[s] == Status::kAbsent || state_.status[r] == Status::kAbsent) {
        std::fill(m, m + L, 0.0f);  // an absent pursuer is not on the team this episode
        k = 0.0f;
      } else if (!cfg.enabled) {
        std::copy_n(msgs + (static_cast<size_t>(s) * N + s) * L, L, m);
        k = 1.0f;
      } else if (state_.comm.Usable(cfg, scenario_->decision_interval_s, r, s) != nullptr) {
        std::copy_n(state_.comm.HeldLocal(r, s), L, m);
        k = 1.0f;
      } else {
        std::fill(m, m + L, 0.0f);
        k = 0.0f;
      }
    }
  }
}

bool PursuitEnv::TeammateState(int receiver, int sender, sim::UavState* out, int* age) const {
  const CommsConfig& cfg = scenario_->comms;
  if (!cfg.enabled) {
    if (state_.status[sender] != Status::kActive) return false;
    *out = state_.uav[sender];
    *age = 0;
    return true;
  }
  const HeldMessage* h = state_.comm.Usable(cfg, scenario_->decision_interval_s, receiver, sender);
  if (h == nullptr) return false;
  *out = h->uav;
  *age = state_.comm.Age(receiver, sender);
  return true;
}

void PursuitEnv::Observe(float* obs) const { Observe(obs, nullptr); }

void PursuitEnv::Observe(float* obs, const UavKinematics* kinematics) const {
  const int D = obs_dim();
  const ObservationContext ctx(*scenario_, state_, kinematics);
  const bool perfect = !scenario_->comms.enabled;
  float proximity[kMaxUavs][kMaxUavs];  // perfect channel: [i][k] the proximity in i's block of k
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
      if (k == i) continue;
      float* b = o + MateOffset(n_e_, MateSlot(i, k));
      if (perfect && k < i && state_.status[k] == Status::kActive) {
        // k's block of i (written above, both active) already holds the pair's proximity.
        RelativeFeatures(ctx, state_.uav[i], ctx.kin[i], state_.uav[k], ctx.kin[k], ctx.mate_proximity_m, b,
                         &proximity[k][i]);
        continue;
      }
      TeammateFeatures(ctx, i, k, b);
      if (perfect) proximity[i][k] = b[kRelProximity];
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
