// The pursuit env's action and observation layout: the one definition that the env (Observe, BeginStep), the
// networks (nn/) and the learners (rl/) index by. Header-only and dependency-free so that any layer may use it.
//
// Observation of one pursuer i, D = ObservationDim(N, M) floats (N pursuers, M evaders; 3v1: 36, 5v2: 63):
//
//   offset                      block                              features
//   0                           own                                kOwnFeatures (9)
//   EvaderOffset(j)             evader j, j = 0..M-1               kEvaderFeatures (9), relative block
//   MateOffset(M, MateSlot(i,k))  teammate k != i, in index order  kMateFeatures (9), relative block
//
// The first LocalObservationDim(M) = own + evader features do not depend on N: the BRNN actor's per-agent input
// (it learns of teammates through its communication layer, the critics read all D).
//
// Own block (pursuer i; A = arena_half_width_m, H = arena_ceiling_m - altitude_floor_m, v_max and gamma_max of
// the pursuer type, T = time_limit_s):
//   kOwnX        x / A                     kOwnCosPsi   cos(psi)
//   kOwnY        y / A                     kOwnSinPsi   sin(psi)
//   kOwnAltitude (z - altitude_floor) / H  kOwnAlive    1 while active, else 0
//   kOwnSpeed    v / v_max                 kOwnTime     t / T
//   kOwnGamma    gamma / gamma_max
// A pursuer that is no longer active observes zeros everywhere except kOwnTime.
//
// Relative block (the same layout for an evader and for a teammate): UAV k seen from pursuer i in i's heading
// frame (x forward-horizontal along psi_i, y left, z up); r = p_k - p_i, d = |r|, w = v_k - v_i (world frame):
//   kRelLosX, kRelLosY, kRelLosZ     r / d in the heading frame (0 when d <= 1e-9 m)
//   kRelDistance                     d / (2 * init.distance_m.max)
//   kRelProximity                    exp(-d / s): evader s = 10 * capture_radius_m,
//                                    teammate s = 20 * max(collision_radius_m, 5 m)
//   kRelVelX, kRelVelY, kRelVelZ     w in the heading frame / v_max
//   kRelPresent                      1 (the block of a captured, crashed or collided UAV is all zeros)
#pragma once

namespace uavpursuit::env {

// ---- Action (per pursuer, every component in [-1, 1]; clamped by the env) ----

/// Heading offset from the current heading: a * kMaxHeadingOffset_rad.
inline constexpr int kActionHeadingOffset = 0;
/// Flight-path angle: a * gamma_max of the pursuer type.
inline constexpr int kActionFlightPathAngle = 1;
/// Speed: min_speed + (a + 1) / 2 * (max_speed - min_speed) of the pursuer type.
inline constexpr int kActionSpeed = 2;
/// Number of action components per pursuer.
inline constexpr int kActionDim = 3;
/// Heading offset at |a0| = 1 (rad): the autopilot turns at its limit beyond about this error.
inline constexpr double kMaxHeadingOffset_rad = 1.5707963267948966;

// ---- Observation: own block ----

inline constexpr int kOwnX = 0;         ///< x / A
inline constexpr int kOwnY = 1;         ///< y / A
inline constexpr int kOwnAltitude = 2;  ///< (z - floor) / (ceiling - floor)
inline constexpr int kOwnSpeed = 3;     ///< v / v_max
inline constexpr int kOwnGamma = 4;     ///< gamma / gamma_max
inline constexpr int kOwnCosPsi = 5;    ///< cos(psi)
inline constexpr int kOwnSinPsi = 6;    ///< sin(psi)
inline constexpr int kOwnAlive = 7;     ///< 1 while the pursuer is active
inline constexpr int kOwnTime = 8;      ///< t / time_limit (also written for a lost pursuer)
inline constexpr int kOwnFeatures = 9;

// ---- Observation: relative block (evaders and teammates) ----

inline constexpr int kRelLosX = 0;       ///< line of sight, heading-frame x (forward)
inline constexpr int kRelLosY = 1;       ///< line of sight, heading-frame y (left)
inline constexpr int kRelLosZ = 2;       ///< line of sight, z (up)
inline constexpr int kRelDistance = 3;   ///< d / (2 * max initial distance)
inline constexpr int kRelProximity = 4;  ///< exp(-d / proximity scale)
inline constexpr int kRelVelX = 5;       ///< relative velocity / v_max, heading-frame x
inline constexpr int kRelVelY = 6;       ///< relative velocity / v_max, heading-frame y
inline constexpr int kRelVelZ = 7;       ///< relative velocity / v_max, z
inline constexpr int kRelPresent = 8;    ///< 1 while the UAV is active
inline constexpr int kRelFeatures = 9;
inline constexpr int kEvaderFeatures = kRelFeatures;
inline constexpr int kMateFeatures = kRelFeatures;

// ---- Observation: block offsets ----

/// Features a pursuer sees without its teammates (own + evaders): the BRNN actor's per-agent input.
constexpr int LocalObservationDim(int num_evaders) { return kOwnFeatures + kEvaderFeatures * num_evaders; }
/// Floats per pursuer observation.
constexpr int ObservationDim(int num_pursuers, int num_evaders) {
  return LocalObservationDim(num_evaders) + kMateFeatures * (num_pursuers - 1);
}
/// Offset of evader j's block.
constexpr int EvaderOffset(int evader) { return kOwnFeatures + kEvaderFeatures * evader; }
/// Slot of teammate `sender` in pursuer `receiver`'s observation (index order, the receiver skipped).
constexpr int MateSlot(int receiver, int sender) { return sender < receiver ? sender : sender - 1; }
/// Offset of the teammate block in `slot` (see MateSlot).
constexpr int MateOffset(int num_evaders, int slot) { return LocalObservationDim(num_evaders) + kMateFeatures * slot; }

static_assert(ObservationDim(3, 1) == 36 && ObservationDim(5, 2) == 63, "docs/design.md 'Observation'");
static_assert(MateOffset(2, MateSlot(0, 4)) + kMateFeatures == ObservationDim(5, 2), "last block ends at D");

}  // namespace uavpursuit::env
