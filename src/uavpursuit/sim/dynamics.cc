#include "uavpursuit/sim/dynamics.h"

#include "uavpursuit/common/error.h"
#include "uavpursuit/sim/autopilot.h"  // FastAtan2Many
#include "uavpursuit/sim/fast_math.h"
#include "uavpursuit/sim/simd.h"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace uavpursuit::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Acceleration (m/s^2, world frame) for world velocity V under overloads (nx, nz cos mu, nz sin mu):
// a = g (n_x e_v + n_z cos(mu) e_n + n_z sin(mu) e_l) - g z, with e_v = V/|V|, e_l = z x e_v / |z x e_v|
// (horizontal, to the left) and e_n = e_v x e_l (up in the vertical plane). Identical to the (v, gamma, psi)
// equations of docs/design.md, but free of trigonometry, so RK4 stages cost a few flops and two sqrt.
inline void Accel(const double V[3], double nx, double ncm, double nsm, double A[3]) {
  // Two independent square roots (|V| and its horizontal part) keep the dependency chain short.
  const double vh2 = V[0] * V[0] + V[1] * V[1];
  const double inv_v = 1.0 / std::sqrt(vh2 + V[2] * V[2]);
  const double inv_vh = 1.0 / std::sqrt(vh2);
  const double ex = V[0] * inv_v, ey = V[1] * inv_v, ez = V[2] * inv_v;
  const double cx = V[0] * inv_vh, cy = V[1] * inv_vh;  // horizontal unit vector of the velocity
  // e_l = (-cy, cx, 0); e_n = (-ez cx, -ez cy, cos(gamma)) with cos(gamma) = |V_h| / |V|.
  const double cos_g = vh2 * inv_vh * inv_v;
  A[0] = kGravity_mps2 * (nx * ex - ncm * ez * cx - nsm * cy);
  A[1] = kGravity_mps2 * (nx * ey - ncm * ez * cy + nsm * cx);
  A[2] = kGravity_mps2 * (nx * ez + ncm * cos_g - 1.0);
}

}  // namespace

CartesianState ToCartesian(const UavState& s) {
  double sg, cg, sp, cp;
  FastSinCos(s.gamma_rad, &sg, &cg);
  FastSinCos(s.psi_rad, &sp, &cp);
  return CartesianState{{s.x_m, s.y_m, s.z_m}, {s.v_mps * cg * cp, s.v_mps * cg * sp, s.v_mps * sg}};
}

void PrepareAndConvertMany(int n, const UavType* const* types, const UavState* const* states,
                           const Control* controls, const double* sin_max_gamma, CartesianState* const* out_cart,
                           PreparedControl* const* out_prep, StepKernel kernel) {
  UAVP_CHECK(n >= 0 && n <= kMaxBatch);
  if (n == 0) return;
  // Angles: bank angles in [0, n), flight-path angles in [n, 2n), headings in [2n, 3n).
  double a[3 * kMaxBatch], sn[3 * kMaxBatch], cs[3 * kMaxBatch];
  Control c[kMaxBatch];
  for (int k = 0; k < n; ++k) {
    c[k] = ClampControl(*types[k], controls[k]);
    a[k] = c[k].mu_rad, a[n + k] = states[k]->gamma_rad, a[2 * n + k] = states[k]->psi_rad;
  }
  FastSinCosMany(3 * n, a, sn, cs, kernel);
  for (int k = 0; k < n; ++k) {
    *out_prep[k] = PreparedControl{c[k].nx, c[k].nz * cs[k], c[k].nz * sn[k], c[k].mu_rad, sin_max_gamma[k]};
    const UavState& s = *states[k];
    const double sg = sn[n + k], cg = cs[n + k], sp = sn[2 * n + k], cp = cs[2 * n + k];
    *out_cart[k] = CartesianState{{s.x_m, s.y_m, s.z_m}, {s.v_mps * cg * cp, s.v_mps * cg * sp, s.v_mps * sg}};
  }
}

UavState FromCartesian(const CartesianState& c, double mu_rad) {
  UavState o;
  o.x_m = c.p_W[0];
  o.y_m = c.p_W[1];
  o.z_m = c.p_W[2];
  const double h = std::sqrt(c.v_W[0] * c.v_W[0] + c.v_W[1] * c.v_W[1]);
  o.v_mps = std::sqrt(h * h + c.v_W[2] * c.v_W[2]);
  o.gamma_rad = FastAtan2(c.v_W[2], h);
  o.psi_rad = FastAtan2(c.v_W[1], c.v_W[0]);
  o.mu_rad = mu_rad;
  return o;
}

UavState FromCartesianClamped(const UavType& t, const CartesianState& c, double mu_rad) {
  UavState o = FromCartesian(c, mu_rad);
  // The Cartesian clamp holds the limits up to rounding; make them exact.
  o.v_mps = std::clamp(o.v_mps, t.min_speed_mps, t.max_speed_mps);
  o.gamma_rad = std::clamp(o.gamma_rad, -t.max_gamma_rad, t.max_gamma_rad);
  return o;
}

void FromCartesianClampedMany(int n, const UavType* const* types, const CartesianState* const* states,
                              const double* mu_rad, UavState* const* out, StepKernel kernel) {
  UAVP_CHECK(n >= 0 && n <= kMaxBatch);
  if (n == 0) return;
  // The same operations as FromCartesian + clamp, with the flight-path angles in [0, n) and the headings in
  // [n, 2n) of one FastAtan2Many call.
  double ys[2 * kMaxBatch], xs[2 * kMaxBatch], angles[2 * kMaxBatch], h[kMaxBatch];
  for (int k = 0; k < n; ++k) {
    const double* v = states[k]->v_W;
    h[k] = std::sqrt(v[0] * v[0] + v[1] * v[1]);
    ys[k] = v[2], xs[k] = h[k];
    ys[n + k] = v[1], xs[n + k] = v[0];
  }
  FastAtan2Many(2 * n, ys, xs, angles, kernel);
  for (int k = 0; k < n; ++k) {
    const UavType& t = *types[k];
    const CartesianState& c = *states[k];
    UavState& o = *out[k];
    o.x_m = c.p_W[0];
    o.y_m = c.p_W[1];
    o.z_m = c.p_W[2];
    o.v_mps = std::clamp(std::sqrt(h[k] * h[k] + c.v_W[2] * c.v_W[2]), t.min_speed_mps, t.max_speed_mps);
    o.gamma_rad = std::clamp(angles[k], -t.max_gamma_rad, t.max_gamma_rad);
    o.psi_rad = angles[n + k];
    o.mu_rad = mu_rad[k];
  }
}

void StepCartesianRaw(CartesianState* c, const PreparedControl& u, double dt) {
  const double* V1 = c->v_W;
  double A1[3], A2[3], A3[3], A4[3];
  const double h2 = 0.5 * dt;
  Accel(V1, u.nx, u.nz_cos_mu, u.nz_sin_mu, A1);
  const double V2[3] = {V1[0] + h2 * A1[0], V1[1] + h2 * A1[1], V1[2] + h2 * A1[2]};
  Accel(V2, u.nx, u.nz_cos_mu, u.nz_sin_mu, A2);
  const double V3[3] = {V1[0] + h2 * A2[0], V1[1] + h2 * A2[1], V1[2] + h2 * A2[2]};
  Accel(V3, u.nx, u.nz_cos_mu, u.nz_sin_mu, A3);
  const double V4[3] = {V1[0] + dt * A3[0], V1[1] + dt * A3[1], V1[2] + dt * A3[2]};
  Accel(V4, u.nx, u.nz_cos_mu, u.nz_sin_mu, A4);
  const double w = dt / 6.0;
  for (int i = 0; i < 3; ++i) {
    c->p_W[i] += w * (V1[i] + 2 * V2[i] + 2 * V3[i] + V4[i]);
    c->v_W[i] += w * (A1[i] + 2 * A2[i] + 2 * A3[i] + A4[i]);
  }
}

namespace {
// The speed and flight-path-angle limits on a Cartesian velocity: speed into [min, max] (scale), flight-path
// angle into +-max_gamma (rotate in the vertical plane).
inline void ClampVelocity(const UavType& t, const PreparedControl& u, double* V) {
  const double h2 = V[0] * V[0] + V[1] * V[1];
  const double v2 = h2 + V[2] * V[2];
  const double vmin2 = t.min_speed_mps * t.min_speed_mps, vmax2 = t.max_speed_mps * t.max_speed_mps;
  const double sin_max = u.sin_max_gamma;
  if (v2 < vmin2 || v2 > vmax2 || V[2] * V[2] > sin_max * sin_max * v2) {
    const double v = std::sqrt(v2);
    const double vc = std::clamp(v, t.min_speed_mps, t.max_speed_mps);
    double sz = V[2] / v;
    sz = std::clamp(sz, -sin_max, sin_max);
    const double hc = vc * std::sqrt(1.0 - sz * sz);
    const double h = std::sqrt(h2);
    const double k = h > 0 ? hc / h : 0.0;
    V[0] *= k;
    V[1] *= k;
    V[2] = vc * sz;
  }
}
}  // namespace

void StepCartesian(const UavType& t, CartesianState* c, const PreparedControl& u, double dt) {
  StepCartesianRaw(c, u, dt);
  ClampVelocity(t, u, c->v_W);
}

namespace {

// The scalar substeps kernel: per UAV, its substeps one after another (StepCartesian's operations).
void StepCartesianSubstepsManyScalar(int n, const UavType* const* types, const CartesianState* const* start,
                                     const PreparedControl* const* controls, double dt, int n_sub,
                                     SubstepTrajectories* out) {
  for (int k = 0; k < n; ++k) {
    CartesianState c = *start[k];
    for (int s = 0; s < n_sub; ++s) {
      StepCartesian(*types[k], &c, *controls[k], dt);
      for (int i = 0; i < 3; ++i) out->p[s][i][k] = c.p_W[i], out->v[s][i][k] = c.v_W[i];
    }
  }
}

#ifdef UAVP_HAVE_SIMD_KERNELS
// simd::kLanes UAVs per vector (structure of arrays): the same IEEE operations in the same order as Accel,
// StepCartesianRaw and ClampVelocity, one lane per UAV (bitwise equal, see simd.h). AVX gives 4 lanes,
// AVX-512 8: on CPUs with 512-bit units the square roots and divisions that bound the RK4 stages run at
// twice the rate.
using simd::ClampV;
using simd::Make;
using simd::Splat;
using simd::SqrtV;

template <class VD>
inline void AccelV(const VD V[3], VD nx, VD ncm, VD nsm, VD A[3]) {
  const VD one = Splat<VD>(1.0);
  const VD g = Splat<VD>(kGravity_mps2);
  const VD vh2 = V[0] * V[0] + V[1] * V[1];
  const VD inv_v = one / SqrtV(vh2 + V[2] * V[2]);
  const VD inv_vh = one / SqrtV(vh2);
  const VD ex = V[0] * inv_v, ey = V[1] * inv_v, ez = V[2] * inv_v;
  const VD cx = V[0] * inv_vh, cy = V[1] * inv_vh;
  const VD cos_g = vh2 * inv_vh * inv_v;
  A[0] = g * (nx * ex - ncm * ez * cx - nsm * cy);
  A[1] = g * (nx * ey - ncm * ez * cy + nsm * cx);
  A[2] = g * (nx * ez + ncm * cos_g - one);
}

// ClampVelocity on every lane: the lanes that need no clamp keep their velocity (select, not branch).
template <class VD>
inline void ClampVelocityV(VD V[3], VD vmin, VD vmax, VD sin_max) {
  const VD h2 = V[0] * V[0] + V[1] * V[1];
  const VD v2 = h2 + V[2] * V[2];
  const VD vmin2 = vmin * vmin, vmax2 = vmax * vmax;
  const auto need = simd::Or(simd::Or(simd::Less(v2, vmin2), simd::Greater(v2, vmax2)),
                             simd::Greater(V[2] * V[2], sin_max * sin_max * v2));
  if (!simd::Any(need)) return;
  const VD zero = Splat<VD>(0.0), one = Splat<VD>(1.0);
  const VD v = SqrtV(v2);
  const VD vc = ClampV(v, vmin, vmax);
  const VD sz = ClampV(V[2] / v, -sin_max, sin_max);
  const VD hc = vc * SqrtV(one - sz * sz);
  const VD h = SqrtV(h2);
  const VD k = h > zero ? hc / h : zero;
  V[0] = simd::Select(need, V[0] * k, V[0]);
  V[1] = simd::Select(need, V[1] * k, V[1]);
  V[2] = simd::Select(need, vc * sz, V[2]);
}

// What unused lanes fly: a level state within generous limits (never written back).
const CartesianState kPadState{{0, 0, 0}, {60, 0, 0}};
const PreparedControl kPadControl{0, 1, 0, 0, 1};
const UavType kPadType{1, 1000};

// G vectors of simd::kLanes UAVs (the first `lanes` real, the rest padding) through n_sub substeps, their
// stages interleaved: each RK4 stage is a chain of a square root, a division and a few products, and G
// independent chains in flight keep the divider busy where one would leave it waiting on latency.
template <class VD, int G>
inline void SubstepGroup(int base, int lanes, const UavType* const* types, const CartesianState* const* start,
                         const PreparedControl* const* controls, double dt, int n_sub, SubstepTrajectories* out) {
  constexpr int kL = simd::kLanes<VD>;
  const VD h2 = Splat<VD>(0.5 * dt), dtv = Splat<VD>(dt), w = Splat<VD>(dt / 6.0), two = Splat<VD>(2.0);
  VD P[G][3], V1[G][3], nx[G], ncm[G], nsm[G], vmin[G], vmax[G], smax[G];
  for (int g = 0; g < G; ++g) {
    const CartesianState* cs[kL];
    const PreparedControl* us[kL];
    const UavType* ts[kL];
    for (int l = 0; l < kL; ++l) {
      const int k = g * kL + l;
      cs[l] = k < lanes ? start[base + k] : &kPadState;
      us[l] = k < lanes ? controls[base + k] : &kPadControl;
      ts[l] = k < lanes ? types[base + k] : &kPadType;
    }
    for (int i = 0; i < 3; ++i) {
      P[g][i] = Make<VD>([&](int l) { return cs[l]->p_W[i]; });
      V1[g][i] = Make<VD>([&](int l) { return cs[l]->v_W[i]; });
    }
    nx[g] = Make<VD>([&](int l) { return us[l]->nx; });
    ncm[g] = Make<VD>([&](int l) { return us[l]->nz_cos_mu; });
    nsm[g] = Make<VD>([&](int l) { return us[l]->nz_sin_mu; });
    vmin[g] = Make<VD>([&](int l) { return ts[l]->min_speed_mps; });
    vmax[g] = Make<VD>([&](int l) { return ts[l]->max_speed_mps; });
    smax[g] = Make<VD>([&](int l) { return us[l]->sin_max_gamma; });
  }
  for (int s = 0; s < n_sub; ++s) {
    VD A1[G][3], A2[G][3], A3[G][3], A4[G][3], V2[G][3], V3[G][3], V4v[G][3];
    for (int g = 0; g < G; ++g) AccelV(V1[g], nx[g], ncm[g], nsm[g], A1[g]);
    for (int g = 0; g < G; ++g)
      for (int i = 0; i < 3; ++i) V2[g][i] = V1[g][i] + h2 * A1[g][i];
    for (int g = 0; g < G; ++g) AccelV(V2[g], nx[g], ncm[g], nsm[g], A2[g]);
    for (int g = 0; g < G; ++g)
      for (int i = 0; i < 3; ++i) V3[g][i] = V1[g][i] + h2 * A2[g][i];
    for (int g = 0; g < G; ++g) AccelV(V3[g], nx[g], ncm[g], nsm[g], A3[g]);
    for (int g = 0; g < G; ++g)
      for (int i = 0; i < 3; ++i) V4v[g][i] = V1[g][i] + dtv * A3[g][i];
    for (int g = 0; g < G; ++g) AccelV(V4v[g], nx[g], ncm[g], nsm[g], A4[g]);
    for (int g = 0; g < G; ++g) {
      for (int i = 0; i < 3; ++i) {
        P[g][i] += w * (V1[g][i] + two * V2[g][i] + two * V3[g][i] + V4v[g][i]);
        V1[g][i] += w * (A1[g][i] + two * A2[g][i] + two * A3[g][i] + A4[g][i]);
      }
      ClampVelocityV(V1[g], vmin[g], vmax[g], smax[g]);
    }
    for (int g = 0; g < G; ++g) {
      for (int i = 0; i < 3; ++i) {  // whole vectors (kMaxBatch is a multiple of every lane count)
        __builtin_memcpy(&out->p[s][i][base + g * kL], &P[g][i], sizeof(VD));
        __builtin_memcpy(&out->v[s][i][base + g * kL], &V1[g][i], sizeof(VD));
      }
    }
  }
}

template <class VD>
inline void SubstepLanes(int n, const UavType* const* types, const CartesianState* const* start,
                         const PreparedControl* const* controls, double dt, int n_sub, SubstepTrajectories* out) {
  static_assert(kMaxBatch % (4 * simd::kLanes<VD>) == 0, "whole groups of vectors fit the trajectories");
  constexpr int kL = simd::kLanes<VD>;
  int base = 0;
  for (; n - base > 3 * kL; base += 4 * kL)
    SubstepGroup<VD, 4>(base, std::min(4 * kL, n - base), types, start, controls, dt, n_sub, out);
  for (; n - base > kL; base += 2 * kL)
    SubstepGroup<VD, 2>(base, std::min(2 * kL, n - base), types, start, controls, dt, n_sub, out);
  if (base < n) SubstepGroup<VD, 1>(base, n - base, types, start, controls, dt, n_sub, out);
}

__attribute__((target("avx"), flatten)) void StepCartesianSubstepsManyAvx(
    int n, const UavType* const* types, const CartesianState* const* start, const PreparedControl* const* controls,
    double dt, int n_sub, SubstepTrajectories* out) {
  SubstepLanes<simd::VD4>(n, types, start, controls, dt, n_sub, out);
}

__attribute__((target("avx512f"), flatten)) void StepCartesianSubstepsManyAvx512(
    int n, const UavType* const* types, const CartesianState* const* start, const PreparedControl* const* controls,
    double dt, int n_sub, SubstepTrajectories* out) {
  SubstepLanes<simd::VD8>(n, types, start, controls, dt, n_sub, out);
}

bool CpuHasAvx() {
  static const bool has = __builtin_cpu_supports("avx");
  return has;
}
bool CpuHasAvx512() {
  static const bool has = __builtin_cpu_supports("avx512f");
  return has;
}
#endif

}  // namespace

void StepCartesianSubstepsMany(int n, const UavType* const* types, const CartesianState* const* start,
                               const PreparedControl* const* controls, double dt, int n_sub,
                               SubstepTrajectories* out, StepKernel kernel) {
  UAVP_CHECK(n >= 0 && n <= kMaxBatch && n_sub >= 0 && n_sub <= kMaxSubsteps);
  switch (ChosenKernel(kernel)) {
#ifdef UAVP_HAVE_SIMD_KERNELS
    case StepKernel::kAvx512: return StepCartesianSubstepsManyAvx512(n, types, start, controls, dt, n_sub, out);
    case StepKernel::kAvx: return StepCartesianSubstepsManyAvx(n, types, start, controls, dt, n_sub, out);
#endif
    default: return StepCartesianSubstepsManyScalar(n, types, start, controls, dt, n_sub, out);
  }
}

StepKernel ChosenKernel(StepKernel requested) {
  UAVP_CHECK(StepKernelAvailable(requested));  // a forced kernel this CPU/compiler cannot run
  if (requested != StepKernel::kAuto) return requested;
  static const StepKernel best = StepKernelAvailable(StepKernel::kAvx512) ? StepKernel::kAvx512
                                 : StepKernelAvailable(StepKernel::kAvx)  ? StepKernel::kAvx
                                                                          : StepKernel::kScalar;
  return best;
}

bool StepKernelAvailable(StepKernel kernel) {
  if (kernel == StepKernel::kScalar || kernel == StepKernel::kAuto) return true;
#ifdef UAVP_HAVE_SIMD_KERNELS
  return kernel == StepKernel::kAvx ? CpuHasAvx() : CpuHasAvx512();
#else
  return false;
#endif
}

const char* StepKernelName(StepKernel kernel) {
  switch (kernel == StepKernel::kAuto ? ChosenKernel(kernel) : kernel) {
    case StepKernel::kAvx512: return "AVX-512 (8 lanes)";
    case StepKernel::kAvx: return "AVX (4 lanes)";
    default: return "scalar";
  }
}

double WrapPi(double a) {
  if (a > kPi || a <= -kPi) {
    a = std::remainder(a, 2 * kPi);
    if (a <= -kPi) a += 2 * kPi;
  }
  return a;
}

Control ClampControl(const UavType& t, const Control& u) {
  Control c;
  c.nx = std::clamp(u.nx, t.min_nx, t.max_nx);
  c.nz = std::clamp(u.nz, -0.5 * t.max_nz, t.max_nz);
  c.mu_rad = std::clamp(u.mu_rad, -t.max_bank_rad, t.max_bank_rad);
  return c;
}

UavState StepRk4Raw(const UavState& s, const Control& u, double dt_s) {
  CartesianState c = ToCartesian(s);
  StepCartesianRaw(&c, PreparedControl{u.nx, u.nz * std::cos(u.mu_rad), u.nz * std::sin(u.mu_rad), u.mu_rad}, dt_s);
  return FromCartesian(c, u.mu_rad);
}

PreparedControl Prepare(const UavType& t, const Control& u) { return Prepare(t, u, std::sin(t.max_gamma_rad)); }

PreparedControl Prepare(const UavType& t, const Control& u, double sin_max_gamma) {
  const Control c = ClampControl(t, u);
  double sm, cm;
  FastSinCos(c.mu_rad, &sm, &cm);
  return PreparedControl{c.nx, c.nz * cm, c.nz * sm, c.mu_rad, sin_max_gamma};
}

UavState Step(const UavType& t, const UavState& s, const Control& u, double dt_s) {
  return Step(t, s, Prepare(t, u), dt_s);
}

UavState Step(const UavType& t, const UavState& s, const PreparedControl& c, double dt_s) {
  CartesianState cs = ToCartesian(s);
  StepCartesian(t, &cs, c, dt_s);
  return FromCartesianClamped(t, cs, c.mu_rad);
}

UavState StepEuler(const UavType&, const UavState& s, const Control& u, double dt) {
  // The (v, gamma, psi) form of the equations, evaluated directly.
  const double cg = std::cos(s.gamma_rad), sg = std::sin(s.gamma_rad);
  const double g_over_v = kGravity_mps2 / s.v_mps;
  UavState o = s;
  o.x_m += dt * s.v_mps * cg * std::cos(s.psi_rad);
  o.y_m += dt * s.v_mps * cg * std::sin(s.psi_rad);
  o.z_m += dt * s.v_mps * sg;
  o.v_mps += dt * kGravity_mps2 * (u.nx - sg);
  o.gamma_rad += dt * g_over_v * (u.nz * std::cos(u.mu_rad) - cg);
  o.psi_rad += dt * g_over_v * u.nz * std::sin(u.mu_rad) / cg;
  return o;
}

bool IsFinite(const UavState& s) {
  // 0 * x is NaN exactly when x is NaN or infinite, so one test covers all fields.
  return std::isfinite(0.0 * s.x_m + 0.0 * s.y_m + 0.0 * s.z_m + 0.0 * s.v_mps + 0.0 * s.gamma_rad +
                       0.0 * s.psi_rad + 0.0 * s.mu_rad);
}

bool IsValid(const UavType& t, std::string* error) {
  std::ostringstream os;
  auto fail = [&](const char* key, double value, const std::string& rule) {
    os << key << " = " << value << ": " << rule;
    if (error) *error = os.str();
    return false;
  };
  if (!(t.min_speed_mps > 0)) return fail("min_speed_mps", t.min_speed_mps, "must be > 0");
  if (!(t.max_speed_mps > t.min_speed_mps))
    return fail("max_speed_mps", t.max_speed_mps, "must be > min_speed_mps (" + std::to_string(t.min_speed_mps) + ")");
  if (!(t.max_speed_mps <= 1000)) return fail("max_speed_mps", t.max_speed_mps, "must be <= 1000");
  if (!(t.min_nx < 0 && t.min_nx >= -10)) return fail("min_nx", t.min_nx, "must be in [-10, 0)");
  if (!(t.max_nx > 0 && t.max_nx <= 10)) return fail("max_nx", t.max_nx, "must be in (0, 10]");
  if (!(t.max_nz > 1 && t.max_nz <= 20)) return fail("max_nz", t.max_nz, "must be in (1, 20]");
  if (!(t.max_bank_rad > 0 && t.max_bank_rad < 1.5707963267948966))
    return fail("max_bank_deg", t.max_bank_rad * 180 / kPi, "must be in (0, 90)");
  if (!(t.max_gamma_rad > 0 && t.max_gamma_rad < 1.4))
    return fail("max_gamma_deg", t.max_gamma_rad * 180 / kPi, "must be in (0, 80]");
  if (!(t.max_bank_rate_rps > 0)) return fail("max_bank_rate_dps", t.max_bank_rate_rps * 180 / kPi, "must be > 0");
  return true;
}

}  // namespace uavpursuit::sim
