// Every experiment config shipped in configs/ parses and validates (scenario files, algorithms, overrides), so
// a documented command never fails on a stale key; configs/paper.yaml keeps the study's shape.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "uavpursuit/common/error.h"
#include "uavpursuit/config/yaml_reader.h"
#include "uavpursuit/study/experiment.h"

namespace uavpursuit::study {
namespace {

namespace fs = std::filesystem;

TEST(ExperimentConfigTest, EveryShippedExperimentConfigLoads) {
  int experiments = 0;
  for (const auto& entry : fs::directory_iterator(fs::path(UAVP_SOURCE_DIR) / "configs")) {
    if (entry.path().extension() != ".yaml") continue;
    const config::MapReader root = config::LoadYamlFile(entry.path().string());
    if (!root.Has("scenarios")) continue;  // an algorithm config (brnn.yaml, maddpg.yaml)
    ++experiments;
    try {
      const ExperimentConfig c = LoadExperimentConfig(entry.path().string());
      EXPECT_FALSE(c.scenarios.empty()) << entry.path();
      EXPECT_FALSE(c.methods.empty()) << entry.path();
    } catch (const InputError& e) {
      ADD_FAILURE() << e.what();
    }
  }
  EXPECT_GE(experiments, 5);
}

TEST(ExperimentConfigTest, PaperConfigIsTheStudysShape) {
  const ExperimentConfig c = LoadExperimentConfig(std::string(UAVP_SOURCE_DIR) + "/configs/paper.yaml");
  ASSERT_EQ(c.scenarios.size(), 3u);
  EXPECT_EQ(c.scenarios[0].episodes, 30000);
  EXPECT_EQ(c.scenarios[1].episodes, 30000);
  EXPECT_EQ(c.scenarios[2].episodes, 50000);
  EXPECT_GE(c.seeds.size(), 5u);
  EXPECT_GE(c.eval_episodes, 1000);
  int learners = 0;
  for (const auto& m : c.methods) {
    if (m.algo == "heuristic") continue;
    ++learners;
    // Both learners share the reward and replay, so the table compares algorithms only.
    EXPECT_EQ(m.config.replay_capacity, c.methods[0].config.replay_capacity) << m.name;
    EXPECT_EQ(m.config.reward.encircle_shaping, c.methods[0].config.reward.encircle_shaping) << m.name;
  }
  EXPECT_EQ(learners, 2);
}

}  // namespace
}  // namespace uavpursuit::study
