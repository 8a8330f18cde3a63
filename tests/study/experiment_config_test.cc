// Every experiment config shipped in configs/ and configs/archive/ parses and validates (scenario files,
// algorithms, overrides), so a documented command never fails on a stale key; configs/paper.yaml keeps the
// study's shape.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <vector>

#include "uavpursuit/common/atomic_file.h"
#include "uavpursuit/common/error.h"
#include "uavpursuit/config/yaml_reader.h"
#include "uavpursuit/study/experiment.h"

namespace uavpursuit::study {
namespace {

namespace fs = std::filesystem;

TEST(ExperimentConfigTest, EveryShippedExperimentConfigLoads) {
  int experiments = 0;
  for (const auto& entry : fs::recursive_directory_iterator(fs::path(UAVP_SOURCE_DIR) / "configs")) {
    if (entry.path().extension() != ".yaml") continue;
    const config::MapReader root = config::LoadYamlFile(entry.path().string());
    if (!root.Has("scenarios")) continue;  // an algorithm config (brnn.yaml, maddpg.yaml)
    if (root.Has("grid")) continue;        // a robustness config (robustness_config_test.cc)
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

// A directory written before every training-config key was written out (experiment.resolved.yaml of the
// five-seed study, made by f2bda88, which omitted keys at their defaults) still matches configs/paper.yaml: the
// comparison is on canonical configs, not text. A changed value is still a different experiment.
// (If configs/paper.yaml changes on purpose, this fixture is the old study's record: update both together.)
TEST(ExperimentConfigTest, ResolvedConfigsCompareCanonically) {
  const std::string fixture_path = std::string(UAVP_SOURCE_DIR) + "/tests/study/data/paper_resolved_f2bda88.yaml";
  const std::string old_text = ReadFile(fixture_path);
  const ExperimentConfig c = LoadExperimentConfig(std::string(UAVP_SOURCE_DIR) + "/configs/paper.yaml");
  const std::string now = c.Resolved();
  EXPECT_NE(old_text, now) << "the fixture should be the older, shorter text";
  EXPECT_NE(now.find("twin_critic: false"), std::string::npos) << "every key is written now";
  EXPECT_TRUE(SameResolvedExperiment(old_text, fixture_path, now));

  ExperimentConfig changed = c;
  changed.methods[1].config.twin_critic = true;  // a key the old text left out (at its default, false)
  EXPECT_FALSE(SameResolvedExperiment(old_text, fixture_path, changed.Resolved()));
  changed = c;
  changed.seeds.push_back(6);
  EXPECT_FALSE(SameResolvedExperiment(old_text, fixture_path, changed.Resolved()));

  try {
    SameResolvedExperiment("methods: [{name: x, algo: brnn, config: {lr_actor: -1}}]", "dir/experiment.resolved.yaml",
                           now);
    ADD_FAILURE() << "an invalid resolved config was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("dir/experiment.resolved.yaml"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("lr_actor"), std::string::npos) << e.what();
  }
}

// The progress display's ETA: rates per (scenario, method), falling back to the scenario, then to all runs.
TEST(ExperimentEtaTest, UsesTheRateOfEachRunsGroup) {
  // fan/brnn measured at 10 episodes/s, 5v2/brnn at 2 episodes/s; fan/maddpg unmeasured (scenario rate);
  // tri/brnn unmeasured and its scenario too (overall rate: (100 + 20) / (10 + 10) = 6 episodes/s).
  std::vector<RunProgress> runs{
      {"fan", "brnn", 1000, 100, 100, 10.0},  // 900 left at 10/s: 90 s
      {"5v2", "brnn", 500, 20, 20, 10.0},     // 480 left at 2/s: 240 s
      {"fan", "maddpg", 600, 0, 0, 0.0},      // 600 at 10/s: 60 s
      {"tri", "brnn", 600, 0, 0, 0.0},        // 600 at 6/s: 100 s
      {"fan", "brnn", 500, 500, 0, 0.0},      // finished
  };
  EXPECT_NEAR(EstimateEtaSeconds(runs, 1), 90 + 240 + 60 + 100, 1e-9);
  EXPECT_NEAR(EstimateEtaSeconds(runs, 2), (90 + 240 + 60 + 100) / 2.0, 1e-9);
  // Many lanes: never less than the longest single run.
  EXPECT_NEAR(EstimateEtaSeconds(runs, 16), 240, 1e-9);
  // A resumed run's checkpoint episodes are not a rate: only measured episodes count.
  std::vector<RunProgress> resumed{{"fan", "brnn", 1000, 900, 0, 5.0}};
  EXPECT_EQ(EstimateEtaSeconds(resumed, 1), 0);
  resumed[0].measured_episodes = 50;
  EXPECT_NEAR(EstimateEtaSeconds(resumed, 1), 100 / 10.0, 1e-9);
}

}  // namespace
}  // namespace uavpursuit::study
