// 3-DOF point-mass fixed-wing flight model driven by overloads (docs/design.md "Flight model").
// World frame W: x east, y north, z up (m). Heading psi from +x toward +y (rad); flight-path angle gamma
// positive climbing (rad). Parameters are const (UavType); state is a plain copyable value (UavState);
// Step() is a pure function.
#pragma once

#include <cmath>
#include <string>

namespace uavpursuit::sim {

inline constexpr double kGravity_mps2 = 9.80665;

/// Performance limits of one UAV type (pursuer or evader), all SI.
struct UavType {
  double min_speed_mps = 40.0;     ///< stall-margin speed floor (m/s)
  double max_speed_mps = 90.0;     ///< speed ceiling (m/s)
  double min_nx = -0.5;            ///< tangential overload floor (g), negative = braking
  double max_nx = 1.0;             ///< tangential overload ceiling (g)
  double max_nz = 5.0;             ///< normal overload ceiling (g); floor is -max_nz/2 (not used by autopilot)
  double max_bank_rad = 1.3;       ///< |bank angle| limit mu (rad)
  double max_gamma_rad = 0.6;      ///< |flight-path angle| limit (rad)
  double max_bank_rate_rps = 3.0;  ///< roll-rate limit applied by the autopilot (rad/s)

};

/// Kinematic state of one UAV.
struct UavState {
  double x_m = 0, y_m = 0, z_m = 0;  ///< position p_W (m)
  double v_mps = 60;                  ///< airspeed (m/s)
  double gamma_rad = 0;               ///< flight-path angle (rad)
  double psi_rad = 0;                 ///< heading (rad), wrapped to (-pi, pi]
  double mu_rad = 0;                  ///< current bank angle (rad); rate-limited by the autopilot
};

/// Overload controls, clamped to the UavType's limits by Step().
struct Control {
  double nx = 0;      ///< tangential overload (g)
  double nz = 1;      ///< normal overload (g)
  double mu_rad = 0;  ///< bank angle (rad)
};

/// Clamps a control to the type's limits (n_x, n_z, |mu|).
Control ClampControl(const UavType& type, const Control& u);

/// One RK4 step of dt_s with the (clamped) control held constant; afterwards speed and flight-path angle
/// are clamped to their limits and heading is wrapped. The control's bank angle becomes the state's bank.
UavState Step(const UavType& type, const UavState& s, const Control& u, double dt_s);

/// A clamped control with its bank-angle trigonometry precomputed (held over a decision's substeps).
struct PreparedControl {
  double nx = 0;
  double nz_cos_mu = 1;
  double nz_sin_mu = 0;
  double mu_rad = 0;
  double sin_max_gamma = 1;  ///< sin of the type's flight-path-angle limit (for the Cartesian clamp)
};

/// Clamps `u` and precomputes n_z cos(mu), n_z sin(mu).
PreparedControl Prepare(const UavType& type, const Control& u);
/// The same with sin(type.max_gamma_rad) given (callers preparing many controls of one type compute it once).
PreparedControl Prepare(const UavType& type, const Control& u, double sin_max_gamma);

/// Step() with a prepared control (the env's hot path: one Prepare per decision, Step per substep).
UavState Step(const UavType& type, const UavState& s, const PreparedControl& u, double dt_s);

/// Integrator form of the state: position and velocity in the world frame. The env integrates in this form
/// over a decision's substeps (no trigonometry per substep) and converts back once per decision.
struct CartesianState {
  double p_W[3];  ///< position (m)
  double v_W[3];  ///< velocity (m/s)
};
CartesianState ToCartesian(const UavState& s);
/// Back to (position, v, gamma, psi) with the given bank angle.
UavState FromCartesian(const CartesianState& c, double mu_rad);
/// FromCartesian with speed and flight-path angle clamped exactly to the type's limits.
UavState FromCartesianClamped(const UavType& type, const CartesianState& c, double mu_rad);
/// One RK4 step of dt_s in Cartesian form, then the speed and flight-path-angle limits.
void StepCartesian(const UavType& type, CartesianState* c, const PreparedControl& u, double dt_s);
/// Which kernel the batched calls (`...Many`) run: kAuto picks the AVX-512 one (eight UAVs per register) when
/// the CPU has AVX-512F, else the AVX one (four) when it has AVX, else the scalar one; the others force one (tests
/// compare them; a forced kernel requires StepKernelAvailable). Every kernel gives the same bits.
enum class StepKernel { kAuto, kScalar, kAvx, kAvx512 };
/// The most UAVs one batched call (`...Many`) takes; callers batching several envs cut their groups here.
inline constexpr int kMaxBatch = 64;
/// ToCartesian and Prepare for n <= kMaxBatch UAVs at once (the env's start of a decision): *out_cart[k] and
/// *out_prep[k] bitwise equal to ToCartesian(*states[k]) and Prepare(*types[k], controls[k],
/// sin_max_gamma[k]); the 3n sines and cosines share SIMD registers (FastSinCosMany).
void PrepareAndConvertMany(int n, const UavType* const* types, const UavState* const* states,
                           const Control* controls, const double* sin_max_gamma, CartesianState* const* out_cart,
                           PreparedControl* const* out_prep, StepKernel kernel = StepKernel::kAuto);
bool StepKernelAvailable(StepKernel kernel);
/// The kernel a batched call runs for `requested`: kAuto becomes the widest this CPU has; a forced kernel the
/// CPU cannot run is a programming error (checked).
StepKernel ChosenKernel(StepKernel requested);
/// "scalar", "AVX (4 lanes)", "AVX-512 (8 lanes)"; for kAuto, the chosen one's name.
const char* StepKernelName(StepKernel kernel);
/// The most substeps one StepCartesianSubstepsMany call integrates (callers run longer decisions in chunks).
inline constexpr int kMaxSubsteps = 8;
/// The trajectories of one StepCartesianSubstepsMany call, structure of arrays: p[s][i][k] and v[s][i][k] are
/// component i of UAV k's position and velocity after substep s + 1 (the kernels store whole vectors).
struct SubstepTrajectories {
  alignas(64) double p[kMaxSubsteps][3][kMaxBatch];
  alignas(64) double v[kMaxSubsteps][3][kMaxBatch];
  CartesianState At(int s, int k) const {
    return CartesianState{{p[s][0][k], p[s][1][k], p[s][2][k]}, {v[s][0][k], v[s][1][k], v[s][2][k]}};
  }
};
/// `n_sub` <= kMaxSubsteps consecutive StepCartesian substeps of n <= kMaxBatch UAVs at once, each UAV held in
/// registers from the first substep to the last: out->At(s, k) is UAV k's state after substep s + 1, bitwise
/// equal to s + 1 StepCartesian calls from *start[k] (every kernel); *start[k] is only read. The UAVs are
/// independent over a decision's substeps (each flies its held control), so a caller can apply its
/// per-substep rules afterwards on the trajectory (PursuitEnv::FinishSubsteps).
void StepCartesianSubstepsMany(int n, const UavType* const* types, const CartesianState* const* start,
                               const PreparedControl* const* controls, double dt_s, int n_sub,
                               SubstepTrajectories* out, StepKernel kernel = StepKernel::kAuto);
/// FromCartesianClamped for n UAVs at once (n <= kMaxBatch): out[k] bitwise equal to
/// FromCartesianClamped(*types[k], *states[k], mu_rad[k]); the 2n arctangents share AVX registers
/// (FastAtan2Many; `kernel` as above).
void FromCartesianClampedMany(int n, const UavType* const* types, const CartesianState* const* states,
                              const double* mu_rad, UavState* const* out, StepKernel kernel = StepKernel::kAuto);
/// One RK4 step without limits (convergence tests).
void StepCartesianRaw(CartesianState* c, const PreparedControl& u, double dt_s);
/// True if every component is finite (inline: the env checks every UAV after every substep).
inline bool IsFinite(const CartesianState& c) {
  // 0 * x is NaN exactly when x is NaN or infinite, so one test covers all components.
  return std::isfinite(0.0 * c.p_W[0] + 0.0 * c.p_W[1] + 0.0 * c.p_W[2] + 0.0 * c.v_W[0] + 0.0 * c.v_W[1] +
                       0.0 * c.v_W[2]);
}

/// One explicit-Euler step (used only by the integrator-order test).
UavState StepEuler(const UavType& type, const UavState& s, const Control& u, double dt_s);

/// Unclamped RK4 step (for convergence-order tests: limits would mask the truncation error).
UavState StepRk4Raw(const UavState& s, const Control& u, double dt_s);

/// True if every field is finite.
bool IsFinite(const UavState& s);

/// Checks the type's limits are consistent; on failure writes "<key>: <rule>" into *error.
bool IsValid(const UavType& t, std::string* error);

/// Wraps an angle to (-pi, pi].
double WrapPi(double a_rad);

}  // namespace uavpursuit::sim
