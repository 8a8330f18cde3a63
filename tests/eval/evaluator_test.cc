// Evaluation summary statistics, trajectory CSV, UAV names.
#include "uavpursuit/eval/evaluator.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "uavpursuit/common/atomic_file.h"
#include "uavpursuit/common/error.h"
#include "uavpursuit/common/integrity.h"
#include "uavpursuit/common/rng.h"
#include "uavpursuit/eval/episodes_csv.h"
#include "uavpursuit/policy/heuristic.h"

namespace uavpursuit::eval {
namespace {

EpisodeResult Ep(env::Outcome o, double capture_time, int collisions = 0, int crashes = 0, double reward = 0) {
  EpisodeResult r;
  r.stats.outcome = o;
  r.stats.capture_time_s = capture_time;
  r.stats.collisions = collisions;
  r.stats.crashes = crashes;
  r.stats.team_reward = reward;
  return r;
}

env::Scenario Fan() { return env::LoadScenario(std::string(UAVP_SOURCE_DIR) + "/scenarios/3v1_fan.yaml"); }

TEST(SummarizeTest, HandMadeResults) {
  using env::Outcome;
  // 3 successes (10, 20, 60 s), a timeout and a numerical failure with bogus capture times that must be
  // ignored, and a pursuers-lost episode.
  const std::vector<EpisodeResult> eps = {
      Ep(Outcome::kSuccess, 10, 1, 0, 30), Ep(Outcome::kSuccess, 20, 0, 1, 20), Ep(Outcome::kSuccess, 60, 0, 0, 10),
      Ep(Outcome::kTimeout, 999, 2, 0, -5), Ep(Outcome::kNumericalFailure, 888, 0, 0, 0),
      Ep(Outcome::kPursuersLost, 777, 3, 2, -15)};
  const EvalSummary s = Summarize(eps);
  EXPECT_EQ(s.episodes, 6);
  EXPECT_EQ(s.successes, 3);
  EXPECT_DOUBLE_EQ(s.success_rate, 0.5);
  EXPECT_GT(s.success_ci95[0], 0.0);
  EXPECT_LT(s.success_ci95[0], s.success_rate);
  EXPECT_GT(s.success_ci95[1], s.success_rate);
  EXPECT_LT(s.success_ci95[1], 1.0);
  EXPECT_NEAR(s.success_ci95[0] + s.success_ci95[1], 1.0, 1e-12) << "Wilson is symmetric at p = 0.5";
  EXPECT_DOUBLE_EQ(s.mean_capture_time_s, 30.0);
  EXPECT_DOUBLE_EQ(s.median_capture_time_s, 20.0);
  EXPECT_LT(s.capture_time_ci95[0], 30.0);
  EXPECT_GT(s.capture_time_ci95[1], 30.0);
  EXPECT_EQ(s.timeouts, 1);
  EXPECT_EQ(s.numerical_failures, 1);
  EXPECT_EQ(s.pursuers_lost, 1);
  EXPECT_DOUBLE_EQ(s.collisions_per_episode, 1.0);
  EXPECT_DOUBLE_EQ(s.crashes_per_episode, 0.5);
  EXPECT_DOUBLE_EQ(s.mean_team_reward, 40.0 / 6);
}

TEST(SummarizeTest, EvenCountMedianAndNoSuccesses) {
  using env::Outcome;
  const EvalSummary even = Summarize({Ep(Outcome::kSuccess, 10), Ep(Outcome::kSuccess, 30),
                                      Ep(Outcome::kSuccess, 20), Ep(Outcome::kSuccess, 40)});
  EXPECT_DOUBLE_EQ(even.median_capture_time_s, 25.0);
  EXPECT_DOUBLE_EQ(even.success_rate, 1.0);
  EXPECT_DOUBLE_EQ(even.success_ci95[1], 1.0);
  EXPECT_LT(even.success_ci95[0], 1.0);
  const EvalSummary none = Summarize({Ep(Outcome::kTimeout, 0), Ep(Outcome::kTimeout, 0)});
  EXPECT_EQ(none.successes, 0);
  EXPECT_EQ(none.success_ci95[0], 0.0);
  EXPECT_GT(none.success_ci95[1], 0.0);
  EXPECT_TRUE(std::isnan(none.mean_capture_time_s));
  EXPECT_TRUE(std::isnan(none.median_capture_time_s));
  EXPECT_EQ(none.timeouts, 2);
  const EvalSummary empty = Summarize({});
  EXPECT_EQ(empty.episodes, 0);
  EXPECT_EQ(empty.success_rate, 0.0);
}

TEST(TrajectoryCsvTest, HeaderAndRows) {
  const env::Scenario sc = Fan();
  std::vector<TrajectoryRow> rows;
  for (int t = 0; t < 5; ++t)
    for (int k = 0; k < 4; ++k)
      rows.push_back(TrajectoryRow{0, 0.25 * t, k, 1.0 * k, 2.0 * t, 1500, 60, env::Status::kActive});
  rows.back().status = env::Status::kCaptured;
  const std::string dir = ::testing::TempDir() + "uavp_eval_csv_test";
  MakeDirs(dir);
  const std::string path = dir + "/traj.csv";
  WriteTrajectoryCsv(path, sc, rows);
  std::ifstream in(path);
  ASSERT_TRUE(in);
  std::string line;
  std::vector<std::string> lines;
  while (std::getline(in, line)) lines.push_back(line);
  ASSERT_EQ(lines.size(), rows.size() + 1);
  // The first version's nine columns, then the added ones (report/trajectory_csv.h).
  EXPECT_EQ(lines[0], "episode,t_s,uav,role,x_m,y_m,z_m,v_mps,status,gamma_deg,psi_deg,bank_deg,target_dist_m,threat,"
                      "links,scenario");
  EXPECT_EQ(lines[1], "0,0,PUAV1,pursuer,0,0,1500,60,active,0,0,0,0,,0,3v1_fan");
  EXPECT_EQ(lines.back(), "0,1,EUAV1,evader,3,8,1500,60,captured,0,0,0,0,,0,3v1_fan");
  for (size_t i = 1; i < lines.size(); ++i) EXPECT_EQ(std::count(lines[i].begin(), lines[i].end(), ','), 15);
  std::filesystem::remove_all(dir);
}

TEST(TrajectoryCsvTest, EvaluateRecordsEveryLiveUavOncePerDecision) {
  const env::Scenario sc = Fan();
  const env::RewardConfig reward;
  policy::HeuristicPolicy pol;
  EvalOptions opt;
  opt.episodes = 3;
  opt.seed = 5;
  opt.threads = 1;
  opt.record_episodes = 2;
  const EvalRun run = Evaluate(sc, reward, pol, opt);
  ASSERT_EQ(run.episodes.size(), 3u);
  // Replay both recorded episodes: a row per UAV at the start, then after every decision one per UAV that
  // was live before it (a UAV removed in a decision writes its final row, then no more).
  size_t expected = 0;
  for (int e = 0; e < 2; ++e) {
    env::PursuitEnv env(&sc, &reward);
    env.Reset(DeriveSeed(opt.seed, e));
    EXPECT_EQ(env.state().seed, run.episodes[e].seed);
    expected += 4;
    std::vector<float> a(3 * env::kActionDim), r(3);
    while (!env.done()) {
      for (env::Status s : env.state().status) expected += s == env::Status::kActive;
      policy::HeuristicActions(env, a.data());
      env.Step(a.data(), r.data());
    }
    EXPECT_EQ(env.stats().decisions, run.episodes[e].stats.decisions);
  }
  EXPECT_EQ(run.trajectory.size(), expected);
  for (const auto& r : run.trajectory) EXPECT_LT(r.episode, 2);
  EXPECT_EQ(run.trajectory.front().t_s, 0.0);
}

TEST(StartFingerprintTest, NamesTheInitialConditionNotWhatFollows) {
  const env::Scenario sc = Fan();
  const env::RewardConfig reward;
  policy::HeuristicPolicy pol;
  EvalOptions opt;
  opt.episodes = 4;
  opt.seed = 5;
  opt.threads = 1;
  const EvalRun run = Evaluate(sc, reward, pol, opt);
  for (int e = 0; e < opt.episodes; ++e) {
    env::PursuitEnv env(&sc, &reward);
    env.Reset(DeriveSeed(opt.seed, e));
    EXPECT_EQ(run.episodes[e].start, env::StartFingerprint(env.state())) << e;
    EXPECT_NE(run.episodes[e].start, 0u);
    if (e > 0) {
      EXPECT_NE(run.episodes[e].start, run.episodes[e - 1].start);
    }
  }
  // Another evader model flies from the same starts; moved evaders start elsewhere.
  env::Scenario gap = sc;
  gap.evader_model = env::EvaderModelKind::kGapSeeking;
  env::Scenario moved = sc;
  moved.init.evader_center_m[0] += 1.0;
  const EvalRun run_gap = Evaluate(gap, reward, pol, opt);
  const EvalRun run_moved = Evaluate(moved, reward, pol, opt);
  for (int e = 0; e < opt.episodes; ++e) {
    EXPECT_EQ(run_gap.episodes[e].start, run.episodes[e].start) << e;
    EXPECT_NE(run_moved.episodes[e].start, run.episodes[e].start) << e;
  }
}

TEST(EpisodesCsvTest, StartFingerprintsRoundTripAndOlderFilesReadWithout) {
  const std::string dir = (std::filesystem::temp_directory_path() / "uavp_episodes_csv_test").string();
  std::filesystem::create_directories(dir);
  std::vector<EpisodeResult> eps = {Ep(env::Outcome::kSuccess, 12.5, 1, 0, 3.25), Ep(env::Outcome::kTimeout, 0)};
  eps[0].seed = 11, eps[0].start = 0x0123456789abcdefULL;
  eps[1].episode = 1, eps[1].seed = 12, eps[1].start = 0x42;
  WriteEpisodesCsv(dir + "/e.csv", eps);
  const std::vector<EpisodeResult> back = ReadEpisodesCsv(dir + "/e.csv");
  ASSERT_EQ(back.size(), 2u);
  EXPECT_EQ(back[0].start, 0x0123456789abcdefULL);
  EXPECT_EQ(back[1].start, 0x42u);
  EXPECT_EQ(back[1].seed, 12u);
  // A file with the column and no checksum beside it: refused (its checksum was removed), not read unverified.
  try {
    ReadVerifiedEpisodesCsv(dir + "/e.csv");
    ADD_FAILURE() << "read without its checksum";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("e.csv: its checksum file"), std::string::npos) << e.what();
  }
  const std::string fan = std::string(UAVP_SOURCE_DIR) + "/scenarios/3v1_fan.yaml";
  const std::string policy = std::string(UAVP_SOURCE_DIR) + "/models/3v1_fan/brnn/policy.pt";
  WriteEpisodesCsvWithChecksum(dir + "/v.csv", eps, {"3v1_fan", fan, "abc", policy});
  EpisodesProvenance made_on;
  EXPECT_EQ(ReadVerifiedEpisodesCsv(dir + "/v.csv", &made_on).size(), 2u);
  EXPECT_EQ(made_on.scenario, "3v1_fan");
  EXPECT_EQ(made_on.scenario_file_sha256, Sha256OfFile(fan));
  EXPECT_EQ(made_on.scenario_digest, "abc");
  EXPECT_EQ(made_on.policy_sha256, Sha256OfFile(policy));
  EXPECT_EQ(made_on.episodes_csv_sha256, Sha256OfFile(dir + "/v.csv"));
  const auto write = [&](const std::string& text) {
    WriteFileAtomic(dir + "/f.csv", text);
    return dir + "/f.csv";
  };
  const std::string old_header = "episode,seed,outcome,success,capture_time_s,collisions,crashes,team_reward\n";
  const std::vector<EpisodeResult> old = ReadEpisodesCsv(write(old_header + "0,11,success,1,12.5,0,0,1\n"));
  ASSERT_EQ(old.size(), 1u);
  EXPECT_EQ(old[0].start, 0u);
  const std::string header = "episode,seed,outcome,success,capture_time_s,collisions,crashes,team_reward,start\n";
  for (const std::string bad : {"0,11,success,1,12.5,0,0,1,0123\n", "0,11,success,1,12.5,0,0,1,0000000000000000\n",
                                "0,11,success,1,12.5,0,0,1,0123456789ABCDEF\n", "0,11,success,1,12.5,0,0,1\n",
                                "0,11,success,1,nan,0,0,1,\n", "0,11,success,1,-2,0,0,1,\n", "0,11,timeout,0,5,0,0,1,\n",
                                "0,11,success,1,12.5,0,0,1,,\n", "0,11,success,1,12.5,0,0,1,\n"}) {
    try {
      ReadEpisodesCsv(write(header + bad));
      ADD_FAILURE() << "accepted " << bad;
    } catch (const InputError& e) {
      EXPECT_EQ(std::string(e.what()).rfind(dir + "/f.csv:2: ", 0), 0u) << e.what();
    }
  }
  std::filesystem::remove_all(dir);
}

TEST(UavNameTest, PursuersThenEvaders) {
  const env::Scenario sc = Fan();
  EXPECT_EQ(UavName(sc, 0), "PUAV1");
  EXPECT_EQ(UavName(sc, 2), "PUAV3");
  EXPECT_EQ(UavName(sc, 3), "EUAV1");
}

}  // namespace
}  // namespace uavpursuit::eval
