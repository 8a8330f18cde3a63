#include "uavpursuit/env/reward.h"

#include <cmath>

#include "uavpursuit/common/error.h"
#include "uavpursuit/config/yaml_reader.h"

namespace uavpursuit::env {

bool RewardConfig::IsValid(std::string* error) const {
  const std::pair<const char*, double> nonneg[] = {
      {"approach", approach}, {"encircle", encircle}, {"approach_close", approach_close},
      {"capture_team", capture_team}, {"capture_own", capture_own}, {"success", success},
      {"collision", collision}, {"crash", crash}, {"time", time}, {"proximity", proximity},
      {"vertical", vertical}};
  for (const auto& [k, v] : nonneg) {
    if (!(v >= 0 && std::isfinite(v))) {
      if (error) *error = std::string(k) + " = " + config::Fmt(v) + ": must be finite and >= 0 (penalties are given as magnitudes)";
      return false;
    }
  }
  if (!(encircle_range_m > 0)) {
    if (error) *error = "encircle_range_m = " + config::Fmt(encircle_range_m) + ": must be > 0";
    return false;
  }
  if (!(proximity_range_m > 0)) {
    if (error) *error = "proximity_range_m = " + config::Fmt(proximity_range_m) + ": must be > 0";
    return false;
  }
  return true;
}

RewardConfig ReadRewardConfig(const config::MapReader& m) {
  RewardConfig r;
  r.approach = m.Double("approach", r.approach);
  r.encircle = m.Double("encircle", r.encircle);
  r.approach_close = m.Double("approach_close", r.approach_close);
  r.encircle_range_m = m.Double("encircle_range_m", r.encircle_range_m);
  r.encircle_shaping = m.Enum("encircle_shaping", {"level", "potential"}, "level") == "potential"
                           ? EncircleShaping::kPotential
                           : EncircleShaping::kLevel;
  r.closing = m.Enum("closing", {"nearest", "same_target"}, "nearest") == "same_target" ? ClosingTarget::kSameTarget
                                                                                     : ClosingTarget::kNearest;
  r.capture_team = m.Double("capture_team", r.capture_team);
  r.capture_own = m.Double("capture_own", r.capture_own);
  r.success = m.Double("success", r.success);
  r.collision = m.Double("collision", r.collision);
  r.crash = m.Double("crash", r.crash);
  r.time = m.Double("time", r.time);
  r.proximity = m.Double("proximity", r.proximity);
  r.proximity_range_m = m.Double("proximity_range_m", r.proximity_range_m);
  r.vertical = m.Double("vertical", r.vertical);
  m.CheckNoUnknownKeys();
  std::string err;
  if (!r.IsValid(&err)) throw InputError(m.file() + ": " + m.KeyPath("") + err);
  return r;
}

}  // namespace uavpursuit::env
