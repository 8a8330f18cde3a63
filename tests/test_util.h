// Helpers shared by the test files of every folder: a fresh scratch directory, the shipped scenarios.
#pragma once

#include <unistd.h>

#include <filesystem>
#include <string>

#include "uavpursuit/env/scenario.h"

namespace uavpursuit::test {

/// An empty directory <tmp>/uavp_<name>_<pid>, removed first if it exists (the pid keeps ctest's parallel
/// processes apart; calls with the same name in one process get the same, emptied, directory).
inline std::string FreshTempDir(const std::string& name) {
  const std::filesystem::path d =
      std::filesystem::temp_directory_path() / ("uavp_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d.string();
}

/// scenarios/<name>.yaml of the source tree (e.g. "3v1_fan", "teams/4v1_fan").
inline env::Scenario ShippedScenario(const std::string& name) {
  return env::LoadScenario(std::string(UAVP_SOURCE_DIR) + "/scenarios/" + name + ".yaml");
}

}  // namespace uavpursuit::test
