// Deterministic elementary functions for the simulator's hot paths (independent of the libm version).
#pragma once

#include <cmath>

namespace uavpursuit::sim {

// sin and cos of any finite angle: Cody-Waite reduction by pi/2 to |r| <= pi/4, then Taylor polynomials to
// r^17 / r^16 (truncation < 5e-17). Deterministic across libm versions and ~5x cheaper than libm's sincos here.
inline void FastSinCos(double a, double* s, double* c) {
  if (!(a > -1e6 && a < 1e6)) {  // huge or non-finite: libm (the caller's finite check catches NaN)
    *s = std::sin(a);
    *c = std::cos(a);
    return;
  }
  constexpr double kTwoOverPi = 0.63661977236758134308;
  constexpr double kPiOver2Hi = 1.5707963267948966;     // pi/2 rounded to double
  constexpr double kPiOver2Lo = 6.123233995736766e-17;  // pi/2 - kPiOver2Hi
  const double q = a * kTwoOverPi;
  const long k = static_cast<long>(q >= 0 ? q + 0.5 : q - 0.5);
  const double kd = static_cast<double>(k);
  const double r = (a - kd * kPiOver2Hi) - kd * kPiOver2Lo;
  const double r2 = r * r;
  // sin r = r (1 - r2/3! + r2^2/5! - ...), cos r = 1 - r2/2! + r2^2/4! - ...
  const double sr =
      r * (1.0 + r2 * (-1.6666666666666666e-01 + r2 * (8.3333333333333332e-03 + r2 * (-1.9841269841269841e-04 +
           r2 * (2.7557319223985893e-06 + r2 * (-2.5052108385441720e-08 + r2 * (1.6059043836821613e-10 +
           r2 * (-7.6471637318198164e-13 + r2 * 2.8114572543455206e-15))))))));
  const double cr =
      1.0 + r2 * (-0.5 + r2 * (4.1666666666666664e-02 + r2 * (-1.3888888888888889e-03 + r2 * (2.4801587301587302e-05 +
            r2 * (-2.7557319223985888e-07 + r2 * (2.0876756987868100e-09 + r2 * (-1.1470745597729725e-11 +
            r2 * 4.7794773323873853e-14)))))));
  switch (k & 3) {
    case 0: *s = sr; *c = cr; break;
    case 1: *s = cr; *c = -sr; break;
    case 2: *s = -sr; *c = -cr; break;
    default: *s = -cr; *c = sr; break;
  }
}

/// atan2(y, x) in (-pi, pi]: octant reduction to t = min/max in [0, 1], one argument halving
/// (atan t = 2 atan(t / (1 + sqrt(1 + t^2))), |t'| <= tan(pi/8)), a second halving to |t''| <= tan(pi/16), then
/// the Taylor series through t^25 (truncation < 2e-20). Deterministic, about 3x cheaper than libm here.
inline double FastAtan2(double y, double x) {
  if (!(std::isfinite(x) && std::isfinite(y))) return std::atan2(y, x);
  const double ax = std::fabs(x), ay = std::fabs(y);
  if (ax == 0 && ay == 0) return std::atan2(y, x);  // signed zeros as libm
  const bool swap = ay > ax;
  const double t = swap ? ax / ay : ay / ax;  // in [0, 1]
  const double t1 = t / (1.0 + std::sqrt(1.0 + t * t));
  const double t2 = t1 / (1.0 + std::sqrt(1.0 + t1 * t1));
  const double u = t2 * t2;
  const double series =
      t2 * (1.0 + u * (-1.0 / 3 + u * (1.0 / 5 + u * (-1.0 / 7 + u * (1.0 / 9 + u * (-1.0 / 11 + u * (1.0 / 13 +
      u * (-1.0 / 15 + u * (1.0 / 17 + u * (-1.0 / 19 + u * (1.0 / 21 + u * (-1.0 / 23 + u * (1.0 / 25)))))))))))));
  double a = 4.0 * series;  // atan(t) in [0, pi/4]
  constexpr double kPi = 3.14159265358979323846, kHalfPi = 1.57079632679489661923;
  if (swap) a = kHalfPi - a;
  if (x < 0) a = kPi - a;
  return y < 0 ? -a : a;
}

}  // namespace uavpursuit::sim
