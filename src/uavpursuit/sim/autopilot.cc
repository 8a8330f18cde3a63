#include "uavpursuit/sim/autopilot.h"

#include "uavpursuit/common/error.h"
#include "uavpursuit/sim/fast_math.h"

#include <algorithm>
#include <cmath>

namespace uavpursuit::sim {

void DirectionFromHeadingOffset(const UavState& s, double dpsi_rad, double gamma_rad, double* dx, double* dy,
                                double* dz) {
  double sg, cg, sp, cp;
  FastSinCos(gamma_rad, &sg, &cg);
  FastSinCos(s.psi_rad + dpsi_rad, &sp, &cp);
  *dx = cg * cp;
  *dy = cg * sp;
  *dz = sg;
}

namespace {

#if defined(__GNUC__) && (defined(__x86_64__) || defined(__i386__))
#define UAVP_HAVE_AVX_ATAN2 1
// FastAtan2 in 4 lanes: the same IEEE operations in the same order (both branches computed, then selected;
// no FMA in the target), so every lane is bitwise equal to the scalar function. Lanes whose inputs are not
// finite or are both zero take the scalar function (libm's special cases).
typedef double VD4 __attribute__((vector_size(32)));
typedef long long VL4 __attribute__((vector_size(32)));

__attribute__((target("avx"))) inline VD4 Splat4(double v) { return VD4{v, v, v, v}; }

__attribute__((target("avx"))) void FastAtan2ManyAvx(int n, const double* y, const double* x, double* out) {
  constexpr double kPi = 3.14159265358979323846, kHalfPi = 1.57079632679489661923;
  const VD4 one = Splat4(1.0), zero = Splat4(0.0);
  const VL4 abs_mask = {0x7fffffffffffffffLL, 0x7fffffffffffffffLL, 0x7fffffffffffffffLL, 0x7fffffffffffffffLL};
  int base = 0;
  for (; base + 4 <= n; base += 4) {
    VD4 vx, vy;
    __builtin_memcpy(&vx, x + base, sizeof vx);
    __builtin_memcpy(&vy, y + base, sizeof vy);
    const VD4 ax = (VD4)((VL4)vx & abs_mask), ay = (VD4)((VL4)vy & abs_mask);
    const VL4 swap = ay > ax;
    const VD4 t = swap ? ax / ay : ay / ax;
    const VD4 t1 = t / (one + __builtin_ia32_sqrtpd256(one + t * t));
    const VD4 t2 = t1 / (one + __builtin_ia32_sqrtpd256(one + t1 * t1));
    const VD4 u = t2 * t2;
    const VD4 series =
        t2 * (one + u * (Splat4(-1.0 / 3) + u * (Splat4(1.0 / 5) + u * (Splat4(-1.0 / 7) + u * (Splat4(1.0 / 9) +
        u * (Splat4(-1.0 / 11) + u * (Splat4(1.0 / 13) + u * (Splat4(-1.0 / 15) + u * (Splat4(1.0 / 17) +
        u * (Splat4(-1.0 / 19) + u * (Splat4(1.0 / 21) + u * (Splat4(-1.0 / 23) + u * Splat4(1.0 / 25)))))))))))));
    VD4 a = Splat4(4.0) * series;
    a = swap ? Splat4(kHalfPi) - a : a;
    a = (vx < zero) ? Splat4(kPi) - a : a;
    a = (vy < zero) ? -a : a;
    __builtin_memcpy(out + base, &a, sizeof a);
    for (int l = 0; l < 4; ++l) {
      const double xl = x[base + l], yl = y[base + l];
      if (!(std::isfinite(xl) && std::isfinite(yl)) || (xl == 0 && yl == 0)) out[base + l] = FastAtan2(yl, xl);
    }
  }
  for (; base < n; ++base) out[base] = FastAtan2(y[base], x[base]);
}

bool CpuHasAvxForAtan2() {
  static const bool has = __builtin_cpu_supports("avx");
  return has;
}
#endif

}  // namespace

void FastAtan2Many(int n, const double* y, const double* x, double* out, StepKernel kernel) {
#ifdef UAVP_HAVE_AVX_ATAN2
  if (kernel != StepKernel::kScalar && n >= 4 && CpuHasAvxForAtan2()) return FastAtan2ManyAvx(n, y, x, out);
#endif
  for (int i = 0; i < n; ++i) out[i] = FastAtan2(y[i], x[i]);
}

Control Autopilot(const UavType& t, const AutopilotGains& gains, const UavState& s, double dx, double dy,
                  double dz, double speed_mps, double max_nz, double dt_decision_s) {
  const UavType* types[1] = {&t};
  const UavState* states[1] = {&s};
  AutopilotCommand cmd;
  cmd.dx = dx, cmd.dy = dy, cmd.dz = dz, cmd.speed_mps = speed_mps, cmd.max_nz = max_nz;
  Control u;
  AutopilotMany(1, types, gains, states, &cmd, dt_decision_s, &u, StepKernel::kScalar);
  return u;
}

void AutopilotMany(int n, const UavType* const* types, const AutopilotGains& gains, const UavState* const* states,
                   const AutopilotCommand* cmds, double dt_decision_s, Control* out, StepKernel kernel) {
  UAVP_CHECK(n >= 0 && n <= kAutopilotMaxBatch);
  // Stage 1: the two direction angles of every UAV (elevation atan2(dz, h) in [0, n), azimuth atan2(dy, dx)
  // in [n, 2n)), computed together.
  double ys[2 * kAutopilotMaxBatch], xs[2 * kAutopilotMaxBatch], angles[2 * kAutopilotMaxBatch];
  double h[kAutopilotMaxBatch];
  for (int k = 0; k < n; ++k) {
    const AutopilotCommand& c = cmds[k];
    h[k] = std::sqrt(c.dx * c.dx + c.dy * c.dy);
    ys[k] = c.dz, xs[k] = h[k];
    ys[n + k] = c.dy, xs[n + k] = c.dx;
  }
  FastAtan2Many(2 * n, ys, xs, angles, kernel);
  // Stage 2: decoupled channels. Flight-path angle and heading errors each set a commanded rate (turn gain),
  // so a hard turn does not drag the nose up or down and a climb command does not change the heading.
  double ln[kAutopilotMaxBatch], ll[kAutopilotMaxBatch], n_wanted[kAutopilotMaxBatch], sg[kAutopilotMaxBatch];
  double nz_cap[kAutopilotMaxBatch], mu_wanted[kAutopilotMaxBatch];
  for (int k = 0; k < n; ++k) {
    const UavType& t = *types[k];
    const UavState& s = *states[k];
    double cg;
    FastSinCos(s.gamma_rad, &sg[k], &cg);
    const double gamma_c = std::clamp(angles[k], -0.95 * t.max_gamma_rad, 0.95 * t.max_gamma_rad);
    double dpsi = (h[k] > 1e-9) ? WrapPi(angles[n + k] - s.psi_rad) : 0.0;
    // A command straight behind: turn toward the side the UAV is already banked to.
    if (std::fabs(dpsi) > 3.1415 && s.mu_rad != 0) dpsi = std::copysign(std::fabs(dpsi), s.mu_rad);
    const double gamma_rate = gains.turn_gain_ps * (gamma_c - s.gamma_rad);
    const double psi_rate = gains.turn_gain_ps * dpsi;
    // Lift (in g) in the plane normal to the velocity: up component ln, left component ll.
    double up = cg + s.v_mps * gamma_rate / kGravity_mps2;
    double left = s.v_mps * cg * psi_rate / kGravity_mps2;
    up = std::max(up, 0.0);  // no negative-g pushes: dive by banking, as fixed-wing UAVs do
    const double cap = std::min(cmds[k].max_nz, t.max_nz);
    // Over the g limit, keep the vertical balance first and turn with what is left (vertical priority);
    // otherwise a hard turn would let the nose drop or balloon.
    if (up * up + left * left > cap * cap) {
      up = std::min(up, cap);
      left = std::copysign(std::sqrt(std::max(0.0, cap * cap - up * up)), left);
    }
    ln[k] = up, ll[k] = left, nz_cap[k] = cap;
    n_wanted[k] = std::sqrt(up * up + left * left);
  }
  // Stage 3: the wanted bank angles together, then the roll-rate and bank limits.
  FastAtan2Many(n, ll, ln, mu_wanted, kernel);
  for (int k = 0; k < n; ++k) {
    const UavType& t = *types[k];
    const UavState& s = *states[k];
    const double mu_w = (n_wanted[k] > 1e-9) ? mu_wanted[k] : s.mu_rad;
    // Roll-rate limit over the decision window, then the bank limit.
    const double dmu = t.max_bank_rate_rps * dt_decision_s;
    double mu = std::clamp(mu_w, s.mu_rad - dmu, s.mu_rad + dmu);
    mu = std::clamp(mu, -t.max_bank_rad, t.max_bank_rad);
    // While the bank lags the wanted one, hold the wanted vertical lift (a rate-limited level turn stays level).
    double nz = n_wanted[k];
    if (mu != mu_w) nz = ln[k] / std::max(std::cos(mu), 0.05);
    nz = std::min(nz, nz_cap[k]);

    Control& u = out[k];
    u.nz = nz;
    u.mu_rad = mu;
    const double v_cmd = std::clamp(cmds[k].speed_mps, t.min_speed_mps, t.max_speed_mps);
    u.nx = std::clamp(sg[k] + gains.speed_gain_ps * (v_cmd - s.v_mps) / kGravity_mps2, t.min_nx, t.max_nx);
  }
}

}  // namespace uavpursuit::sim
