#include "uavpursuit/policy/pn.h"

#include <algorithm>
#include <cmath>

#include "uavpursuit/common/error.h"
#include "uavpursuit/policy/heuristic.h"  // LinesOfSight, PointAlong, VelocityW
#include "uavpursuit/policy/registry.h"

namespace uavpursuit::policy {

namespace {

constexpr int kMaxP = env::PursuitEnv::kMaxUavs;
constexpr double kHalfPi = 1.5707963267948966;
/// cos(60 deg): beyond this look angle (or when not closing) PN hands over to pure pursuit.
constexpr double kCosMaxLook = 0.5;

void Cross(const double* a, const double* b, double* out) {
  out[0] = a[1] * b[2] - a[2] * b[1];
  out[1] = a[2] * b[0] - a[0] * b[2];
  out[2] = a[0] * b[1] - a[1] * b[0];
}

double Dot(const double* a, const double* b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

}  // namespace

void PnActions(const env::PursuitEnv& env, double nav_constant, PnVariant variant, float* actions) {
  const env::EnvState& st = env.state();
  const double turn_gain = env.scenario().autopilot_turn_gain_ps;
  int who[kMaxP], target[kMaxP];
  double r[kMaxP][3];
  const int m = LinesOfSight(env, actions, who, target, r);
  double aim[kMaxP][3];
  for (int q = 0; q < m; ++q) {
    for (int k = 0; k < 3; ++k) aim[q][k] = r[q][k];  // pure pursuit unless PN applies
    double vp[3], ve[3], vr[3];
    VelocityW(st.uav[who[q]], vp);
    VelocityW(st.uav[target[q]], ve);
    for (int k = 0; k < 3; ++k) vr[k] = ve[k] - vp[k];
    const double r2 = Dot(r[q], r[q]);
    const double v = std::sqrt(Dot(vp, vp));
    if (r2 < 1e-6 || v < 1e-6) continue;
    const double rn = std::sqrt(r2);
    const double closing_mps = -Dot(r[q], vr) / rn;
    const double u[3] = {r[q][0] / rn, r[q][1] / rn, r[q][2] / rn};
    const double vhat[3] = {vp[0] / v, vp[1] / v, vp[2] / v};
    if (closing_mps <= 0 || Dot(vhat, u) < kCosMaxLook) continue;
    double omega[3], a[3];  // LOS rate (rad/s) and PN acceleration (m/s^2)
    Cross(r[q], vr, omega);
    for (double& w : omega) w /= r2;
    if (variant == PnVariant::kPure) {
      Cross(omega, vhat, a);  // N * V_p * (Omega x v_hat): already perpendicular to the velocity
      for (double& x : a) x *= nav_constant * v;
    } else {
      Cross(omega, u, a);  // N * V_c * (Omega x r_hat)
      for (double& x : a) x *= nav_constant * closing_mps;
    }
    const double along = Dot(a, vhat);
    for (int k = 0; k < 3; ++k) a[k] -= along * vhat[k];
    const double a_perp = std::sqrt(Dot(a, a));
    if (a_perp < 1e-9) {
      for (int k = 0; k < 3; ++k) aim[q][k] = vhat[k];  // on a collision course: hold the direction
      continue;
    }
    const double theta = std::min(a_perp / (v * turn_gain), kHalfPi);
    const double c = std::cos(theta), s = std::sin(theta);
    for (int k = 0; k < 3; ++k) aim[q][k] = c * vhat[k] + s * a[k] / a_perp;
  }
  PointAlong(env, m, who, aim, actions);
}

PnPolicy::PnPolicy(double nav_constant, PnVariant variant) : nav_constant_(nav_constant), variant_(variant) {
  UAVP_CHECK(nav_constant > 0);
}

namespace {

MethodInfo PnMethod() {
  MethodInfo m;
  m.name = "pn";
  m.kind = MethodKind::kRule;
  m.summary =
      "proportional navigation at the nearest evader, pure pursuit beyond 60 deg look (not in the paper); "
      "parameters pn:nav_constant=N (default 3, in (0, 10]),variant=pure|true";
  m.rank = 20;
  m.team_size_independent = true;
  m.make_rule = [](const env::Scenario&, RuleParams& params) {
    const double n = params.Double("nav_constant", kDefaultNavigationConstant, 0, 10, /*lo_open=*/true);
    const std::string v = params.Enum("variant", {"pure", "true"}, "pure");
    return std::make_unique<PnPolicy>(n, v == "true" ? PnVariant::kTrue : PnVariant::kPure);
  };
  return m;
}

}  // namespace
}  // namespace uavpursuit::policy

UAVP_REGISTER_METHOD(pn, uavpursuit::policy::PnMethod())
