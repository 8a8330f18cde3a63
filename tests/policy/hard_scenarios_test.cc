// The hard scenarios (scenarios/hard/, docs/design.md "Hard scenarios"): every file loads and validates, has
// the calibrated speed ratio and team, and a broken copy is still refused with the file, the key and the rule.
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>
#include <string>

#include "uavpursuit/common/error.h"
#include "uavpursuit/env/scenario.h"

namespace uavpursuit::env {
namespace {

struct Hard {
  const char* file;
  int pursuers, evaders;
  double evader_speed_mps;
};

constexpr Hard kHard[] = {
    {"3v1_fan", 3, 1, 110}, {"4v1_fan", 4, 1, 110}, {"5v2", 5, 2, 100}, {"8v3", 8, 3, 105}};

std::string Path(const char* f) { return std::string(UAVP_SOURCE_DIR) + "/scenarios/hard/" + f + ".yaml"; }

std::string Read(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

TEST(HardScenariosTest, EveryFileLoadsWithTheCalibratedValues) {
  for (const Hard& h : kHard) {
    SCOPED_TRACE(h.file);
    const Scenario s = LoadScenario(Path(h.file));
    EXPECT_EQ(s.name, std::string("hard_") + h.file);
    EXPECT_EQ(s.num_pursuers, h.pursuers);
    EXPECT_EQ(s.num_evaders, h.evaders);
    EXPECT_EQ(s.pursuer_type.max_speed_mps, 100);
    EXPECT_EQ(s.evader_type.max_speed_mps, h.evader_speed_mps);
    const double ratio = s.evader_type.max_speed_mps / s.pursuer_type.max_speed_mps;
    EXPECT_GE(ratio, 1.0);
    EXPECT_LE(ratio, 1.2);
    EXPECT_EQ(s.time_limit_s, 180);
    EXPECT_EQ(s.evader_model, EvaderModelKind::kThreatTable);
    // The flee levels run at the evader's top speed: it is at least as fast as the pursuers when chased.
    bool flee_at_top = false;
    for (const ThreatLevel& L : s.threat_levels)
      flee_at_top = flee_at_top || (L.heading == HeadingRule::kFlee && L.speed_mps == h.evader_speed_mps);
    EXPECT_TRUE(flee_at_top);
  }
}

void ExpectRefused(const std::string& text, const std::string& key) {
  try {
    ParseScenario(text, "hard.yaml");
    FAIL() << "accepted a bad " << key;
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("hard.yaml"), std::string::npos) << m;
    EXPECT_NE(m.find(key), std::string::npos) << m;
  }
}

std::string Replace(std::string s, const std::string& from, const std::string& to) {
  const size_t at = s.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) s.replace(at, from.size(), to);
  return s;
}

TEST(HardScenariosTest, BadValuesInAHardFileAreStillRefused) {
  for (const Hard& h : kHard) {
    SCOPED_TRACE(h.file);
    const std::string text = Read(Path(h.file));
    ASSERT_FALSE(text.empty());
    EXPECT_NO_THROW(ParseScenario(text, "hard.yaml"));
    ExpectRefused(Replace(text, "time_limit_s: 180", "time_limit_s: -5"), "time_limit_s");
    ExpectRefused(Replace(text, "model: threat_table", "model: clever"), "model");
    ExpectRefused(Replace(text, "teams: {pursuers: " + std::to_string(h.pursuers),
                          "teams: {pursuers: 0"), "pursuers");
    ExpectRefused(Replace(text, "max_speed_mps: " + std::to_string(static_cast<int>(h.evader_speed_mps)),
                          "max_speed_mps: 10"), "max_speed_mps");
  }
}

}  // namespace
}  // namespace uavpursuit::env
