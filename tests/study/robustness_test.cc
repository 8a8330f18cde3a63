// study/robustness.h on a tiny grid: rows and columns of the CSV, a computed cell, reruns skip cells, and the
// outputs do not depend on the thread count.
#include "uavpursuit/study/robustness.h"

#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include "uavpursuit/common/atomic_file.h"
#include "uavpursuit/common/csv.h"
#include "uavpursuit/common/error.h"
#include "../test_util.h"

namespace uavpursuit::study {
namespace {
namespace fs = std::filesystem;

std::string TempDir(const std::string& name) { return test::FreshTempDir("robustness_" + name); }

std::string WriteConfig(const std::string& dir, const std::string& grid) {
  const std::string path = dir + "/robustness.yaml";
  std::ofstream(path) << "scenarios: [{name: 3v1_fan, file: " UAVP_SOURCE_DIR "/scenarios/3v1_fan.yaml}]\n"
                         "methods: [{name: encircle, policy: encircle}, {name: pn, policy: pn}]\n"
                         "eval: {episodes: 20, seed: 777}\n"
                         "grid: " + grid + "\n";
  return path;
}

const std::string kGrid = "{loss: [0, 1.0], latency_s: [0.25, 1]}";

TEST(Robustness, CsvRowsColumnsAndComputedCell) {
  const std::string dir = TempDir("csv");
  const RobustnessConfig cfg = LoadRobustnessConfig(WriteConfig(dir, kGrid));
  ASSERT_EQ(cfg.points.size(), 5u);  // perfect + 2 + 2
  EXPECT_EQ(cfg.Axes(), (std::vector<std::string>{"loss", "latency_s"}));
  RobustnessOptions opt;
  opt.out_dir = dir + "/out";
  opt.threads = 1;
  opt.figures = false;
  const RobustnessResult r = RunRobustness(cfg, opt);
  ASSERT_EQ(r.cells.size(), 10u);
  const std::vector<std::string> lines = csv::SplitLines(ReadFile(r.csv_path));
  ASSERT_EQ(lines.size(), 11u);
  EXPECT_EQ(lines[0],
            "scenario,method,axis,value,comms,episodes,successes,success_rate,success_lo95,success_hi95,"
            "capture_time_mean_s,capture_time_lo95_s,capture_time_hi95_s,mean_duration_s,delta_vs_perfect,"
            "p_fisher,p_holm");
  // The comms column is quoted (it holds commas): count columns outside quotes.
  for (size_t i = 1; i < lines.size(); ++i) {
    int cols = 1;
    bool q = false;
    for (char c : lines[i]) {
      if (c == '"') q = !q;
      if (c == ',' && !q) ++cols;
    }
    EXPECT_EQ(cols, 17) << lines[i];
  }
  EXPECT_EQ(lines[1].rfind("3v1_fan,encircle,perfect,perfect,perfect,20,", 0), 0u) << lines[1];
  // encircle on 3v1_fan: loss 0 vs loss 1 computed (teammates never heard of with loss 1).
  const RobustnessCell& perfect = r.cells[0];
  const RobustnessCell& loss0 = r.cells[1];
  const RobustnessCell& loss1 = r.cells[2];
  EXPECT_EQ(loss0.axis, "loss");
  EXPECT_EQ(loss0.value, "0");
  EXPECT_EQ(loss1.value, "1");
  for (const RobustnessCell* c : {&perfect, &loss0, &loss1}) {
    EXPECT_EQ(c->episodes, 20);
    EXPECT_FALSE(c->reused);
    EXPECT_GE(c->successes, 0);
    EXPECT_LE(c->success_lo, c->success_rate);
    EXPECT_GE(c->success_hi, c->success_rate);
    EXPECT_GT(c->mean_duration_s, 0);
  }
  EXPECT_NE(loss1.comms_yaml, loss0.comms_yaml);
  EXPECT_NEAR(loss1.delta, loss1.success_rate - perfect.success_rate, 1e-12);
  EXPECT_GE(loss1.p_fisher, 0);
  EXPECT_LE(loss1.p_fisher, 1);
  EXPECT_GE(loss1.p_holm, loss1.p_fisher);
  EXPECT_TRUE(std::isnan(perfect.p_fisher));
  std::printf("encircle 3v1_fan, 20 episodes: perfect %d, loss 0 %d, loss 1 %d successes\n", perfect.successes,
              loss0.successes, loss1.successes);
  EXPECT_TRUE(fs::exists(opt.out_dir + "/cells/3v1_fan/encircle/loss_1.json"));
  EXPECT_TRUE(fs::exists(r.json_path));
  const std::string md = ReadFile(r.report_path);
  EXPECT_NE(md.find("## 3v1_fan"), std::string::npos);
  EXPECT_NE(md.find("Fisher"), std::string::npos);
  EXPECT_NE(md.find("latency (s)"), std::string::npos);
}

TEST(Robustness, RerunSkipsCellsAndThreadsDoNotMatter) {
  const std::string dir = TempDir("rerun");
  const RobustnessConfig cfg = LoadRobustnessConfig(WriteConfig(dir, kGrid));
  RobustnessOptions a;
  a.out_dir = dir + "/a";
  a.threads = 1;
  a.figures = false;
  const RobustnessResult r1 = RunRobustness(cfg, a);
  EXPECT_EQ(r1.evaluated + r1.reused, 10);
  EXPECT_GT(r1.evaluated, 0);
  const std::string csv1 = ReadFile(r1.csv_path), json1 = ReadFile(r1.json_path), md1 = ReadFile(r1.report_path);
  const RobustnessResult again = RunRobustness(cfg, a);
  EXPECT_EQ(again.evaluated, 0);
  EXPECT_EQ(again.reused, 10);
  EXPECT_EQ(ReadFile(again.csv_path), csv1);
  EXPECT_EQ(ReadFile(again.report_path), md1);
  // A cell file edited or damaged (its checksum no longer matches) is evaluated again, not loaded.
  bool edited = false;
  for (const auto& e : std::filesystem::recursive_directory_iterator(a.out_dir + "/cells")) {
    if (edited || e.path().extension() != ".json") continue;
    std::string text = ReadFile(e.path().string());
    const size_t at = text.find("\"successes\": ");
    ASSERT_NE(at, std::string::npos) << text;
    text.insert(at + 14, "7");  // successes 7x: possibly more than the episodes
    WriteFileAtomic(e.path().string(), text);
    edited = true;
  }
  ASSERT_TRUE(edited);
  const RobustnessResult after_edit = RunRobustness(cfg, a);
  EXPECT_EQ(after_edit.evaluated, 1);
  EXPECT_EQ(after_edit.reused, 9);
  EXPECT_EQ(ReadFile(after_edit.csv_path), csv1);
  // Other inputs (episodes) evaluate the cells again.
  RobustnessOptions more = a;
  more.episodes = 21;
  const RobustnessResult r21 = RunRobustness(cfg, more);
  EXPECT_EQ(r21.reused, 0);
  EXPECT_EQ(r21.evaluated, 10);
  RobustnessOptions b = a;
  b.out_dir = dir + "/b";
  b.threads = 2;
  const RobustnessResult r2 = RunRobustness(cfg, b);
  EXPECT_EQ(ReadFile(r2.csv_path), csv1);
  EXPECT_EQ(ReadFile(r2.json_path), json1);
  EXPECT_EQ(ReadFile(r2.report_path), md1);
}

TEST(Robustness, BadConfigsNameFileKeyAndRule) {
  const std::string dir = TempDir("bad");
  auto message = [&](const std::string& grid) {
    try {
      LoadRobustnessConfig(WriteConfig(dir, grid));
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message("{loss: [0, 1.5]}").find("grid.loss[1] = 1.5: must be a probability in [0, 1]"), std::string::npos)
      << message("{loss: [0, 1.5]}");
  EXPECT_NE(message("{los: [0]}").find("grid.los"), std::string::npos);
  EXPECT_NE(message("{burst: [{p_good_bad: 2, p_bad_good: 0.1, loss_good: 0, loss_bad: 1}]}").find("p_good_bad"),
            std::string::npos);
  EXPECT_NE(message("{base: {fallback: nothing}, loss: [0.1]}").find("grid.base.fallback"), std::string::npos)
      << message("{base: {fallback: nothing}, loss: [0.1]}");
  EXPECT_NE(message("{}").find("no point"), std::string::npos);
}

}  // namespace
}  // namespace uavpursuit::study
