// Autopilot tests: direction commands give the expected bank sign and heading change, and the overload cap,
// roll-rate limit and speed hold behave as documented.
#include "uavpursuit/sim/autopilot.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <vector>

#include "uavpursuit/common/rng.h"
#include "uavpursuit/sim/fast_math.h"

namespace uavpursuit::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDt = 0.05;        // integration step (s)
constexpr double kDecision = 0.25;  // decision interval (s)

UavType PursuerType() {
  UavType t;
  t.min_speed_mps = 35;
  t.max_speed_mps = 100;
  t.min_nx = -0.5;
  t.max_nx = 0.6;
  t.max_nz = 6;
  t.max_bank_rad = 75 * kPi / 180;
  t.max_gamma_rad = 35 * kPi / 180;
  t.max_bank_rate_rps = 120 * kPi / 180;
  return t;
}

// Flies `decisions` decision intervals toward a heading offset `dpsi` (re-commanded every decision relative
// to the initial heading, i.e. toward a fixed world direction).
UavState FlyToward(const UavType& t, UavState s, double world_psi, double gamma, double speed, int decisions,
                   double* max_nz = nullptr, double* max_dmu = nullptr) {
  AutopilotGains g;
  for (int d = 0; d < decisions; ++d) {
    double dx, dy, dz;
    DirectionFromHeadingOffset(s, WrapPi(world_psi - s.psi_rad), gamma, &dx, &dy, &dz);
    const Control u = Autopilot(t, g, s, dx, dy, dz, speed, t.max_nz, kDecision);
    if (max_nz) *max_nz = std::max(*max_nz, u.nz);
    if (max_dmu) *max_dmu = std::max(*max_dmu, std::fabs(u.mu_rad - s.mu_rad));
    for (int k = 0; k < 5; ++k) s = Step(t, s, u, kDt);
  }
  return s;
}

UavState Level(double psi, double v = 60) {
  UavState s;
  s.z_m = 1000;
  s.v_mps = v;
  s.psi_rad = psi;
  return s;
}

TEST(DirectionFromHeadingOffsetTest, UnitVectorAtOffsetAndElevation) {
  const UavState s = Level(0.4);
  double dx, dy, dz;
  DirectionFromHeadingOffset(s, 0.3, 0.2, &dx, &dy, &dz);
  EXPECT_NEAR(dx * dx + dy * dy + dz * dz, 1.0, 1e-12);
  EXPECT_NEAR(std::atan2(dy, dx), 0.7, 1e-12);
  EXPECT_NEAR(std::asin(dz), 0.2, 1e-12);
}

TEST(AutopilotTest, StraightAheadKeepsHeadingWingsLevel) {
  const UavType t = PursuerType();
  const UavState s0 = Level(1.0);
  double dx, dy, dz;
  DirectionFromHeadingOffset(s0, 0.0, 0.0, &dx, &dy, &dz);
  const Control u = Autopilot(t, AutopilotGains{}, s0, dx, dy, dz, 60, t.max_nz, kDecision);
  EXPECT_NEAR(u.mu_rad, 0.0, 1e-12);
  EXPECT_NEAR(u.nz, 1.0, 1e-12);  // cancels gravity in level flight
  EXPECT_NEAR(u.nx, 0.0, 1e-12);  // on speed, level: no tangential overload
  const UavState s = FlyToward(t, s0, 1.0, 0.0, 60, 40);
  EXPECT_NEAR(s.psi_rad, 1.0, 1e-9);
  EXPECT_NEAR(s.z_m, s0.z_m, 1e-6);
  EXPECT_NEAR(s.v_mps, 60, 1e-9);
}

TEST(AutopilotTest, LeftTurnBanksPositiveRightTurnNegative) {
  const UavType t = PursuerType();
  const AutopilotGains g;
  const UavState s0 = Level(0.0);
  double dx, dy, dz;
  // Left: +60 deg heading offset.
  DirectionFromHeadingOffset(s0, kPi / 3, 0.0, &dx, &dy, &dz);
  const Control left = Autopilot(t, g, s0, dx, dy, dz, 60, t.max_nz, kDecision);
  EXPECT_GT(left.mu_rad, 0.1);
  UavState s = s0;
  for (int k = 0; k < 5; ++k) s = Step(t, s, left, kDt);
  EXPECT_GT(s.psi_rad, s0.psi_rad);
  // Right: -60 deg.
  DirectionFromHeadingOffset(s0, -kPi / 3, 0.0, &dx, &dy, &dz);
  const Control right = Autopilot(t, g, s0, dx, dy, dz, 60, t.max_nz, kDecision);
  EXPECT_LT(right.mu_rad, -0.1);
  s = s0;
  for (int k = 0; k < 5; ++k) s = Step(t, s, right, kDt);
  EXPECT_LT(s.psi_rad, s0.psi_rad);
  // Mirror symmetry.
  EXPECT_NEAR(left.mu_rad, -right.mu_rad, 1e-12);
  EXPECT_NEAR(left.nz, right.nz, 1e-12);
  // A held command converges onto the commanded heading.
  const UavState end = FlyToward(t, s0, kPi / 3, 0.0, 60, 60);
  EXPECT_NEAR(end.psi_rad, kPi / 3, 0.02);
}

TEST(AutopilotTest, ClimbCommandRaisesFlightPathAngle) {
  const UavType t = PursuerType();
  const UavState s0 = Level(0.0);
  const UavState up = FlyToward(t, s0, 0.0, 0.3, 60, 20);
  EXPECT_GT(up.gamma_rad, 0.2);
  EXPECT_GT(up.z_m, s0.z_m + 50);
  const UavState down = FlyToward(t, s0, 0.0, -0.3, 60, 20);
  EXPECT_LT(down.gamma_rad, -0.2);
  EXPECT_LT(down.z_m, s0.z_m - 50);
}

TEST(AutopilotTest, RollRateLimitedLevelTurnDoesNotPitchUp) {
  // A level turn commanded from wings level: the roll-rate limit lets the bank grow only 30 deg per decision.
  // The lift must then keep its vertical part at ~cos(gamma) (so the flight-path angle holds); pulling the
  // full turn overload through a shallow bank instead turns the demanded turn into a climb.
  const UavType t = PursuerType();
  const AutopilotGains g;
  UavState s = Level(0.0, 60);
  double max_abs_gamma = 0;
  for (int d = 0; d < 12; ++d) {
    double dx, dy, dz;
    DirectionFromHeadingOffset(s, WrapPi(kPi / 2 - s.psi_rad), 0.0, &dx, &dy, &dz);
    const Control u = Autopilot(t, g, s, dx, dy, dz, 60, t.max_nz, kDecision);
    EXPECT_LE(u.nz * std::cos(u.mu_rad), std::cos(s.gamma_rad) + 0.05)
        << "decision " << d << ": vertical lift " << u.nz * std::cos(u.mu_rad) << " (nz " << u.nz << ", mu "
        << u.mu_rad << ")";
    for (int k = 0; k < 5; ++k) s = Step(t, s, u, kDt);
    max_abs_gamma = std::max(max_abs_gamma, std::fabs(s.gamma_rad));
  }
  EXPECT_LT(max_abs_gamma, 0.02) << "a level turn command changed the flight-path angle";
  EXPECT_NEAR(s.z_m, 1000, 10.0);
  EXPECT_GT(s.psi_rad, 1.0) << "and it still turns";
}

TEST(AutopilotTest, NormalOverloadNeverExceedsCap) {
  const UavType t = PursuerType();
  const AutopilotGains g;
  Rng rng(7);
  for (int k = 0; k < 5000; ++k) {
    UavState s = Level(rng.Uniform(-kPi, kPi), rng.Uniform(t.min_speed_mps, t.max_speed_mps));
    s.gamma_rad = rng.Uniform(-t.max_gamma_rad, t.max_gamma_rad);
    s.mu_rad = rng.Uniform(-t.max_bank_rad, t.max_bank_rad);
    double dx, dy, dz;
    DirectionFromHeadingOffset(s, rng.Uniform(-kPi, kPi), rng.Uniform(-1.0, 1.0), &dx, &dy, &dz);
    const double cap = rng.Uniform(1.0, 8.0);
    const Control u = Autopilot(t, g, s, dx, dy, dz, 60, cap, kDecision);
    ASSERT_LE(u.nz, std::min(cap, t.max_nz)) << "k=" << k;
    ASSERT_GE(u.nz, 0.0) << "no negative-g pushes";
    ASSERT_LE(std::fabs(u.mu_rad), t.max_bank_rad);
    ASSERT_GE(u.nx, t.min_nx);
    ASSERT_LE(u.nx, t.max_nx);
  }
  // A hard pull-up (wings level, so neither bank limit binds) saturates at the cap, then at the type's limit.
  const UavState s = Level(0.0, 90);
  double dx, dy, dz;
  DirectionFromHeadingOffset(s, 0.0, 0.5, &dx, &dy, &dz);
  EXPECT_DOUBLE_EQ(Autopilot(t, g, s, dx, dy, dz, 90, 2.0, kDecision).nz, 2.0);
  EXPECT_DOUBLE_EQ(Autopilot(t, g, s, dx, dy, dz, 90, 50.0, kDecision).nz, t.max_nz);
}

TEST(AutopilotTest, RollRateLimitRespected) {
  const UavType t = PursuerType();
  const AutopilotGains g;
  const double max_dmu = t.max_bank_rate_rps * kDecision;
  Rng rng(11);
  int saturated = 0;
  for (int k = 0; k < 5000; ++k) {
    UavState s = Level(rng.Uniform(-kPi, kPi), rng.Uniform(t.min_speed_mps, t.max_speed_mps));
    s.gamma_rad = rng.Uniform(-t.max_gamma_rad, t.max_gamma_rad);
    s.mu_rad = rng.Uniform(-t.max_bank_rad, t.max_bank_rad);
    double dx, dy, dz;
    DirectionFromHeadingOffset(s, rng.Uniform(-kPi, kPi), rng.Uniform(-1.0, 1.0), &dx, &dy, &dz);
    const Control u = Autopilot(t, g, s, dx, dy, dz, 60, t.max_nz, kDecision);
    ASSERT_LE(std::fabs(u.mu_rad - s.mu_rad), max_dmu + 1e-12) << "k=" << k;
    saturated += std::fabs(std::fabs(u.mu_rad - s.mu_rad) - max_dmu) < 1e-12;
  }
  EXPECT_GT(saturated, 100) << "the limit must actually bind in this sample";
  // Reversing from a hard left bank to a hard right turn takes several decisions.
  UavState s = Level(0.0);
  s.mu_rad = 1.0;
  double dx, dy, dz;
  DirectionFromHeadingOffset(s, -1.5, 0.0, &dx, &dy, &dz);
  const Control u = Autopilot(t, g, s, dx, dy, dz, 60, t.max_nz, kDecision);
  EXPECT_NEAR(u.mu_rad, 1.0 - max_dmu, 1e-12);
}

TEST(AutopilotTest, SpeedHoldRaisesNxWhenSlowLowersWhenFast) {
  const UavType t = PursuerType();
  const AutopilotGains g;
  for (double gamma : {-0.2, 0.0, 0.3}) {
    UavState s = Level(0.0, 50);
    s.gamma_rad = gamma;
    double dx, dy, dz;
    DirectionFromHeadingOffset(s, 0.0, gamma, &dx, &dy, &dz);
    const Control slow = Autopilot(t, g, s, dx, dy, dz, 80, t.max_nz, kDecision);
    const Control on = Autopilot(t, g, s, dx, dy, dz, 50, t.max_nz, kDecision);
    const Control fast = Autopilot(t, g, s, dx, dy, dz, 40, t.max_nz, kDecision);
    EXPECT_NEAR(on.nx, std::sin(gamma), 1e-12) << "on speed: nx only balances gravity";
    EXPECT_GT(slow.nx, on.nx);
    EXPECT_LT(fast.nx, on.nx);
  }
  // Held, the speed converges to the command (clamped to the type's range).
  const UavState s = FlyToward(t, Level(0.0, 50), 0.0, 0.0, 80, 80);
  EXPECT_NEAR(s.v_mps, 80, 0.5);
  const UavState c = FlyToward(t, Level(0.0, 50), 0.0, 0.0, 500, 120);
  EXPECT_NEAR(c.v_mps, t.max_speed_mps, 1.0);
}

std::vector<StepKernel> Kernels() {
  std::vector<StepKernel> k = {StepKernel::kScalar, StepKernel::kAuto};
  if (StepKernelAvailable(StepKernel::kAvx)) k.push_back(StepKernel::kAvx);
  if (StepKernelAvailable(StepKernel::kAvx512)) k.push_back(StepKernel::kAvx512);
  return k;
}

bool SameBits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

TEST(FastAtan2ManyTest, EveryKernelBitwiseEqualToScalarIncludingSpecialValues) {
  const double inf = std::numeric_limits<double>::infinity(), nan = std::numeric_limits<double>::quiet_NaN();
  const double special[] = {0.0, -0.0, 1.0, -1.0, 1e-310, -1e-310, 1e300, -1e300, inf, -inf, nan, 3.0, -2.5};
  std::vector<double> y, x;
  for (double a : special)
    for (double b : special) y.push_back(a), x.push_back(b);
  Rng rng(7);
  for (int i = 0; i < 3001; ++i) {  // odd count: a scalar tail after the 4-lane blocks
    y.push_back(rng.Uniform(-2, 2) * std::pow(10.0, rng.Uniform(-6, 6)));
    x.push_back(rng.Uniform(-2, 2) * std::pow(10.0, rng.Uniform(-6, 6)));
  }
  for (StepKernel k : Kernels()) {
    std::vector<double> out(y.size());
    FastAtan2Many(static_cast<int>(y.size()), y.data(), x.data(), out.data(), k);
    int bad = 0;
    for (size_t i = 0; i < y.size(); ++i) {
      const double ref = FastAtan2(y[i], x[i]);
      if (!SameBits(out[i], ref) && !(std::isnan(out[i]) && std::isnan(ref))) {
        if (++bad < 5) ADD_FAILURE() << "kernel " << static_cast<int>(k) << " atan2(" << y[i] << ", " << x[i]
                                     << ") = " << out[i] << " vs " << ref;
      }
    }
    EXPECT_EQ(bad, 0);
  }
}

TEST(FastSinCosManyTest, EveryKernelBitwiseEqualToScalarIncludingSpecialValues) {
  // Special values (signed zeros, the +-1e6 edge of the fast path, huge, infinite, NaN), multiples of pi/4
  // on both sides (every quadrant and the rounding ties), then random angles of every magnitude; every
  // count from 0 to 20 (tails of both vector widths) and one long array.
  const double inf = std::numeric_limits<double>::infinity(), nan = std::numeric_limits<double>::quiet_NaN();
  std::vector<double> a = {0.0, -0.0, 1e-310, -1e-310, 999999.99, -999999.99, 1e6, -1e6, 3e7, -1e300, inf, -inf, nan};
  for (int k = -40; k <= 40; ++k) a.push_back(k * kPi / 4);
  Rng rng(11);
  for (int i = 0; i < 3001; ++i) a.push_back(rng.Uniform(-1, 1) * std::pow(10.0, rng.Uniform(-8, 5)));
  int checked = 0;
  for (StepKernel k : Kernels()) {
    for (int n = 0; n <= 20; ++n) {
      for (int start : {0, 5, 17}) {
        std::vector<double> s(n, -7), c(n, -7);
        FastSinCosMany(n, a.data() + start, s.data(), c.data(), k);
        for (int i = 0; i < n; ++i) {
          double rs, rc;
          FastSinCos(a[start + i], &rs, &rc);
          ASSERT_TRUE((SameBits(s[i], rs) || (std::isnan(s[i]) && std::isnan(rs))) &&
                      (SameBits(c[i], rc) || (std::isnan(c[i]) && std::isnan(rc))))
              << "kernel " << static_cast<int>(k) << " n " << n << " angle " << a[start + i];
          ++checked;
        }
      }
    }
    std::vector<double> s(a.size()), c(a.size());
    FastSinCosMany(static_cast<int>(a.size()), a.data(), s.data(), c.data(), k);
    for (size_t i = 0; i < a.size(); ++i) {
      double rs, rc;
      FastSinCos(a[i], &rs, &rc);
      EXPECT_TRUE((SameBits(s[i], rs) || (std::isnan(s[i]) && std::isnan(rs))) &&
                  (SameBits(c[i], rc) || (std::isnan(c[i]) && std::isnan(rc))))
          << "kernel " << static_cast<int>(k) << " angle " << a[i];
    }
  }
  EXPECT_GT(checked, 1000);
}

TEST(DirectionFromHeadingOffsetManyTest, EveryKernelBitwiseEqualToOneUavAtATime) {
  Rng rng(3);
  for (int n = 0; n <= kAutopilotMaxBatch; n += (n < 10 ? 1 : 9)) {
    std::vector<UavState> st(n);
    std::vector<const UavState*> sp(n);
    std::vector<double> dpsi(n), gamma(n);
    for (int k = 0; k < n; ++k) {
      st[k].psi_rad = rng.Uniform(-kPi, kPi);
      sp[k] = &st[k];
      dpsi[k] = rng.Uniform(-kPi, kPi);
      gamma[k] = rng.Uniform(-1.2, 1.2);
    }
    for (StepKernel kern : Kernels()) {
      std::vector<AutopilotCommand> cmd(n);
      DirectionFromHeadingOffsetMany(n, sp.data(), dpsi.data(), gamma.data(), cmd.data(), kern);
      for (int k = 0; k < n; ++k) {
        double sg, cg, sp2, cp;  // the definition: FastSinCos of the flight-path angle and the new heading
        FastSinCos(gamma[k], &sg, &cg);
        FastSinCos(st[k].psi_rad + dpsi[k], &sp2, &cp);
        EXPECT_TRUE(SameBits(cmd[k].dx, cg * cp) && SameBits(cmd[k].dy, cg * sp2) && SameBits(cmd[k].dz, sg))
            << "n " << n << " uav " << k << " kernel " << static_cast<int>(kern);
        EXPECT_EQ(cmd[k].speed_mps, AutopilotCommand{}.speed_mps);  // the other fields untouched
      }
    }
  }
}

TEST(AutopilotManyTest, EveryKernelBitwiseEqualToOneUavAtATime) {
  // 1..64 UAVs of two types with random states and commands (straight behind, vertical, over the g cap and
  // beyond the roll-rate limit included): each control bitwise equal to Autopilot on that UAV alone.
  UavType types[2] = {PursuerType(), PursuerType()};
  types[1].max_nz = 4;
  types[1].max_bank_rate_rps = 2.0;
  AutopilotGains g;
  Rng rng(99);
  for (int n = 1; n <= kAutopilotMaxBatch; n += (n < 9 ? 1 : 5)) {
    std::vector<UavState> st(n);
    std::vector<AutopilotCommand> cmd(n);
    std::vector<const UavType*> tp(n);
    std::vector<const UavState*> sp(n);
    for (int k = 0; k < n; ++k) {
      tp[k] = &types[k % 2];
      UavState& s = st[k];
      s.v_mps = rng.Uniform(35, 100);
      s.gamma_rad = rng.Uniform(-0.6, 0.6);
      s.psi_rad = rng.Uniform(-kPi, kPi);
      s.mu_rad = (k % 5 == 0) ? 0.0 : rng.Uniform(-1.3, 1.3);
      sp[k] = &s;
      AutopilotCommand& c = cmd[k];
      const double az = (k % 7 == 3) ? s.psi_rad + kPi : rng.Uniform(-kPi, kPi);  // straight behind
      const double el = (k % 11 == 4) ? kPi / 2 : rng.Uniform(-1.2, 1.2);         // straight up
      c.dx = std::cos(el) * std::cos(az);
      c.dy = std::cos(el) * std::sin(az);
      c.dz = std::sin(el);
      c.speed_mps = rng.Uniform(20, 120);
      c.max_nz = rng.Uniform(1, 8);
    }
    for (StepKernel kern : Kernels()) {
      std::vector<Control> out(n);
      AutopilotMany(n, tp.data(), g, sp.data(), cmd.data(), kDecision, out.data(), kern);
      for (int k = 0; k < n; ++k) {
        const Control ref = Autopilot(*tp[k], g, st[k], cmd[k].dx, cmd[k].dy, cmd[k].dz, cmd[k].speed_mps,
                                      cmd[k].max_nz, kDecision);
        EXPECT_TRUE(SameBits(out[k].nx, ref.nx) && SameBits(out[k].nz, ref.nz) && SameBits(out[k].mu_rad, ref.mu_rad))
            << "n " << n << " uav " << k << " kernel " << static_cast<int>(kern);
      }
    }
  }
}

}  // namespace
}  // namespace uavpursuit::sim
