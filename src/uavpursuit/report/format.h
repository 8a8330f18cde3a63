// Number formatting shared by the markdown reports (study report, demo report).
#pragma once

#include <cmath>
#include <cstdio>
#include <string>

namespace uavpursuit::report {

/// `v` with `prec` decimals, "n/a" if it is not finite.
inline std::string F(double v, int prec = 1) {
  if (!std::isfinite(v)) return "n/a";
  char b[32];
  std::snprintf(b, sizeof b, "%.*f", prec, v);
  return b;
}

/// A p-value: 4 decimals, scientific below 1e-4, "< 1e-300" below double range (the normal tail of e.g. a
/// Mann-Whitney z > 37 underflows to 0, which is not the p-value).
inline std::string P(double p) {
  if (!std::isfinite(p)) return "n/a";
  if (p < 1e-300) return "< 1e-300";
  char b[32];
  if (p < 1e-4) std::snprintf(b, sizeof b, "%.1e", p);
  else std::snprintf(b, sizeof b, "%.4f", p);
  return b;
}

}  // namespace uavpursuit::report
