// Helpers shared by the rule tests (tests/policy/*_test.cc): UAV states placed by hand, shipped scenarios.
#pragma once

#include <string>

#include "uavpursuit/env/scenario.h"
#include "uavpursuit/sim/dynamics.h"

namespace uavpursuit::policy::test {

inline constexpr double kPi = 3.14159265358979323846;

/// A UAV at (x, y, z) m, heading psi rad, speed v m/s, level.
inline sim::UavState UavAt(double x, double y, double z, double psi, double v) {
  sim::UavState s;
  s.x_m = x;
  s.y_m = y;
  s.z_m = z;
  s.psi_rad = psi;
  s.v_mps = v;
  return s;
}

/// scenarios/<name>.yaml of the source tree.
inline env::Scenario LoadShipped(const std::string& name) {
  return env::LoadScenario(std::string(UAVP_SOURCE_DIR) + "/scenarios/" + name + ".yaml");
}

}  // namespace uavpursuit::policy::test
