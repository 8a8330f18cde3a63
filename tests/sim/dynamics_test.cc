// Flight-model tests against analytic answers: straight level flight, the coordinated level turn
// (radius v^2 / (g sqrt(n^2 - 1))), the steady climb, the integrators' convergence order, and the limits
// Step() enforces under random controls.
#include "uavpursuit/sim/dynamics.h"

#include <gtest/gtest.h>

#include <stdexcept>

#include <cmath>
#include <cstring>
#include <limits>
#include <vector>

#include "uavpursuit/common/rng.h"

namespace uavpursuit::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;

// A type whose limits are far from every test manoeuvre, so Step() behaves like the raw integrator.
UavType WideType() {
  UavType t;
  t.min_speed_mps = 10;
  t.max_speed_mps = 300;
  t.min_nx = -5;
  t.max_nx = 5;
  t.max_nz = 15;
  t.max_bank_rad = 1.5;
  t.max_gamma_rad = 1.3;
  t.max_bank_rate_rps = 10;
  return t;
}

double StateError(const UavState& a, const UavState& b) {
  // Position error (m) plus speed (m/s) and angle errors scaled to metres by a 100 m lever arm.
  const double dx = a.x_m - b.x_m, dy = a.y_m - b.y_m, dz = a.z_m - b.z_m;
  return std::sqrt(dx * dx + dy * dy + dz * dz) + std::fabs(a.v_mps - b.v_mps) +
         100 * (std::fabs(a.gamma_rad - b.gamma_rad) + std::fabs(WrapPi(a.psi_rad - b.psi_rad)));
}

TEST(DynamicsTest, StraightLevelFlightKeepsSpeedAltitudeHeading) {
  const UavType t = WideType();
  UavState s;
  s.x_m = 100;
  s.y_m = -50;
  s.z_m = 1200;
  s.v_mps = 70;
  s.psi_rad = 0.7;
  const Control u{0.0 /* nx = sin(0) */, 1.0, 0.0};
  const double dt = 0.05;
  const int n = 2000;  // 100 s
  UavState x = s;
  for (int k = 0; k < n; ++k) x = Step(t, x, u, dt);
  // Constant to rounding (the integrator may carry the state in another form, e.g. Cartesian velocity).
  EXPECT_NEAR(x.v_mps, s.v_mps, 1e-9 * s.v_mps);
  EXPECT_NEAR(x.z_m, s.z_m, 1e-9);
  EXPECT_NEAR(x.gamma_rad, 0.0, 1e-12);
  EXPECT_NEAR(x.psi_rad, s.psi_rad, 1e-12);
  EXPECT_EQ(x.mu_rad, 0.0);
  const double dist = std::hypot(x.x_m - s.x_m, x.y_m - s.y_m);
  const double expected = s.v_mps * n * dt;
  EXPECT_NEAR(dist / expected, 1.0, 1e-9) << "dist=" << dist << " expected=" << expected;
  // The displacement points along the heading.
  EXPECT_NEAR(std::atan2(x.y_m - s.y_m, x.x_m - s.x_m), s.psi_rad, 1e-12);
}

TEST(DynamicsTest, CoordinatedLevelTurnRadiusAndRate) {
  const double v = 60, n = 2.5;
  const double mu = std::acos(1.0 / n);
  const double omega = kGravity_mps2 * std::sqrt(n * n - 1) / v;  // psi rate (rad/s)
  const double radius = v * v / (kGravity_mps2 * std::sqrt(n * n - 1));
  UavState s;
  s.z_m = 1000;
  s.v_mps = v;
  s.psi_rad = 0.3;
  const Control u{0.0, n, mu};
  // Centre of the turn: a left bank (mu > 0) turns toward +psi, so the centre lies to the left.
  const double cx = s.x_m - radius * std::sin(s.psi_rad);
  const double cy = s.y_m + radius * std::cos(s.psi_rad);

  // Psi rate over one short step.
  const UavState one = StepRk4Raw(s, u, 0.01);
  EXPECT_NEAR((one.psi_rad - s.psi_rad) / 0.01, omega, 1e-9);
  EXPECT_GT(one.psi_rad, s.psi_rad) << "positive bank must turn left (psi increasing)";

  // One full circle with small steps: every point lies on the predicted circle and the path closes.
  const double period = 2 * kPi / omega;
  const double dt = 0.002;
  const int steps = static_cast<int>(period / dt);
  UavState x = s;
  double max_radius_err = 0, turned = 0;  // heading change, unwrapped (the step may wrap psi)
  for (int k = 0; k < steps; ++k) {
    const double before = x.psi_rad;
    x = StepRk4Raw(x, u, dt);
    turned += WrapPi(x.psi_rad - before);
    max_radius_err = std::max(max_radius_err, std::fabs(std::hypot(x.x_m - cx, x.y_m - cy) - radius));
  }
  const double before = x.psi_rad;
  x = StepRk4Raw(x, u, period - steps * dt);
  turned += WrapPi(x.psi_rad - before);
  EXPECT_LT(max_radius_err, 1e-6) << "radius " << radius;
  EXPECT_LT(std::hypot(x.x_m - s.x_m, x.y_m - s.y_m), 1e-6);
  EXPECT_NEAR(x.z_m, s.z_m, 1e-6);
  EXPECT_NEAR(x.v_mps, v, 1e-9);
  EXPECT_NEAR(x.gamma_rad, 0.0, 1e-9);
  EXPECT_NEAR(turned, 2 * kPi, 1e-9);
}

TEST(DynamicsTest, SteadyClimbKeepsGammaAndSpeed) {
  const UavType t = WideType();
  const double gamma = 0.2;
  UavState s;
  s.z_m = 500;
  s.v_mps = 55;
  s.gamma_rad = gamma;
  s.psi_rad = -2.0;
  const Control u{std::sin(gamma), std::cos(gamma), 0.0};
  UavState x = s;
  const double dt = 0.05;
  const int n = 400;
  for (int k = 0; k < n; ++k) x = Step(t, x, u, dt);
  const double time = n * dt;
  EXPECT_NEAR(x.gamma_rad, gamma, 1e-12);
  EXPECT_NEAR(x.v_mps, s.v_mps, 1e-9);
  EXPECT_NEAR(x.psi_rad, s.psi_rad, 1e-12);
  EXPECT_NEAR(x.z_m - s.z_m, s.v_mps * std::sin(gamma) * time, 1e-7);
  EXPECT_NEAR(std::hypot(x.x_m - s.x_m, x.y_m - s.y_m), s.v_mps * std::cos(gamma) * time, 1e-7);
}

TEST(DynamicsTest, SpeedRateIsGTimesExcessTangentialOverload) {
  // dv/dt = g (nx - sin gamma): with nz = cos(gamma) the flight-path angle stays put, so dv/dt is constant.
  const double gamma = 0.15, excess = 0.1;
  UavState s;
  s.v_mps = 50;
  s.gamma_rad = gamma;
  const Control u{std::sin(gamma) + excess, std::cos(gamma), 0.0};
  UavState x = s;
  for (int k = 0; k < 100; ++k) x = StepRk4Raw(x, u, 0.02);
  EXPECT_NEAR(x.v_mps - s.v_mps, kGravity_mps2 * excess * 2.0, 1e-9);
  EXPECT_NEAR(x.gamma_rad, gamma, 1e-12);
}

// Integrates a turning, climbing, accelerating manoeuvre over `time` seconds.
template <typename StepFn>
UavState Integrate(StepFn step, double dt, double time) {
  UavState s;
  s.z_m = 1000;
  s.v_mps = 60;
  s.gamma_rad = 0.1;
  s.psi_rad = 0.3;
  const Control u{0.3, 2.5, 0.7};
  const int n = static_cast<int>(time / dt + 0.5);
  for (int k = 0; k < n; ++k) s = step(s, u, dt);
  return s;
}

TEST(DynamicsTest, Rk4IsFourthOrder) {
  auto rk4 = [](const UavState& s, const Control& u, double dt) { return StepRk4Raw(s, u, dt); };
  const double time = 4.0;
  const UavState ref = Integrate(rk4, 0.2 / 128, time);
  const double e1 = StateError(Integrate(rk4, 0.2, time), ref);
  const double e2 = StateError(Integrate(rk4, 0.1, time), ref);
  const double e3 = StateError(Integrate(rk4, 0.05, time), ref);
  ASSERT_GT(e3, 1e-9) << "error too small to measure the order";
  EXPECT_GT(e1 / e2, 12.0) << "e(0.2)=" << e1 << " e(0.1)=" << e2;
  EXPECT_LT(e1 / e2, 20.0) << "e(0.2)=" << e1 << " e(0.1)=" << e2;
  EXPECT_GT(e2 / e3, 12.0) << "e(0.1)=" << e2 << " e(0.05)=" << e3;
  EXPECT_LT(e2 / e3, 20.0) << "e(0.1)=" << e2 << " e(0.05)=" << e3;
}

TEST(DynamicsTest, EulerIsFirstOrder) {
  const UavType t = WideType();
  auto rk4 = [](const UavState& s, const Control& u, double dt) { return StepRk4Raw(s, u, dt); };
  auto euler = [&t](const UavState& s, const Control& u, double dt) { return StepEuler(t, s, u, dt); };
  const double time = 4.0;
  const UavState ref = Integrate(rk4, 0.2 / 128, time);
  const double e1 = StateError(Integrate(euler, 0.02, time), ref);
  const double e2 = StateError(Integrate(euler, 0.01, time), ref);
  EXPECT_GT(e1 / e2, 1.8) << "e(0.02)=" << e1 << " e(0.01)=" << e2;
  EXPECT_LT(e1 / e2, 2.2) << "e(0.02)=" << e1 << " e(0.01)=" << e2;
}

TEST(DynamicsTest, LimitsNeverExceededUnderRandomControls) {
  UavType t;  // the 3v1_fan pursuer
  t.min_speed_mps = 35;
  t.max_speed_mps = 100;
  t.min_nx = -0.5;
  t.max_nx = 0.6;
  t.max_nz = 6;
  t.max_bank_rad = 75 * kPi / 180;
  t.max_gamma_rad = 35 * kPi / 180;
  t.max_bank_rate_rps = 120 * kPi / 180;
  Rng rng(12345);
  UavState s;
  s.z_m = 1000;
  int speed_floor_hits = 0, speed_ceiling_hits = 0, gamma_hits = 0, wraps = 0;
  Control u;
  for (int k = 0; k < 10000; ++k) {
    // A new random control every 10 steps (held, so turns and climbs develop); every other 300-step phase
    // forces full thrust or full braking (wings level, climbing) so the speed limits are reached.
    if (k % 10 == 0) u = Control{rng.Uniform(-3, 3), rng.Uniform(-12, 12), rng.Uniform(-3.5, 3.5)};
    if (k % 600 < 300) u.nx = (k % 1200 < 600) ? 3.0 : -3.0;
    if (k % 1200 >= 600 && k % 1200 < 900) u.mu_rad = 0.0;  // braking while climbing: speed floor
    const double psi_before = s.psi_rad;
    s = Step(t, s, u, 0.05);
    ASSERT_TRUE(IsFinite(s)) << "step " << k;
    ASSERT_GE(s.v_mps, t.min_speed_mps) << "step " << k << ": below by " << t.min_speed_mps - s.v_mps;
    ASSERT_LE(s.v_mps, t.max_speed_mps) << "step " << k << ": above by " << s.v_mps - t.max_speed_mps;
    ASSERT_LE(std::fabs(s.gamma_rad), t.max_gamma_rad)
        << "step " << k << ": above by " << std::fabs(s.gamma_rad) - t.max_gamma_rad;
    ASSERT_LE(std::fabs(s.mu_rad), t.max_bank_rad) << "step " << k;
    ASSERT_GT(s.psi_rad, -kPi) << "step " << k;
    ASSERT_LE(s.psi_rad, kPi) << "step " << k;
    speed_floor_hits += s.v_mps < t.min_speed_mps + 1e-9;
    speed_ceiling_hits += s.v_mps > t.max_speed_mps - 1e-9;
    gamma_hits += std::fabs(s.gamma_rad) > t.max_gamma_rad - 1e-9;
    wraps += std::fabs(s.psi_rad - psi_before) > kPi;
  }
  // The run must actually have pushed against the limits, or it proves nothing.
  EXPECT_GT(speed_floor_hits, 0);
  EXPECT_GT(speed_ceiling_hits, 0);
  EXPECT_GT(gamma_hits, 0);
  EXPECT_GT(wraps, 0);
}

// The default UAV type and a slower, flatter one, so batched kernels see mixed limits.
void TwoTestTypes(UavType types[2]) {
  types[0] = UavType{};
  types[1].min_speed_mps = 30;
  types[1].max_speed_mps = 70;
  types[1].max_gamma_rad = 0.4;
}

// Every kernel this CPU runs: scalar, auto, and AVX where available.
std::vector<StepKernel> KernelsToCompare() {
  std::vector<StepKernel> kernels = {StepKernel::kScalar, StepKernel::kAuto};
  if (StepKernelAvailable(StepKernel::kAvx)) kernels.push_back(StepKernel::kAvx);
  if (StepKernelAvailable(StepKernel::kAvx512)) kernels.push_back(StepKernel::kAvx512);
  return kernels;
}

TEST(DynamicsTest, StepCartesianSubstepsManyKernelsBitwiseEqualToRepeatedSteps) {
  // Every kernel for 1..64 UAVs of two types and 1..kMaxSubsteps substeps, from states that reach the speed
  // and flight-path limits: trajectory entry (s, k) bitwise equal to s + 1 StepCartesian calls on UAV k alone,
  // the start states untouched.
  UavType types[2];
  TwoTestTypes(types);
  const std::vector<StepKernel> kernels = KernelsToCompare();
  Rng rng(31);
  int clamped = 0, checked = 0;
  for (int n = 1; n <= kMaxBatch; n += (n < 17 ? 1 : 5)) {
    for (int n_sub = 1; n_sub <= kMaxSubsteps; n_sub += (n % 3 == 0 ? 1 : 3)) {
      std::vector<const UavType*> tp(n);
      std::vector<CartesianState> start(n);
      std::vector<const CartesianState*> sp(n);
      std::vector<PreparedControl> uc(n);
      std::vector<const PreparedControl*> up(n);
      for (int k = 0; k < n; ++k) {
        tp[k] = &types[k % 2];
        UavState s;
        s.x_m = rng.Uniform(-5000, 5000);
        s.y_m = rng.Uniform(-5000, 5000);
        s.z_m = rng.Uniform(100, 3000);
        s.v_mps = rng.Uniform(tp[k]->min_speed_mps, tp[k]->max_speed_mps);
        s.gamma_rad = rng.Uniform(-0.9, 0.9) * tp[k]->max_gamma_rad;
        s.psi_rad = rng.Uniform(-kPi, kPi);
        start[k] = ToCartesian(s);
        sp[k] = &start[k];
        uc[k] = Prepare(*tp[k], Control{rng.Uniform(-3, 3), rng.Uniform(-12, 12), rng.Uniform(-3.5, 3.5)});
        up[k] = &uc[k];
      }
      const std::vector<CartesianState> before = start;
      for (StepKernel kernel : kernels) {
        SubstepTrajectories traj;
        StepCartesianSubstepsMany(n, tp.data(), sp.data(), up.data(), 0.05, n_sub, &traj, kernel);
        for (int k = 0; k < n; ++k) {
          CartesianState ref = before[k];
          for (int s = 0; s < n_sub; ++s) {
            CartesianState raw = ref;
            StepCartesian(*tp[k], &ref, uc[k], 0.05);
            StepCartesianRaw(&raw, uc[k], 0.05);
            clamped += raw.v_W[0] != ref.v_W[0] || raw.v_W[2] != ref.v_W[2];
            const CartesianState got = traj.At(s, k);
            for (int i = 0; i < 3; ++i) {
              ASSERT_EQ(got.p_W[i], ref.p_W[i]) << StepKernelName(kernel) << " n " << n << " uav " << k << " substep " << s;
              ASSERT_EQ(got.v_W[i], ref.v_W[i]) << StepKernelName(kernel) << " n " << n << " uav " << k << " substep " << s;
            }
            ++checked;
          }
          for (int i = 0; i < 3; ++i) ASSERT_EQ(start[k].p_W[i], before[k].p_W[i]);
        }
      }
    }
  }
  EXPECT_GT(clamped, 100);
  EXPECT_GT(checked, 10000);
  // More than the trajectories hold is refused.
  SubstepTrajectories traj;
  EXPECT_THROW(StepCartesianSubstepsMany(0, nullptr, nullptr, nullptr, 0.05, kMaxSubsteps + 1, &traj), std::logic_error);
}

TEST(DynamicsTest, FromCartesianClampedManyBitwiseEqualPerUav) {
  // 1..64 UAVs of two types, velocities beyond the speed and flight-path limits on both sides, straight up
  // and down, zero horizontal and zero velocity: every kernel equals FromCartesianClamped on each UAV.
  UavType types[2];
  TwoTestTypes(types);
  const std::vector<StepKernel> kernels = KernelsToCompare();
  Rng rng(77);
  int clamped = 0;
  for (int n = 0; n <= 64; n += (n < 9 ? 1 : 11)) {
    std::vector<const UavType*> tp(n);
    std::vector<CartesianState> cs(n);
    std::vector<const CartesianState*> cp(n);
    std::vector<double> mu(n);
    for (int k = 0; k < n; ++k) {
      tp[k] = &types[k % 2];
      for (int i = 0; i < 3; ++i) {
        cs[k].p_W[i] = rng.Uniform(-5000, 5000);
        cs[k].v_W[i] = rng.Uniform(-90, 90);
      }
      if (k % 7 == 3) cs[k].v_W[0] = cs[k].v_W[1] = 0;         // vertical
      if (k % 11 == 5) cs[k].v_W[0] = cs[k].v_W[1] = cs[k].v_W[2] = 0;  // at rest
      if (k % 5 == 1) cs[k].v_W[1] = -0.0;
      mu[k] = rng.Uniform(-1, 1);
      cp[k] = &cs[k];
    }
    for (StepKernel kernel : kernels) {
      std::vector<UavState> got(n);
      std::vector<UavState*> gp(n);
      for (int k = 0; k < n; ++k) gp[k] = &got[k];
      FromCartesianClampedMany(n, tp.data(), cp.data(), mu.data(), gp.data(), kernel);
      for (int k = 0; k < n; ++k) {
        const UavState want = FromCartesianClamped(*tp[k], cs[k], mu[k]);
        const UavState raw = FromCartesian(cs[k], mu[k]);
        clamped += raw.v_mps != want.v_mps || raw.gamma_rad != want.gamma_rad;
        EXPECT_EQ(std::memcmp(&got[k], &want, sizeof want), 0) << "n " << n << " uav " << k;
      }
    }
  }
  EXPECT_GT(clamped, 100);  // the clamps were exercised
}

TEST(DynamicsTest, PrepareAndConvertManyBitwiseEqualPerUav) {
  // 0..64 UAVs of two types, controls beyond every limit: each prepared control and Cartesian state equals
  // Prepare and ToCartesian on that UAV alone, for every kernel.
  UavType types[2];
  TwoTestTypes(types);
  Rng rng(5);
  for (int n = 0; n <= 64; n += (n < 10 ? 1 : 9)) {
    std::vector<const UavType*> tp(n);
    std::vector<UavState> st(n);
    std::vector<const UavState*> sp(n);
    std::vector<Control> u(n);
    std::vector<double> sin_max(n);
    for (int k = 0; k < n; ++k) {
      tp[k] = &types[k % 2];
      st[k].x_m = rng.Uniform(-5000, 5000), st[k].y_m = rng.Uniform(-5000, 5000), st[k].z_m = rng.Uniform(0, 3000);
      st[k].v_mps = rng.Uniform(30, 90);
      st[k].gamma_rad = rng.Uniform(-0.6, 0.6);
      st[k].psi_rad = k % 9 == 4 ? kPi : rng.Uniform(-kPi, kPi);
      sp[k] = &st[k];
      u[k] = Control{rng.Uniform(-3, 3), rng.Uniform(-12, 12), rng.Uniform(-3.5, 3.5)};
      sin_max[k] = std::sin(tp[k]->max_gamma_rad);
    }
    for (StepKernel kernel : KernelsToCompare()) {
      std::vector<CartesianState> cart(n);
      std::vector<PreparedControl> prep(n);
      std::vector<CartesianState*> cp(n);
      std::vector<PreparedControl*> pp(n);
      for (int k = 0; k < n; ++k) cp[k] = &cart[k], pp[k] = &prep[k];
      PrepareAndConvertMany(n, tp.data(), sp.data(), u.data(), sin_max.data(), cp.data(), pp.data(), kernel);
      for (int k = 0; k < n; ++k) {
        const CartesianState want_c = ToCartesian(st[k]);
        const PreparedControl want_p = Prepare(*tp[k], u[k]);
        EXPECT_EQ(std::memcmp(&cart[k], &want_c, sizeof want_c), 0) << "n " << n << " uav " << k;
        EXPECT_EQ(std::memcmp(&prep[k], &want_p, sizeof want_p), 0) << "n " << n << " uav " << k;
      }
    }
  }
}

TEST(DynamicsTest, ClampControlClampsEveryComponent) {
  UavType t;
  const Control hi = ClampControl(t, Control{5.0, 50.0, 3.0});
  EXPECT_EQ(hi.nx, t.max_nx);
  EXPECT_EQ(hi.nz, t.max_nz);
  EXPECT_EQ(hi.mu_rad, t.max_bank_rad);
  const Control lo = ClampControl(t, Control{-5.0, -50.0, -3.0});
  EXPECT_EQ(lo.nx, t.min_nx);
  EXPECT_EQ(lo.nz, -0.5 * t.max_nz);
  EXPECT_EQ(lo.mu_rad, -t.max_bank_rad);
  const Control in = ClampControl(t, Control{0.2, 1.5, -0.4});
  EXPECT_EQ(in.nx, 0.2);
  EXPECT_EQ(in.nz, 1.5);
  EXPECT_EQ(in.mu_rad, -0.4);
  // Step() applies the clamp: an over-banked command ends at the bank limit.
  UavState s;
  s.z_m = 1000;
  EXPECT_EQ(Step(t, s, Control{0, 1, 3.0}, 0.05).mu_rad, t.max_bank_rad);
}

TEST(DynamicsTest, IsFiniteDetectsNanAndInfInEveryField) {
  UavState s;
  EXPECT_TRUE(IsFinite(s));
  double UavState::*fields[] = {&UavState::x_m,       &UavState::y_m,     &UavState::z_m, &UavState::v_mps,
                                &UavState::gamma_rad, &UavState::psi_rad, &UavState::mu_rad};
  for (auto f : fields) {
    UavState bad;
    bad.*f = std::numeric_limits<double>::quiet_NaN();
    EXPECT_FALSE(IsFinite(bad));
    bad.*f = std::numeric_limits<double>::infinity();
    EXPECT_FALSE(IsFinite(bad));
  }
}

TEST(DynamicsTest, WrapPiMapsIntoHalfOpenInterval) {
  EXPECT_EQ(WrapPi(0.5), 0.5);
  EXPECT_EQ(WrapPi(-0.5), -0.5);
  EXPECT_EQ(WrapPi(kPi), kPi);
  EXPECT_EQ(WrapPi(-kPi), kPi);
  EXPECT_NEAR(WrapPi(2 * kPi + 0.5), 0.5, 1e-12);
  EXPECT_NEAR(WrapPi(-2 * kPi - 0.5), -0.5, 1e-12);
  EXPECT_NEAR(WrapPi(kPi + 0.1), -kPi + 0.1, 1e-12);
  EXPECT_NEAR(WrapPi(-kPi - 0.1), kPi - 0.1, 1e-12);
  EXPECT_NEAR(WrapPi(101 * kPi + 0.25), -kPi + 0.25, 1e-9);
  Rng rng(3);
  for (int k = 0; k < 10000; ++k) {
    const double a = rng.Uniform(-50, 50);
    const double w = WrapPi(a);
    ASSERT_GT(w, -kPi);
    ASSERT_LE(w, kPi);
    ASSERT_NEAR(std::cos(w), std::cos(a), 1e-12);
    ASSERT_NEAR(std::sin(w), std::sin(a), 1e-12);
  }
}

TEST(DynamicsTest, IsValidRejectsInconsistentTypes) {
  std::string err;
  UavType t;
  EXPECT_TRUE(IsValid(t, &err)) << err;
  t.max_speed_mps = t.min_speed_mps - 1;
  EXPECT_FALSE(IsValid(t, &err));
  EXPECT_NE(err.find("max_speed_mps"), std::string::npos) << err;
  EXPECT_NE(err.find("must be > min_speed_mps"), std::string::npos) << err;
  t = UavType{};
  t.max_nz = 0.5;
  EXPECT_FALSE(IsValid(t, &err));
  EXPECT_NE(err.find("max_nz"), std::string::npos) << err;
}

}  // namespace
}  // namespace uavpursuit::sim
