#include "uavpursuit/sim/autopilot.h"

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

Control Autopilot(const UavType& t, const AutopilotGains& gains, const UavState& s, double dx, double dy,
                  double dz, double speed_mps, double max_nz, double dt_decision_s) {
  double sg, cg;
  FastSinCos(s.gamma_rad, &sg, &cg);
  // Decoupled channels: flight-path angle and heading errors each set a commanded rate (turn gain), so a
  // hard turn does not drag the nose up or down and a climb command does not change the heading.
  const double h = std::sqrt(dx * dx + dy * dy);
  const double gamma_c = std::clamp(FastAtan2(dz, h), -0.95 * t.max_gamma_rad, 0.95 * t.max_gamma_rad);
  double dpsi = (h > 1e-9) ? WrapPi(FastAtan2(dy, dx) - s.psi_rad) : 0.0;
  // A command straight behind: turn toward the side the UAV is already banked to.
  if (std::fabs(dpsi) > 3.1415 && s.mu_rad != 0) dpsi = std::copysign(std::fabs(dpsi), s.mu_rad);
  const double gamma_rate = gains.turn_gain_ps * (gamma_c - s.gamma_rad);
  const double psi_rate = gains.turn_gain_ps * dpsi;
  // Lift (in g) in the plane normal to the velocity: up component ln, left component ll.
  double ln = cg + s.v_mps * gamma_rate / kGravity_mps2;
  double ll = s.v_mps * cg * psi_rate / kGravity_mps2;
  ln = std::max(ln, 0.0);  // no negative-g pushes: dive by banking, as fixed-wing UAVs do
  const double nz_cap = std::min(max_nz, t.max_nz);
  // Over the g limit, keep the vertical balance first and turn with what is left (vertical priority);
  // otherwise a hard turn would let the nose drop or balloon.
  if (ln * ln + ll * ll > nz_cap * nz_cap) {
    ln = std::min(ln, nz_cap);
    ll = std::copysign(std::sqrt(std::max(0.0, nz_cap * nz_cap - ln * ln)), ll);
  }
  const double n_wanted = std::sqrt(ln * ln + ll * ll);
  const double mu_wanted = (n_wanted > 1e-9) ? FastAtan2(ll, ln) : s.mu_rad;
  // Roll-rate limit over the decision window, then the bank limit.
  const double dmu = t.max_bank_rate_rps * dt_decision_s;
  double mu = std::clamp(mu_wanted, s.mu_rad - dmu, s.mu_rad + dmu);
  mu = std::clamp(mu, -t.max_bank_rad, t.max_bank_rad);
  // While the bank lags the wanted one, hold the wanted vertical lift (a rate-limited level turn stays level).
  double nz = n_wanted;
  if (mu != mu_wanted) nz = ln / std::max(std::cos(mu), 0.05);
  nz = std::min(nz, nz_cap);

  Control u;
  u.nz = nz;
  u.mu_rad = mu;
  const double v_cmd = std::clamp(speed_mps, t.min_speed_mps, t.max_speed_mps);
  u.nx = std::clamp(sg + gains.speed_gain_ps * (v_cmd - s.v_mps) / kGravity_mps2, t.min_nx, t.max_nx);
  return u;
}

}  // namespace uavpursuit::sim
