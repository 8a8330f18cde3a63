// Every shipped experiment config (configs/*.yaml and configs/archive/*.yaml) resolves to the experiment
// recorded in tests/study/data/configs_resolved/<name>.resolved.yaml: ExperimentConfig::Resolved() plus what
// it leaves out (title, reference, parallel_runs, scenario files). The fixtures were written by the code before
// configs/archive/ (2323ce5), from the configs as they were then, so the archived configs -- rewritten with
// extends: -- still reproduce their documented numbers. A fixture changes only with its config, on purpose.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <set>
#include <sstream>
#include <string>

#include "uavpursuit/common/atomic_file.h"
#include "uavpursuit/common/error.h"
#include "uavpursuit/policy/registry.h"
#include "uavpursuit/study/experiment.h"

namespace uavpursuit::study {
namespace {

namespace fs = std::filesystem;

// The fixture text of a loaded config.
std::string Describe(const ExperimentConfig& c) {
  const fs::path src(UAVP_SOURCE_DIR);
  std::ostringstream os;
  os << c.Resolved() << "# not in Resolved()\ntitle: \"" << c.title << "\"\nreference: " << c.reference
     << "\nparallel_runs: " << c.parallel_runs << "\nscenario_files:\n";
  for (const auto& s : c.scenarios)
    os << "  - " << fs::absolute(s.file).lexically_normal().lexically_relative(src).string() << "\n";
  return os.str();
}

TEST(ExperimentConfigFixtureTest, EveryShippedConfigResolvesAsRecorded) {
  const fs::path src(UAVP_SOURCE_DIR);
  const fs::path fixtures = src / "tests/study/data/configs_resolved";
  std::set<std::string> seen;
  for (const char* dir : {"configs", "configs/archive"}) {
    for (const auto& entry : fs::directory_iterator(src / dir)) {
      const std::string name = entry.path().stem().string();
      // Training configs are named after their learned method (configs/brnn.yaml, configs/mappo.yaml, ...).
      const policy::MethodInfo* method = policy::MethodRegistry::Global().Find(name);
      if (entry.path().extension() != ".yaml" || (method != nullptr && method->learned != nullptr)) continue;
      if (name == "robustness") continue;  // `uavpursuit robustness` (robustness_config_test.cc)
      SCOPED_TRACE(entry.path().string());
      ASSERT_TRUE(seen.insert(name).second) << "two configs named " << name;
      const fs::path fixture = fixtures / (name + ".resolved.yaml");
      // A new config's fixture is written on purpose: UAVP_WRITE_NEW_FIXTURES=1 writes the missing ones (review it).
      if (!fs::exists(fixture) && std::getenv("UAVP_WRITE_NEW_FIXTURES") != nullptr)
        WriteFileAtomic(fixture.string(), Describe(LoadExperimentConfig(entry.path().string())));
      ASSERT_TRUE(fs::exists(fixture)) << "no fixture " << fixture
                                       << " (a new config needs one: UAVP_WRITE_NEW_FIXTURES=1 writes it)";
      try {
        EXPECT_EQ(Describe(LoadExperimentConfig(entry.path().string())), ReadFile(fixture.string()));
      } catch (const InputError& e) {
        ADD_FAILURE() << e.what();
      }
    }
  }
  // The top-level studies (paper, quick, time_to_policy, its _3v1 and _99 parts, hard, hard_ramp, hard_curriculum and its _4v1 part, transfer,
  // randomized, randomized_residual, ...) and the eleven archived ones, each with its fixture.
  EXPECT_EQ(seen.size(), 39u);
  for (const auto& f : fs::directory_iterator(fixtures)) {
    const std::string stem = f.path().filename().string();
    EXPECT_TRUE(seen.count(stem.substr(0, stem.find('.')))) << "fixture without a config: " << f.path();
  }
}

}  // namespace
}  // namespace uavpursuit::study
