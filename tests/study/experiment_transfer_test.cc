// Transfer evaluations of the experiment runner (`transfer:` of a scenario entry): every trained policy and
// every rule is also evaluated on scenarios it was not trained on, a policy that cannot run there is recorded
// as refused with its reason, and the report shows the table and the heat map. Bad entries: one line.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "uavpursuit/common/atomic_file.h"
#include "uavpursuit/common/error.h"
#include "uavpursuit/env/scenario.h"
#include "uavpursuit/eval/episodes_csv.h"
#include "uavpursuit/eval/evaluator.h"
#include "uavpursuit/policy/registry.h"
#include "uavpursuit/report/plot.h"
#include "uavpursuit/study/experiment.h"
#include "uavpursuit/study/layout.h"
#include "uavpursuit/study/study_report.h"

namespace uavpursuit::study {
namespace {

namespace fs = std::filesystem;

std::string Src(const std::string& rel) { return std::string(UAVP_SOURCE_DIR) + "/" + rel; }

std::string TempDir(const std::string& name) {
  const fs::path p = fs::temp_directory_path() / ("uavp_transfer_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(p);
  fs::create_directories(p);
  return p.string();
}

// A study of 3v1_fan with two transfer targets (4v1 and 2v1 fans), a tiny BRNN-RL and MADDPG budget and a rule.
std::string WriteConfig(const std::string& dir, const std::string& transfer_yaml) {
  const std::string path = dir + "/study.yaml";
  WriteFileAtomic(path, "title: transfer test\nscenarios:\n  - name: fan\n    file: " + Src("scenarios/3v1_fan.yaml") +
                            "\n    episodes: 4\n" + transfer_yaml +
                            "methods:\n"
                            "  - {name: brnn, algo: brnn, overrides: {validation: {every_episodes: 0}, learning_starts: 50, "
                            "batch_size: 16, replay_capacity: 2000, overlap_updates: false}}\n"
                            "  - {name: maddpg, algo: maddpg, overrides: {validation: {every_episodes: 0}, "
                            "learning_starts: 50, batch_size: 16, replay_capacity: 2000, overlap_updates: false}}\n"
                            "  - {name: intercept, algo: intercept}\n"
                            "seeds: [1]\neval: {episodes: 6, seed: 5}\nparallel_runs: 1\n");
  return path;
}

const std::string kTargets = "    transfer:\n      - {file: " + Src("scenarios/teams/4v1_fan.yaml") +
                             "}\n      - {name: two, file: " + Src("scenarios/teams/2v1_fan.yaml") + "}\n";

void ExpectInputError(const std::function<void()>& f, const std::string& needle) {
  try {
    f();
    ADD_FAILURE() << "no InputError (wanted: " << needle << ")";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos) << "one line: " << e.what();
  }
}

TEST(ExperimentTransferTest, ParsesTargetsAndPlansOneEvaluationPerPolicyAndTarget) {
  const std::string dir = TempDir("parse");
  const ExperimentConfig c = LoadExperimentConfig(WriteConfig(dir, kTargets));
  ASSERT_EQ(c.scenarios[0].transfer.size(), 2u);
  EXPECT_EQ(c.scenarios[0].transfer[0].name, "4v1_fan");  // default: the file's stem
  EXPECT_EQ(c.scenarios[0].transfer[1].name, "two");
  EXPECT_NE(c.Resolved().find("transfer: [4v1_fan, two]"), std::string::npos) << c.Resolved();
  // Without transfer: the resolved text has no such key (directories of earlier studies still match).
  const ExperimentConfig plain = LoadExperimentConfig(WriteConfig(TempDir("plain"), ""));
  EXPECT_EQ(plain.Resolved().find("transfer"), std::string::npos);

  const std::vector<WorkItem> items = PlanStudy(c);
  int transfers = 0;
  for (const WorkItem& w : items) {
    if (w.transfer < 0) continue;
    ++transfers;
    EXPECT_EQ(w.kind, WorkItem::Kind::kEval);
    if (c.methods[w.method].learned) {
      ASSERT_GE(w.depends_on, 0) << w.label;
      EXPECT_EQ(items[w.depends_on].kind, WorkItem::Kind::kTrain);
      EXPECT_EQ(items[w.depends_on].method, w.method);
    }
  }
  EXPECT_EQ(transfers, 2 * 3);  // 2 targets x (brnn seed 1, maddpg seed 1, intercept)
  EXPECT_EQ(PlanStudy(plain).size() + 6, items.size());
}

TEST(ExperimentTransferTest, BadTargetsAreOneLineErrors) {
  const std::string dir = TempDir("bad");
  ExpectInputError([&] { LoadExperimentConfig(WriteConfig(dir, "    transfer:\n      - {file: nowhere.yaml}\n")); },
                   "unknown scenario: no such file");
  ExpectInputError(
      [&] {
        LoadExperimentConfig(WriteConfig(dir, "    transfer:\n      - {name: a, file: " + Src("scenarios/3v1_fan.yaml") +
                                                   "}\n      - {name: a, file: " + Src("scenarios/5v2.yaml") + "}\n"));
      },
      "duplicate transfer target name");
  ExpectInputError(
      [&] {
        LoadExperimentConfig(
            WriteConfig(dir, "    transfer:\n      - {name: a/b, file: " + Src("scenarios/3v1_fan.yaml") + "}\n"));
      },
      "without '/'");
  ExpectInputError(
      [&] {
        LoadExperimentConfig(
            WriteConfig(dir, "    transfer:\n      - {file: " + Src("scenarios/3v1_fan.yaml") + ", episodes: 3}\n"));
      },
      "episodes");
}

TEST(ExperimentTransferTest, EvaluatesOnTheTargetsRecordsRefusalsAndReports) {
  const std::string dir = TempDir("run");
  const ExperimentConfig c = LoadExperimentConfig(WriteConfig(dir, kTargets));
  ExperimentOptions opt;
  opt.out_dir = dir + "/out";
  opt.figures = false;
  RunExperiment(c, opt, {});
  // BRNN-RL and the rule run on the 4- and 2-pursuer fans with the evaluation's episodes; MADDPG (networks
  // sized for 3 pursuers) is refused with the reason, not an error.
  for (const std::string t : {"4v1_fan", "two"}) {
    const std::string key = TransferKey("fan", t);
    for (const auto& [m, seed] : std::vector<std::pair<std::string, int>>{{"brnn", 1}, {"intercept", 0}}) {
      const std::string csv = EvalPath(opt.out_dir, key, m, seed, ".episodes.csv");
      ASSERT_TRUE(fs::exists(csv)) << csv;
      EXPECT_EQ(eval::ReadEpisodesCsv(csv).size(), 6u) << csv;
    }
    const std::string refused = EvalPath(opt.out_dir, key, "maddpg", 1, ".refused.txt");
    ASSERT_TRUE(fs::exists(refused));
    EXPECT_NE(ReadFile(refused).find("sized for 3v1"), std::string::npos) << ReadFile(refused);
    EXPECT_FALSE(fs::exists(EvalPath(opt.out_dir, key, "maddpg", 1, ".episodes.csv")));
  }
  // The rule's transfer evaluation is the evaluation of the target itself: same seeds, same outcomes.
  const auto transferred = eval::ReadEpisodesCsv(EvalPath(opt.out_dir, TransferKey("fan", "4v1_fan"), "intercept", 0,
                                                          ".episodes.csv"));
  const env::Scenario target = env::LoadScenario(Src("scenarios/teams/4v1_fan.yaml"));
  eval::EvalOptions eo;
  eo.episodes = 6;
  eo.seed = 5;
  eo.threads = 1;
  const eval::EvalRun direct =
      eval::Evaluate(target, env::RewardConfig{}, *policy::MakePolicy("intercept", target, "t"), eo);
  ASSERT_EQ(transferred.size(), direct.episodes.size());
  for (size_t i = 0; i < transferred.size(); ++i) {
    EXPECT_EQ(transferred[i].seed, direct.episodes[i].seed);
    EXPECT_EQ(transferred[i].stats.success(), direct.episodes[i].stats.success()) << i;
    EXPECT_NEAR(transferred[i].stats.capture_time_s, direct.episodes[i].stats.capture_time_s, 1e-6) << i;
  }
  const std::string report = ReadFile(opt.out_dir + "/report.md");
  EXPECT_NE(report.find("### Transfer: from fan to other scenarios"), std::string::npos);
  EXPECT_NE(report.find("| method | fan (own) | 4v1_fan | two |"), std::string::npos) << report;
  EXPECT_NE(report.find("| maddpg |"), std::string::npos);
  EXPECT_NE(report.find("refused"), std::string::npos);
  EXPECT_NE(report.find("- refused on 4v1_fan, two — maddpg: num_pursuers"), std::string::npos);
  // A rerun finds every item done (the refusals included) and changes nothing.
  const auto before = fs::last_write_time(EvalPath(opt.out_dir, TransferKey("fan", "two"), "maddpg", 1, ".refused.txt"));
  for (const WorkItem& w : PlanStudy(c)) EXPECT_TRUE(WorkItemDone(c, opt.out_dir, w)) << w.label;
  RunExperiment(c, opt, {});
  EXPECT_EQ(before, fs::last_write_time(EvalPath(opt.out_dir, TransferKey("fan", "two"), "maddpg", 1, ".refused.txt")));
  // study.json records the targets, so `uavpursuit report DIR` rebuilds the same section.
  EXPECT_EQ(ReadStudyIndex(opt.out_dir).transfer.at("fan"), (std::vector<std::string>{"4v1_fan", "two"}));
  fs::remove(opt.out_dir + "/report.md");
  WriteStudyReport(opt.out_dir, false);
  EXPECT_EQ(ReadFile(opt.out_dir + "/report.md"), report);
  fs::remove_all(dir);
}

// A method given as a policy file (`policy:`) is evaluated like a rule on every scenario and target where its
// networks fit, and refused (not an error) where they do not: the shipped models in a transfer table.
TEST(ExperimentTransferTest, PolicyFileMethodsAreEvaluatedOrRefused) {
  const std::string dir = TempDir("policy_files");
  const std::string path = dir + "/study.yaml";
  auto write = [&](const std::string& methods) {
    WriteFileAtomic(path, "title: t\nscenarios:\n  - name: fan\n    file: " + Src("scenarios/3v1_fan.yaml") +
                              "\n    episodes: 1\n" + kTargets + "methods:\n" + methods +
                              "seeds: [1]\neval: {episodes: 4, seed: 5}\n");
    return path;
  };
  const ExperimentConfig c = LoadExperimentConfig(
      write("  - {name: fan_brnn, policy: " + Src("models/3v1_fan/brnn/policy.pt") + "}\n  - {name: fan_maddpg, policy: " +
            Src("models/3v1_fan/maddpg/policy.pt") + "}\n  - {name: v52_brnn, policy: " +
            Src("models/5v2/brnn/policy.pt") + "}\n"));
  ASSERT_EQ(c.methods.size(), 3u);
  EXPECT_FALSE(c.methods[0].learned);
  EXPECT_EQ(c.methods[0].algo, "policy_file");
  EXPECT_NE(c.Resolved().find("policy: " + Src("models/3v1_fan/brnn/policy.pt")), std::string::npos);  // as given
  ExperimentOptions opt;
  opt.out_dir = dir + "/out";
  opt.figures = false;
  RunExperiment(c, opt, {});
  const std::string& o = opt.out_dir;
  EXPECT_TRUE(fs::exists(EvalPath(o, "fan", "fan_brnn", 0, ".episodes.csv")));
  EXPECT_TRUE(fs::exists(EvalPath(o, TransferKey("fan", "4v1_fan"), "fan_brnn", 0, ".episodes.csv")));
  EXPECT_TRUE(fs::exists(EvalPath(o, "fan", "fan_maddpg", 0, ".episodes.csv")));
  EXPECT_TRUE(fs::exists(EvalPath(o, TransferKey("fan", "4v1_fan"), "fan_maddpg", 0, ".refused.txt")));
  // A 5v2 policy on the 3v1 fan itself: refused there too (one evader, not two), not an error.
  EXPECT_NE(ReadFile(EvalPath(o, "fan", "v52_brnn", 0, ".refused.txt")).find("num_evaders"), std::string::npos);
  const std::string report = ReadFile(o + "/report.md");
  EXPECT_NE(report.find("| v52_brnn | 0 | refused |"), std::string::npos) << report;
  EXPECT_NE(report.find("- refused on 4v1_fan, two — fan_maddpg: num_pursuers"), std::string::npos) << report;

  ExpectInputError([&] { LoadExperimentConfig(write("  - {name: x, algo: brnn, policy: " +
                                                    Src("models/3v1_fan/brnn/policy.pt") + "}\n")); },
                   "either algo: or policy:");
  ExpectInputError([&] { LoadExperimentConfig(write("  - {name: x, policy: nowhere.pt}\n")); }, "no such policy file");
  ExpectInputError([&] { LoadExperimentConfig(write("  - {name: x, policy: " + Src("models/3v1_fan/brnn/policy.pt") +
                                                    ", overrides: {gamma: 0.9}}\n")); },
                   "no config or overrides");
  fs::remove_all(dir);
}

TEST(HeatMapTest, DrawsAndRefusesMismatchedShapes) {
  if (!report::GnuplotAvailable()) GTEST_SKIP() << "gnuplot not installed (scripts/setup.sh)";
  const std::string dir = TempDir("heat");
  report::HeatMapOptions o;
  o.title = "t";
  o.rows = {"a", "b"};
  o.columns = {"x", "y", "z"};
  const std::string png = dir + "/h.png";
  report::PlotHeatMap({{100, 50, 0}, {NAN, 97.5, 12}}, {{"100", "50", "0"}, {"refused", "97.5", "12 \"q\""}}, png, o);
  EXPECT_GT(fs::file_size(png), 1000u);
  ExpectInputError([&] { report::PlotHeatMap({{1, 2}}, {{"1", "2"}}, png, o); }, "not one value row per row label");
  ExpectInputError([&] { report::PlotHeatMap({{1, 2}, {3, 4}}, {{"1", "2"}, {"3", "4"}}, png, o); },
                   "has not one value per column");
  fs::remove_all(dir);
}

}  // namespace
}  // namespace uavpursuit::study
