// The trajectory CSV's added columns (attitude, distance to target, threat level, links, scenario) as
// Evaluate records them and ReadTrajectoryCsv reads them back; the reader's one-line errors.
#include "uavpursuit/report/trajectory_csv.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <map>
#include <string>

#include "uavpursuit/common/atomic_file.h"
#include "uavpursuit/common/error.h"
#include "uavpursuit/env/evader.h"
#include "uavpursuit/eval/evaluator.h"
#include "uavpursuit/policy/heuristic.h"
#include "../test_util.h"

namespace uavpursuit::eval {
namespace {

using report::kTrajectoryCsvHeader;
using report::kTrajectoryCsvHeaderV1;
using report::ReadTrajectoryCsv;
using report::TrajectoryCsvRow;
using report::TrajectoryCsvVersions;

env::Scenario Load(const std::string& name) { return test::ShippedScenario(name); }

class TrajectoryCsvReadTest : public ::testing::Test {
 protected:
  void SetUp() override {
    // One directory per test: ctest runs the tests of a fixture in parallel processes.
    dir_ = ::testing::TempDir() + "uavp_traj_csv_test_" + ::testing::UnitTest::GetInstance()->current_test_info()->name();
    MakeDirs(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string Write(const std::string& name, const std::string& text) {
    const std::string p = dir_ + "/" + name;
    WriteFileAtomic(p, text);
    return p;
  }
  std::string Record(const env::Scenario& sc, const std::string& name, uint64_t seed) {
    const env::RewardConfig reward;
    policy::HeuristicPolicy pol;
    EvalOptions opt;
    opt.episodes = 1;
    opt.seed = seed;
    opt.threads = 1;
    opt.record_episodes = 1;
    const EvalRun run = Evaluate(sc, reward, pol, opt);
    const std::string p = dir_ + "/" + name;
    WriteTrajectoryCsv(p, sc, run.trajectory);
    return p;
  }
  std::string dir_;
};

void ExpectError(const std::string& path, const std::string& needle) {
  try {
    ReadTrajectoryCsv(path);
    ADD_FAILURE() << "no InputError for " << path;
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos) << "one line: " << e.what();
  }
}

TEST_F(TrajectoryCsvReadTest, RecordedColumnsAreConsistent) {
  const env::Scenario sc = Load("3v1_fan");
  const auto rows = ReadTrajectoryCsv(Record(sc, "fan.csv", 3));
  ASSERT_GT(rows.size(), 40u);
  std::map<double, std::map<std::string, const TrajectoryCsvRow*>> by_t;
  for (const auto& r : rows) by_t[r.t_s][r.uav] = &r;
  int evader_rows = 0;
  for (const auto& r : rows) {
    EXPECT_EQ(r.scenario, "3v1_fan");
    EXPECT_LE(std::fabs(r.gamma_deg), std::max(sc.pursuer_type.max_gamma_rad, sc.evader_type.max_gamma_rad) * 180 / M_PI + 1e-6);
    EXPECT_LE(std::fabs(r.psi_deg), 180.0);
    if (r.role == "evader") {
      ++evader_rows;
      // Table 1 level at the recorded distance, which is the distance to the nearest pursuer of that row.
      ASSERT_TRUE(std::isfinite(r.target_dist_m));
      EXPECT_EQ(r.threat, sc.threat_levels[env::ThreatLevelIndex(sc, r.target_dist_m)].name);
      double nearest = 1e300;
      for (const auto& [name, p] : by_t[r.t_s])
        if (p->role == "pursuer")
          nearest = std::min(nearest, std::hypot(p->x_m - r.x_m, p->y_m - r.y_m, p->z_m - r.z_m));
      EXPECT_NEAR(r.target_dist_m, nearest, 1e-3);
      EXPECT_EQ(r.links, 0u);
    } else {
      EXPECT_EQ(r.threat, "");
      // The perfect channel: every live teammate's state, every decision.
      if (r.status == "active") {
        unsigned long long want = 0;
        for (int m = 0; m < 3; ++m) {
          const std::string mate = "PUAV" + std::to_string(m + 1);
          if (r.uav != mate && by_t[r.t_s].count(mate) && by_t[r.t_s].at(mate)->status == "active") want |= 1ull << m;
        }
        EXPECT_EQ(r.links, want) << r.uav << " at " << r.t_s;
      }
    }
  }
  EXPECT_GT(evader_rows, 10);
  // The heuristic captures in this episode (after two pursuers collided): the evader's last row says so, at a
  // distance within the capture radius plus what the pair flew in the rest of the substep.
  const TrajectoryCsvRow& last = *by_t.rbegin()->second.at("EUAV1");
  EXPECT_EQ(last.status, "captured");
  EXPECT_LT(last.target_dist_m, sc.capture_radius_m + 0.05 * 2 * 100);
  EXPECT_EQ(by_t.at(36.75).at("PUAV1")->status, "collided");
}

TEST_F(TrajectoryCsvReadTest, LossyChannelDropsLinks) {
  env::Scenario sc = Load("3v1_fan");
  sc.comms = env::ParseCommsOverride("loss: 0.5", sc.comms, "test");
  const auto rows = ReadTrajectoryCsv(Record(sc, "lossy.csv", 3));
  int full = 0, partial = 0;
  for (const auto& r : rows) {
    if (r.role != "pursuer" || r.status != "active" || r.t_s == 0) continue;
    const int bits = __builtin_popcountll(r.links);
    EXPECT_LE(bits, 2);
    (bits == 2 ? full : partial)++;
  }
  EXPECT_GT(full, 10);
  EXPECT_GT(partial, 10) << "half the messages are lost";
}

TEST_F(TrajectoryCsvReadTest, OneLineErrors) {
  const std::string h = std::string(kTrajectoryCsvHeader) + "\n";
  const std::string ok = "0,0,PUAV1,pursuer,0,0,1500,60,active,0,0,0,100,,0,3v1_fan\n";
  ExpectError(dir_ + "/missing.csv", "no such file");
  ExpectError(Write("empty.csv", ""), "empty.csv:1: empty file");
  ExpectError(Write("v1.csv", std::string(kTrajectoryCsvHeaderV1) + "\n0,0,PUAV1,pursuer,0,0,0,0,active\n"),
              "v1.csv:1: a trajectory CSV of an older uavpursuit");
  ExpectError(Write("other.csv", "episode,reward\n0,1\n"), "other.csv:1: header must be exactly");
  ExpectError(Write("header_only.csv", h), "no data rows");
  ExpectError(Write("cells.csv", h + ok + "0,0,PUAV2,pursuer,0,0\n"), "cells.csv:3: expected 16");
  ExpectError(Write("nan.csv", h + "0,0,PUAV1,pursuer,nan,0,1500,60,active,0,0,0,100,,0,3v1_fan\n"), "nan.csv:2: column x_m");
  ExpectError(Write("status.csv", h + "0,0,PUAV1,pursuer,0,0,1500,60,gone,0,0,0,100,,0,3v1_fan\n"), "status.csv:2: column status");
  ExpectError(Write("capt.csv", h + "0,0,PUAV1,pursuer,0,0,1500,60,captured,0,0,0,100,,0,3v1_fan\n"),
              "capt.csv:2: only an evader");
  ExpectError(Write("links.csv", h + "0,0,PUAV1,pursuer,0,0,1500,60,active,0,0,0,100,,-1,3v1_fan\n"), "links.csv:2: column links");
  ExpectError(Write("mixed.csv", h + ok + "0,0,PUAV2,pursuer,0,0,1500,60,active,0,0,0,100,,0,5v2\n"),
              "mixed.csv:3: scenario '5v2' differs");
  const auto rows = ReadTrajectoryCsv(Write("good.csv", h + ok + "0,0,EUAV1,evader,9,9,1500,50,active,1,2,3,,low,0,3v1_fan\n"));
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_TRUE(std::isnan(rows[1].target_dist_m));
  EXPECT_EQ(rows[1].threat, "low");
  EXPECT_EQ(rows[1].bank_deg, 3);
}

// `plot trajectory` also reads files of the first version: nine columns, the added fields at their defaults.
TEST_F(TrajectoryCsvReadTest, FirstVersionOnlyWhenAccepted) {
  const std::string v1 = Write("v1.csv", std::string(kTrajectoryCsvHeaderV1) +
                                             "\n0,0,PUAV1,pursuer,0,0,1500,60,active\n0,0.5,EUAV1,evader,1,2,3,50,captured\n");
  const auto rows = ReadTrajectoryCsv(v1, TrajectoryCsvVersions::kCurrentOrV1);
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[1].status, "captured");
  EXPECT_EQ(rows[1].z_m, 3);
  EXPECT_TRUE(std::isnan(rows[1].target_dist_m));
  EXPECT_EQ(rows[1].scenario, "");
  EXPECT_EQ(rows[1].line, 3u);
  EXPECT_THROW(ReadTrajectoryCsv(v1), InputError);
  // Accepting the first version does not relax anything else.
  const std::string bad = Write("v1_cells.csv", std::string(kTrajectoryCsvHeaderV1) + "\n0,0,PUAV1,pursuer,0,0,1500\n");
  try {
    ReadTrajectoryCsv(bad, TrajectoryCsvVersions::kCurrentOrV1);
    ADD_FAILURE() << "no InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("v1_cells.csv:2: expected 9"), std::string::npos) << e.what();
  }
  const std::string cur = Write("cur.csv", std::string(kTrajectoryCsvHeader) +
                                               "\n0,0,PUAV1,pursuer,0,0,1500,60,active,0,0,0,100,,0,3v1_fan\n");
  EXPECT_EQ(ReadTrajectoryCsv(cur, TrajectoryCsvVersions::kCurrentOrV1).at(0).scenario, "3v1_fan");
}

}  // namespace
}  // namespace uavpursuit::eval
