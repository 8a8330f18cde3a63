// The shipped robustness config (configs/robustness.yaml) loads with its policy files (LibTorch build).
#include <gtest/gtest.h>

#include <string>

#include "uavpursuit/study/robustness.h"

namespace uavpursuit::study {
namespace {

TEST(RobustnessConfigTest, ShippedConfigLoads) {
  const RobustnessConfig c = LoadRobustnessConfig(std::string(UAVP_SOURCE_DIR) + "/configs/robustness.yaml");
  ASSERT_EQ(c.scenarios.size(), 3u);
  ASSERT_EQ(c.methods.size(), 6u);
  EXPECT_EQ(c.episodes, 1000);
  EXPECT_EQ(c.seed, 777u);
  EXPECT_EQ(c.points.size(), 1u + 5 + 2 + 4 + 4);
  EXPECT_EQ(c.Axes(), (std::vector<std::string>{"loss", "burst", "latency_s", "range_m"}));
  EXPECT_FALSE(c.methods[4].rule);
  EXPECT_EQ(c.methods[4].SpecFor("5v2").substr(c.methods[4].SpecFor("5v2").size() - 25), "models/5v2/brnn/policy.pt");
  EXPECT_FALSE(c.points.back().comms.bursty);
  EXPECT_EQ(c.points[6].axis, "burst");
  EXPECT_TRUE(c.points[6].comms.bursty);
  EXPECT_DOUBLE_EQ(c.points[7].comms.loss_bad, 1.0);
}

}  // namespace
}  // namespace uavpursuit::study
