#include "uavpursuit/sim/dynamics.h"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace uavpursuit::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Time derivative of (x, y, z, v, gamma, psi) for a constant control.
struct Deriv {
  double dx, dy, dz, dv, dgamma, dpsi;
};

inline Deriv F(double v, double gamma, double psi, double nx, double nz_cos_mu, double nz_sin_mu) {
  const double cg = std::cos(gamma), sg = std::sin(gamma);
  const double cp = std::cos(psi), sp = std::sin(psi);
  const double g_over_v = kGravity_mps2 / v;
  return Deriv{v * cg * cp,
               v * cg * sp,
               v * sg,
               kGravity_mps2 * (nx - sg),
               g_over_v * (nz_cos_mu - cg),
               g_over_v * nz_sin_mu / cg};
}

inline UavState Rk4(const UavState& s, double nx, double nz, double mu, double dt) {
  const double ncm = nz * std::cos(mu), nsm = nz * std::sin(mu);
  const Deriv k1 = F(s.v_mps, s.gamma_rad, s.psi_rad, nx, ncm, nsm);
  const double h2 = 0.5 * dt;
  const Deriv k2 = F(s.v_mps + h2 * k1.dv, s.gamma_rad + h2 * k1.dgamma, s.psi_rad + h2 * k1.dpsi, nx, ncm, nsm);
  const Deriv k3 = F(s.v_mps + h2 * k2.dv, s.gamma_rad + h2 * k2.dgamma, s.psi_rad + h2 * k2.dpsi, nx, ncm, nsm);
  const Deriv k4 = F(s.v_mps + dt * k3.dv, s.gamma_rad + dt * k3.dgamma, s.psi_rad + dt * k3.dpsi, nx, ncm, nsm);
  const double w = dt / 6.0;
  UavState o = s;
  o.x_m += w * (k1.dx + 2 * k2.dx + 2 * k3.dx + k4.dx);
  o.y_m += w * (k1.dy + 2 * k2.dy + 2 * k3.dy + k4.dy);
  o.z_m += w * (k1.dz + 2 * k2.dz + 2 * k3.dz + k4.dz);
  o.v_mps += w * (k1.dv + 2 * k2.dv + 2 * k3.dv + k4.dv);
  o.gamma_rad += w * (k1.dgamma + 2 * k2.dgamma + 2 * k3.dgamma + k4.dgamma);
  o.psi_rad += w * (k1.dpsi + 2 * k2.dpsi + 2 * k3.dpsi + k4.dpsi);
  o.mu_rad = mu;
  return o;
}

}  // namespace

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
  return Rk4(s, u.nx, u.nz, u.mu_rad, dt_s);
}

UavState Step(const UavType& t, const UavState& s, const Control& u, double dt_s) {
  const Control c = ClampControl(t, u);
  UavState o = Rk4(s, c.nx, c.nz, c.mu_rad, dt_s);
  o.v_mps = std::clamp(o.v_mps, t.min_speed_mps, t.max_speed_mps);
  o.gamma_rad = std::clamp(o.gamma_rad, -t.max_gamma_rad, t.max_gamma_rad);
  o.psi_rad = WrapPi(o.psi_rad);
  return o;
}

UavState StepEuler(const UavType&, const UavState& s, const Control& u, double dt) {
  const Deriv k = F(s.v_mps, s.gamma_rad, s.psi_rad, u.nx, u.nz * std::cos(u.mu_rad), u.nz * std::sin(u.mu_rad));
  UavState o = s;
  o.x_m += dt * k.dx;
  o.y_m += dt * k.dy;
  o.z_m += dt * k.dz;
  o.v_mps += dt * k.dv;
  o.gamma_rad += dt * k.dgamma;
  o.psi_rad += dt * k.dpsi;
  return o;
}

bool IsFinite(const UavState& s) {
  return std::isfinite(s.x_m) && std::isfinite(s.y_m) && std::isfinite(s.z_m) && std::isfinite(s.v_mps) &&
         std::isfinite(s.gamma_rad) && std::isfinite(s.psi_rad) && std::isfinite(s.mu_rad);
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
