#include "uavpursuit/sim/autopilot.h"

#include <algorithm>
#include <cmath>

namespace uavpursuit::sim {

void DirectionFromHeadingOffset(const UavState& s, double dpsi_rad, double gamma_rad, double* dx, double* dy,
                                double* dz) {
  const double psi = s.psi_rad + dpsi_rad;
  const double cg = std::cos(gamma_rad);
  *dx = cg * std::cos(psi);
  *dy = cg * std::sin(psi);
  *dz = std::sin(gamma_rad);
}

Control Autopilot(const UavType& t, const AutopilotGains& gains, const UavState& s, double dx, double dy,
                  double dz, double speed_mps, double max_nz, double dt_decision_s) {
  const double cg = std::cos(s.gamma_rad), sg = std::sin(s.gamma_rad);
  const double cp = std::cos(s.psi_rad), sp = std::sin(s.psi_rad);
  // Body-ish frame: e_v along velocity, e_n "up" in the vertical plane, e_l horizontal to the left.
  const double ev[3] = {cg * cp, cg * sp, sg};
  const double en[3] = {-sg * cp, -sg * sp, cg};
  const double el[3] = {-sp, cp, 0.0};

  // Keep the commanded direction inside the flight-path-angle limit.
  const double max_dz = std::sin(0.95 * t.max_gamma_rad);
  if (dz > max_dz || dz < -max_dz) {
    const double h = std::sqrt(std::max(dx * dx + dy * dy, 1e-12));
    const double clamped = std::clamp(dz, -max_dz, max_dz);
    const double sh = std::sqrt(1 - clamped * clamped) / h;
    dx *= sh;
    dy *= sh;
    dz = clamped;
  }

  // Direction error and the unit normal toward the command.
  const double c = std::clamp(dx * ev[0] + dy * ev[1] + dz * ev[2], -1.0, 1.0);
  double wn = dx * en[0] + dy * en[1] + dz * en[2];
  double wl = dx * el[0] + dy * el[1];
  double wnorm = std::sqrt(wn * wn + wl * wl);
  if (wnorm < 1e-9) {
    // Command straight ahead (nothing to do) or straight behind: turn toward the current bank side.
    wn = 0;
    wl = s.mu_rad >= 0 ? 1.0 : -1.0;
    wnorm = c > 0 ? 0.0 : 1.0;
  }
  const double angle_err = std::acos(c);
  const double omega_rps = gains.turn_gain_ps * angle_err;
  const double a_g = s.v_mps * omega_rps / kGravity_mps2;  // normal acceleration demand (g)
  double ln = cg, ll = 0;                                   // lift that cancels gravity's normal part
  if (wnorm > 0) {
    ln += a_g * wn / wnorm;
    ll += a_g * wl / wnorm;
  }
  ln = std::max(ln, 0.0);  // no negative-g pushes: dive by banking, as fixed-wing UAVs do
  const double nz_cap = std::min(max_nz, t.max_nz);
  double nz = std::sqrt(ln * ln + ll * ll);
  double mu = (nz > 1e-9) ? std::atan2(ll, ln) : s.mu_rad;
  // Roll-rate limit over the decision window, then the bank limit.
  const double dmu = t.max_bank_rate_rps * dt_decision_s;
  mu = std::clamp(mu, s.mu_rad - dmu, s.mu_rad + dmu);
  mu = std::clamp(mu, -t.max_bank_rad, t.max_bank_rad);
  nz = std::min(nz, nz_cap);

  Control u;
  u.nz = nz;
  u.mu_rad = mu;
  const double v_cmd = std::clamp(speed_mps, t.min_speed_mps, t.max_speed_mps);
  u.nx = std::clamp(sg + gains.speed_gain_ps * (v_cmd - s.v_mps) / kGravity_mps2, t.min_nx, t.max_nx);
  return u;
}

}  // namespace uavpursuit::sim
