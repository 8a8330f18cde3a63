// Autopilot: turns a commanded flight direction and speed into overload controls (n_x, n_z, mu), within the
// UAV type's limits and roll-rate limit. Shared by the heuristic pursuers, the learners' action mapping and
// the evaders, so every UAV flies with the same control law (docs/design.md "Autopilot").
#pragma once

#include "uavpursuit/sim/dynamics.h"

namespace uavpursuit::sim {

struct AutopilotGains {
  double turn_gain_ps = 1.5;   ///< commanded turn rate per rad of direction error (1/s)
  double speed_gain_ps = 0.5;  ///< speed-hold gain (1/s)
};

/// What one UAV asks the autopilot for: unit direction (world frame), speed to hold, normal-overload cap.
struct AutopilotCommand {
  double dx = 1, dy = 0, dz = 0;
  double speed_mps = 0;
  double max_nz = 0;  ///< caps the normal overload (the type's max_nz applies as well)
};

/// Control that turns the velocity toward unit direction (dx, dy, dz) (world frame) and holds `speed_mps`.
/// `max_nz` caps the normal overload (<= type.max_nz); `dt_decision_s` sets the roll-rate limit window.
Control Autopilot(const UavType& type, const AutopilotGains& gains, const UavState& s, double dx, double dy,
                  double dz, double speed_mps, double max_nz, double dt_decision_s);

/// Autopilot for n <= kAutopilotMaxBatch UAVs at once: out[k] is bitwise equal to
/// Autopilot(*types[k], gains, *states[k], cmds[k]...). The arctangents of all UAVs are computed together,
/// 4 per AVX register where the CPU has AVX (`kernel` as for the other batched calls, sim/dynamics.h; tests force each).
constexpr int kAutopilotMaxBatch = kMaxBatch;
void AutopilotMany(int n, const UavType* const* types, const AutopilotGains& gains, const UavState* const* states,
                   const AutopilotCommand* cmds, double dt_decision_s, Control* out,
                   StepKernel kernel = StepKernel::kAuto);

/// FastAtan2(y[i], x[i]) for i < n (bitwise equal to the scalar function, vectorised as AutopilotMany).
void FastAtan2Many(int n, const double* y, const double* x, double* out, StepKernel kernel = StepKernel::kAuto);

/// FastSinCos(a[i], &s[i], &c[i]) for i < n (bitwise equal to the scalar function, vectorised as above).
void FastSinCosMany(int n, const double* a, double* s, double* c, StepKernel kernel = StepKernel::kAuto);

/// Unit direction from a heading offset (rad, relative to the current heading) and flight-path angle (rad).
void DirectionFromHeadingOffset(const UavState& s, double dpsi_rad, double gamma_rad, double* dx, double* dy,
                                double* dz);
/// DirectionFromHeadingOffset for n <= kAutopilotMaxBatch UAVs into cmds[k].dx/dy/dz (the other fields
/// untouched), bitwise equal; the sines and cosines share SIMD registers (FastSinCosMany).
void DirectionFromHeadingOffsetMany(int n, const UavState* const* states, const double* dpsi_rad,
                                    const double* gamma_rad, AutopilotCommand* cmds,
                                    StepKernel kernel = StepKernel::kAuto);

}  // namespace uavpursuit::sim
