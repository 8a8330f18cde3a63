// learner.csv and validation.csv readers, and the `plot learner` figure.
#include "uavpursuit/report/learner_log.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "uavpursuit/common/error.h"
#include "uavpursuit/report/plot.h"
#include "uavpursuit/report/training_log.h"

namespace uavpursuit::report {
namespace {

namespace fs = std::filesystem;

template <typename F>
std::string InputErrorOf(F fn) {
  try {
    fn();
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no InputError)";
}

TEST(LearnerLogTest, ParsesKeyColumnsAndStatistics) {
  const LearnerLog log = ParseLearnerLog(
      "episode,env_steps,updates,policy_loss,std_speed\n10,2048,20,-0.01,0.6\n\n10,4096,40,nan,0.61\n30,6144,60,0.02,0.7\n",
      "run/learner.csv");
  ASSERT_EQ(log.columns, (std::vector<std::string>{"policy_loss", "std_speed"}));
  ASSERT_EQ(log.values.size(), 3u);
  EXPECT_EQ(log.episode, (std::vector<int64_t>{10, 10, 30}));  // several updates may finish in one episode
  EXPECT_EQ(log.env_steps[2], 6144);
  EXPECT_EQ(log.updates[1], 40);
  EXPECT_TRUE(std::isnan(log.values[1][0]));
  EXPECT_DOUBLE_EQ(log.values[2][1], 0.7);
  EXPECT_EQ(log.Column("std_speed"), 1);
  EXPECT_EQ(log.Column("entropy"), -1);
  EXPECT_TRUE(ParseLearnerLog("episode,env_steps,updates,x\n", "f").values.empty());
}

TEST(LearnerLogTest, MalformedFilesNameTheFileLineAndRule) {
  struct Case {
    std::string text, want;
  } cases[] = {
      {"", "f:1: header must start with 'episode,env_steps,updates,'"},
      {"episode,env_steps,updates\n", "f:1: header must start with"},
      {"episode,updates,env_steps,x\n", "f:1: header must start with"},
      {"episode,env_steps,updates,a b\n", "f:1: statistic names are letters"},
      {"episode,env_steps,updates,a,a\n", "f:1: statistic 'a' appears twice"},
      {"episode,env_steps,updates,a\n1,2,3\n", "f:2: expected 4 comma-separated columns, got 3"},
      {"episode,env_steps,updates,a\n1,2,3,inf\n", "f:2: column a"},
      {"episode,env_steps,updates,a\n1,2,3,x\n", "f:2: column a"},
      {"episode,env_steps,updates,a\n-1,2,3,0\n", "f:2: column episode"},
      {"episode,env_steps,updates,a\n1,2,3,0\n2,4,3,0\n", "f:3: rows must be in training order"},
      {"episode,env_steps,updates,a\n2,2,3,0\n1,4,5,0\n", "f:3: rows must be in training order"},
  };
  for (const Case& c : cases) {
    const std::string msg = InputErrorOf([&] { ParseLearnerLog(c.text, "f"); });
    EXPECT_NE(msg.find(c.want), std::string::npos) << "input:\n" << c.text << "message: " << msg;
    EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
  }
}

TEST(ValidationLogTest, ParsesAndRejects) {
  const auto rows = ParseValidationLog(std::string(kValidationLogHeader) + "\n500,12,200,101.5,1\n1000,3,200,0.000,0\n", "v");
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[0].episode, 500);
  EXPECT_EQ(rows[0].successes, 12);
  EXPECT_TRUE(rows[0].best);
  EXPECT_FALSE(rows[1].best);
  const std::string h = std::string(kValidationLogHeader) + "\n";
  EXPECT_NE(InputErrorOf([&] { ParseValidationLog("episode,successes\n", "v"); }).find("v:1: header must be exactly"),
            std::string::npos);
  EXPECT_NE(InputErrorOf([&] { ParseValidationLog(h + "5,201,200,1,0\n", "v"); }).find("v:2: successes must not exceed"),
            std::string::npos);
  EXPECT_NE(InputErrorOf([&] { ParseValidationLog(h + "5,1,200,1,2\n", "v"); }).find("v:2: column best"),
            std::string::npos);
  EXPECT_NE(InputErrorOf([&] { ParseValidationLog(h + "5,1,200,1,0\n5,1,200,1,0\n", "v"); }).find("v:3: episode numbers"),
            std::string::npos);
  EXPECT_NE(InputErrorOf([&] { ParseValidationLog(h + "5,1,0,1,0\n", "v"); }).find("v:2: column episodes"),
            std::string::npos);
}

class LearnerPlotTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("uavp_learner_plot_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    if (!HasFailure()) fs::remove_all(dir_);
  }
  // A run directory with `episodes` training episodes, an update every 4 episodes and a validation every 50.
  std::string Run(const std::string& name, int episodes, double drift, bool validation = true) {
    const fs::path d = dir_ / name;
    fs::create_directories(d);
    std::vector<TrainingLogRow> m;
    std::string l = "episode,env_steps,updates,approx_kl,std_speed,explained_variance\n";
    for (int e = 1; e <= episodes; ++e) {
      TrainingLogRow r;
      r.episode = e;
      r.reward = e * 0.1;
      r.success = (e * 7919 % 100) < std::min(95, e / 3);
      r.capture_time_s = 40;
      r.steps = 300;
      r.env_steps = 300LL * e;
      m.push_back(r);
      if (e % 4 == 0)
        l += std::to_string(e) + "," + std::to_string(300LL * e) + "," + std::to_string(5 * e) + "," +
             std::to_string(0.004 + 0.001 * std::sin(e)) + "," + std::to_string(0.6 + drift * e) + ",0.8\n";
    }
    std::ofstream(d / "metrics.csv") << FormatTrainingLog(m);
    std::ofstream(d / "learner.csv") << l;
    if (validation) {
      std::string v = std::string(kValidationLogHeader) + "\n";
      for (int e = 50; e <= episodes; e += 50) v += std::to_string(e) + ",10,20,50.0,0\n";
      std::ofstream(d / "validation.csv") << v;
    }
    return d.string();
  }
  fs::path dir_;
};

TEST_F(LearnerPlotTest, RendersTwoRunsOnEitherAxis) {
  if (!GnuplotAvailable()) GTEST_SKIP() << "gnuplot not on PATH";
  const std::string a = Run("a", 400, 0.001), b = Run("b", 300, 0.0);
  const std::string png = (dir_ / "learner.png").string();
  LearnerPlotOptions o;
  o.success_window = 50;
  PlotLearnerLogs({{"entropy 0.01", a}, {"entropy 0", b}}, png, o);
  ASSERT_TRUE(fs::exists(png));
  EXPECT_GT(fs::file_size(png), 10u * 1024);
  o.stats = {"std_speed", "validation"};
  o.x_env_steps = true;
  o.window = 5;
  PlotLearnerLogs({{"a", a}}, png, o);
  EXPECT_GT(fs::file_size(png), 5u * 1024);
}

TEST_F(LearnerPlotTest, MissingFilesAndUnknownStatisticsAreOneLineErrors) {
  const std::string a = Run("a", 100, 0.0, /*validation=*/false);
  const std::string png = (dir_ / "x.png").string();
  LearnerPlotOptions o;
  o.stats = {"std_speed", "validation"};
  std::string msg = InputErrorOf([&] { PlotLearnerLogs({{"a", a}}, png, o); });
  EXPECT_NE(msg.find(a + "/validation.csv: missing"), std::string::npos) << msg;
  o.stats = {"entropy"};
  msg = InputErrorOf([&] { PlotLearnerLogs({{"a", a}}, png, o); });
  EXPECT_NE(msg.find(a + "/learner.csv: no statistic 'entropy' (it has approx_kl, std_speed, explained_variance"),
            std::string::npos)
      << msg;
  fs::remove(fs::path(a) / "learner.csv");
  msg = InputErrorOf([&] { PlotLearnerLogs({{"a", a}}, png, o); });
  EXPECT_NE(msg.find(a + "/learner.csv: missing (not a training run's directory"), std::string::npos) << msg;
  o.window = 0;
  msg = InputErrorOf([&] { PlotLearnerLogs({{"a", a}}, png, o); });
  EXPECT_NE(msg.find("--window must be >= 1"), std::string::npos) << msg;
  EXPECT_FALSE(fs::exists(png));
}

}  // namespace
}  // namespace uavpursuit::report
