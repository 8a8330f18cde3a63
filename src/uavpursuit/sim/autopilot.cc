#include "uavpursuit/sim/autopilot.h"

#include "uavpursuit/common/error.h"
#include "uavpursuit/sim/fast_math.h"
#include "uavpursuit/sim/simd.h"

#include <algorithm>
#include <cmath>

namespace uavpursuit::sim {

void DirectionFromHeadingOffset(const UavState& s, double dpsi_rad, double gamma_rad, double* dx, double* dy,
                                double* dz) {
  const UavState* states[1] = {&s};
  AutopilotCommand cmd;
  DirectionFromHeadingOffsetMany(1, states, &dpsi_rad, &gamma_rad, &cmd, StepKernel::kScalar);
  *dx = cmd.dx, *dy = cmd.dy, *dz = cmd.dz;
}

namespace {

#ifdef UAVP_HAVE_SIMD_KERNELS
// FastAtan2 and FastSinCos in 4 (AVX) or 8 (AVX-512) lanes: the same IEEE operations in the same order
// (both branches computed, then selected), so every lane is bitwise equal to the scalar function (simd.h).
// Lanes whose inputs take the scalar functions' special cases (libm) take the scalar function. A tail
// shorter than a vector is padded rather than computed one by one.
using simd::LoadPadded;
using simd::Splat;
using simd::SqrtV;
using simd::StorePartial;

template <class VD>
inline VD Atan2Lanes(VD vy, VD vx) {
  constexpr double kPi = 3.14159265358979323846, kHalfPi = 1.57079632679489661923;
  typedef long long VL __attribute__((vector_size(sizeof(VD))));
  const VD one = Splat<VD>(1.0), zero = Splat<VD>(0.0);
  const VL abs_mask = (VL)Splat<VD>(0.0) | 0x7fffffffffffffffLL;
  const VD ax = (VD)((VL)vx & abs_mask), ay = (VD)((VL)vy & abs_mask);
  const VL swap = ay > ax;
  const VD t = (swap ? ax : ay) / (swap ? ay : ax);  // one division: the same quotient as the scalar branch
  const VD t1 = t / (one + SqrtV(one + t * t));
  const VD t2 = t1 / (one + SqrtV(one + t1 * t1));
  const VD u = t2 * t2;
  const VD series =
      t2 * (one + u * (Splat<VD>(-1.0 / 3) + u * (Splat<VD>(1.0 / 5) + u * (Splat<VD>(-1.0 / 7) +
      u * (Splat<VD>(1.0 / 9) + u * (Splat<VD>(-1.0 / 11) + u * (Splat<VD>(1.0 / 13) + u * (Splat<VD>(-1.0 / 15) +
      u * (Splat<VD>(1.0 / 17) + u * (Splat<VD>(-1.0 / 19) + u * (Splat<VD>(1.0 / 21) + u * (Splat<VD>(-1.0 / 23) +
      u * Splat<VD>(1.0 / 25)))))))))))));
  VD a = Splat<VD>(4.0) * series;
  a = swap ? Splat<VD>(kHalfPi) - a : a;
  a = (vx < zero) ? Splat<VD>(kPi) - a : a;
  return (vy < zero) ? -a : a;
}

template <class VD>
inline void FastAtan2Lanes(int n, const double* y, const double* x, double* out) {
  constexpr int kL = simd::kLanes<VD>;
  for (int base = 0; base < n; base += kL) {
    const int lanes = std::min(kL, n - base);
    const VD vy = LoadPadded<VD>(y + base, lanes, 1.0), vx = LoadPadded<VD>(x + base, lanes, 1.0);
    StorePartial(Atan2Lanes(vy, vx), lanes, out + base);
    if (!simd::AnySpecialAtan2(vy, vx)) continue;  // the padding (1, 1) is not special
    for (int l = 0; l < lanes; ++l) {
      const double xl = x[base + l], yl = y[base + l];
      if (!(std::isfinite(xl) && std::isfinite(yl)) || (xl == 0 && yl == 0)) out[base + l] = FastAtan2(yl, xl);
    }
  }
}

// FastSinCos lane by lane: (long)(q +- 0.5) is the truncation of q +- 0.5 (exact for |a| < 1e6), k & 3 is
// k - 4 floor(k / 4) (exact on integers), the rest the same operations in the same order.
template <class VD>
inline void SinCosLanes(VD a, VD* s, VD* c) {
  const VD zero = Splat<VD>(0.0), half = Splat<VD>(0.5);
  const VD q = a * Splat<VD>(0.63661977236758134308);
  const VD kd = simd::TruncV(q >= zero ? q + half : q - half);
  const VD r = (a - kd * Splat<VD>(1.5707963267948966)) - kd * Splat<VD>(6.123233995736766e-17);
  const VD r2 = r * r;
  const VD sr =
      r * (Splat<VD>(1.0) + r2 * (Splat<VD>(-1.6666666666666666e-01) + r2 * (Splat<VD>(8.3333333333333332e-03) +
      r2 * (Splat<VD>(-1.9841269841269841e-04) + r2 * (Splat<VD>(2.7557319223985893e-06) +
      r2 * (Splat<VD>(-2.5052108385441720e-08) + r2 * (Splat<VD>(1.6059043836821613e-10) +
      r2 * (Splat<VD>(-7.6471637318198164e-13) + r2 * Splat<VD>(2.8114572543455206e-15)))))))));
  const VD cr =
      Splat<VD>(1.0) + r2 * (Splat<VD>(-0.5) + r2 * (Splat<VD>(4.1666666666666664e-02) +
      r2 * (Splat<VD>(-1.3888888888888889e-03) + r2 * (Splat<VD>(2.4801587301587302e-05) +
      r2 * (Splat<VD>(-2.7557319223985888e-07) + r2 * (Splat<VD>(2.0876756987868100e-09) +
      r2 * (Splat<VD>(-1.1470745597729725e-11) + r2 * Splat<VD>(4.7794773323873853e-14))))))));
  const VD quad = kd - Splat<VD>(4.0) * simd::FloorV(kd * Splat<VD>(0.25));
  const auto q0 = quad == zero, q1 = quad == Splat<VD>(1.0), q2 = quad == Splat<VD>(2.0);
  *s = q0 ? sr : (q1 ? cr : (q2 ? -sr : -cr));
  *c = q0 ? cr : (q1 ? -sr : (q2 ? -cr : sr));
}

template <class VD>
inline void FastSinCosLanes(int n, const double* a, double* s, double* c) {
  constexpr int kL = simd::kLanes<VD>;
  for (int base = 0; base < n; base += kL) {
    const int lanes = std::min(kL, n - base);
    VD vs, vc;
    const VD va = LoadPadded<VD>(a + base, lanes, 0.0);
    SinCosLanes(va, &vs, &vc);
    StorePartial(vs, lanes, s + base);
    StorePartial(vc, lanes, c + base);
    if (!simd::AnyOutsideSinCosRange(va)) continue;  // the padding 0 is inside
    for (int l = 0; l < lanes; ++l) {
      const double al = a[base + l];
      if (!(al > -1e6 && al < 1e6)) FastSinCos(al, &s[base + l], &c[base + l]);  // huge or non-finite: libm
    }
  }
}

__attribute__((target("avx"), flatten)) void FastAtan2ManyAvx(int n, const double* y, const double* x,
                                                               double* out) {
  FastAtan2Lanes<simd::VD4>(n, y, x, out);
}
__attribute__((target("avx512f"), flatten)) void FastAtan2ManyAvx512(int n, const double* y, const double* x,
                                                                     double* out) {
  FastAtan2Lanes<simd::VD8>(n, y, x, out);
}
__attribute__((target("avx"), flatten)) void FastSinCosManyAvx(int n, const double* a, double* s, double* c) {
  FastSinCosLanes<simd::VD4>(n, a, s, c);
}
__attribute__((target("avx512f"), flatten)) void FastSinCosManyAvx512(int n, const double* a, double* s,
                                                                      double* c) {
  FastSinCosLanes<simd::VD8>(n, a, s, c);
}

#endif

}  // namespace

void FastAtan2Many(int n, const double* y, const double* x, double* out, StepKernel kernel) {
  switch (ChosenKernel(kernel)) {
#ifdef UAVP_HAVE_SIMD_KERNELS
    case StepKernel::kAvx512: return FastAtan2ManyAvx512(n, y, x, out);
    case StepKernel::kAvx: return FastAtan2ManyAvx(n, y, x, out);
#endif
    default:
      for (int i = 0; i < n; ++i) out[i] = FastAtan2(y[i], x[i]);
  }
}

void FastSinCosMany(int n, const double* a, double* s, double* c, StepKernel kernel) {
  switch (ChosenKernel(kernel)) {
#ifdef UAVP_HAVE_SIMD_KERNELS
    case StepKernel::kAvx512: return FastSinCosManyAvx512(n, a, s, c);
    case StepKernel::kAvx: return FastSinCosManyAvx(n, a, s, c);
#endif
    default:
      for (int i = 0; i < n; ++i) FastSinCos(a[i], &s[i], &c[i]);
  }
}

void DirectionFromHeadingOffsetMany(int n, const UavState* const* states, const double* dpsi_rad,
                                    const double* gamma_rad, AutopilotCommand* cmds, StepKernel kernel) {
  UAVP_CHECK(n >= 0 && n <= kAutopilotMaxBatch);
  // Flight-path angles in [0, n), headings in [n, 2n) of one call.
  double a[2 * kAutopilotMaxBatch], sn[2 * kAutopilotMaxBatch], cs[2 * kAutopilotMaxBatch];
  for (int k = 0; k < n; ++k) a[k] = gamma_rad[k], a[n + k] = states[k]->psi_rad + dpsi_rad[k];
  FastSinCosMany(2 * n, a, sn, cs, kernel);
  for (int k = 0; k < n; ++k) {
    cmds[k].dx = cs[k] * cs[n + k];
    cmds[k].dy = cs[k] * sn[n + k];
    cmds[k].dz = sn[k];
  }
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

// GCC 12 warns that ys/xs may reach FastAtan2Many uninitialized; every element it reads (i < 2n) is written.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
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
  double gam[kAutopilotMaxBatch], cgs[kAutopilotMaxBatch];
  for (int k = 0; k < n; ++k) gam[k] = states[k]->gamma_rad;
  FastSinCosMany(n, gam, sg, cgs, kernel);
  for (int k = 0; k < n; ++k) {
    const UavType& t = *types[k];
    const UavState& s = *states[k];
    const double cg = cgs[k];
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

#pragma GCC diagnostic pop

}  // namespace uavpursuit::sim
