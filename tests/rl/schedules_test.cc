// The phased-optimisation schedules: linear ramps of the episode count, clamped at their ends.
#include "uavpursuit/rl/schedules.h"

#include <gtest/gtest.h>

#include "uavpursuit/common/error.h"

namespace uavpursuit::rl {
namespace {

TEST(SchedulesTest, RampsAreLinearAndClamped) {
  TrainConfig c = DefaultTrainConfig("brnn");
  c.noise_start = 0.4;
  c.noise_end = 0.1;
  c.noise_decay_episodes = 100;
  EXPECT_EQ(NoiseSigma(c, 0), 0.4);
  EXPECT_DOUBLE_EQ(NoiseSigma(c, 50), 0.25);
  EXPECT_DOUBLE_EQ(NoiseSigma(c, 100), 0.1);
  EXPECT_EQ(NoiseSigma(c, 1000), NoiseSigma(c, 100));

  c.lr_decay = 0.2;
  c.lr_decay_episodes = 400;
  EXPECT_EQ(LrFactor(c, 0), 1.0);
  EXPECT_DOUBLE_EQ(LrFactor(c, 100), 0.8);
  EXPECT_DOUBLE_EQ(LrFactor(c, 400), 0.2);
  EXPECT_EQ(LrFactor(c, 401), LrFactor(c, 400));

  EXPECT_EQ(Lerp(2, 4, -1), 2);
  EXPECT_EQ(Lerp(2, 4, 0.5), 3);
  EXPECT_EQ(Lerp(2, 4, 7), 4);
}

TEST(SchedulesTest, CurriculumScaleIsOneWhenOff) {
  TrainConfig c = DefaultTrainConfig("brnn");
  c.curriculum = {false, 0.5, 10};
  EXPECT_EQ(CurriculumScale(c, 0), 1.0);
  c.curriculum.enabled = true;
  EXPECT_EQ(CurriculumScale(c, 0), 0.5);
  EXPECT_DOUBLE_EQ(CurriculumScale(c, 5), 0.75);
  EXPECT_EQ(CurriculumScale(c, 10), 1.0);
  EXPECT_EQ(CurriculumScale(c, 20), 1.0);
}

TEST(SchedulesTest, CurriculumSpeedScaleRampsToOne) {
  TrainConfig c = DefaultTrainConfig("mappo_brnn");
  c.curriculum = {true, 1.0, 10};
  EXPECT_EQ(CurriculumSpeedScale(c, 0), 1.0);  // evader_speed_start 1: off
  c.curriculum.evader_speed_start = 0.6;
  EXPECT_EQ(CurriculumScale(c, 0), 1.0);  // the distance part stays off (start_fraction 1)
  EXPECT_DOUBLE_EQ(CurriculumSpeedScale(c, 0), 0.6);
  EXPECT_DOUBLE_EQ(CurriculumSpeedScale(c, 5), 0.8);
  EXPECT_EQ(CurriculumSpeedScale(c, 10), 1.0);
  EXPECT_EQ(CurriculumSpeedScale(c, 11), 1.0);
  c.curriculum.enabled = false;
  EXPECT_EQ(CurriculumSpeedScale(c, 0), 1.0);
}

TEST(SchedulesTest, CurriculumSpeedScaleEndsWhereConfigured) {
  TrainConfig c = DefaultTrainConfig("mappo_brnn");
  c.curriculum = {true, 1.0, 10};
  c.curriculum.evader_speed_start = 0.6;
  c.curriculum.evader_speed_end = 0.9;  // never the scenario's own speed
  EXPECT_DOUBLE_EQ(CurriculumSpeedScale(c, 5), 0.75);
  EXPECT_DOUBLE_EQ(CurriculumSpeedScale(c, 10), 0.9);
  EXPECT_DOUBLE_EQ(CurriculumSpeedScale(c, 1000), 0.9);
  c.curriculum.evader_speed_start = 1.0;  // the end alone also turns the ramp on
  c.curriculum.evader_speed_end = 1.2;
  EXPECT_DOUBLE_EQ(CurriculumSpeedScale(c, 5), 1.1);
  // The key round-trips through the resolved YAML and is range-checked like its siblings.
  const TrainConfig back = ParseTrainConfig(TrainConfigToYaml(c), "resolved", "mappo_brnn");
  EXPECT_DOUBLE_EQ(back.curriculum.evader_speed_end, 1.2);
  EXPECT_THROW(WithOverrides(c, {"curriculum.evader_speed_end=1.6"}), InputError);
  EXPECT_THROW(WithOverrides(c, {"curriculum.evader_speed_end=0"}), InputError);
  // Unset, the resolved YAML does not mention it (configs written before the key compare equal).
  EXPECT_EQ(TrainConfigToYaml(DefaultTrainConfig("mappo_brnn")).find("evader_speed_end"), std::string::npos);
}

// curriculum.success_gate: an episode advances the ramps only when the success over the last gate_window
// episodes (it included; all of them while fewer have ended) reaches the gate; 0 counts every episode.
TEST(SchedulesTest, SuccessGatedCurriculumCountsEpisodesWithTheWindowAtTheGate) {
  TrainConfig c = DefaultTrainConfig("mappo_brnn");
  c.curriculum = {true, 1.0, 10};
  std::vector<report::TrainingLogRow> m;
  for (bool won : {false, true, true, false, false, true, true, true}) {
    report::TrainingLogRow r;
    r.episode = static_cast<int>(m.size()) + 1;
    r.success = won;
    m.push_back(r);
  }
  EXPECT_EQ(CurriculumEpisodes(c, m), 8);  // no gate: every episode
  c.curriculum.success_gate = 0.5;
  c.curriculum.gate_window = 3;
  // Windows (success of the last <= 3): 0/1, 1/2, 2/3, 2/3, 1/3, 1/3, 2/3, 3/3 -> open at 1, 2, 3, 6, 7.
  const std::vector<bool> open{false, true, true, true, false, false, true, true};
  for (size_t i = 0; i < m.size(); ++i) EXPECT_EQ(CurriculumGateOpen(c.curriculum, m, i), open[i]) << i;
  EXPECT_EQ(CurriculumEpisodes(c, m), 5);
  c.curriculum.success_gate = 1.0;  // only while every episode of the window captured
  EXPECT_EQ(CurriculumEpisodes(c, m), 1);
  // The keys round-trip, are range-checked, and are not written unset.
  c.curriculum.success_gate = 0.75;
  c.curriculum.gate_window = 300;
  const TrainConfig back = ParseTrainConfig(TrainConfigToYaml(c), "resolved", "mappo_brnn");
  EXPECT_DOUBLE_EQ(back.curriculum.success_gate, 0.75);
  EXPECT_EQ(back.curriculum.gate_window, 300);
  EXPECT_THROW(WithOverrides(c, {"curriculum.success_gate=1.5"}), InputError);
  EXPECT_THROW(WithOverrides(c, {"curriculum.gate_window=0"}), InputError);
  EXPECT_EQ(TrainConfigToYaml(DefaultTrainConfig("mappo_brnn")).find("success_gate"), std::string::npos);
  EXPECT_EQ(TrainConfigToYaml(DefaultTrainConfig("mappo_brnn")).find("gate_window"), std::string::npos);
}

}  // namespace
}  // namespace uavpursuit::rl
