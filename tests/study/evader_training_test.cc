// Training a learned evader by the cross-entropy method (study/evader_training.h): seeded (the same file
// with 1 or 2 threads), restartable (stopped and resumed = straight through), it improves on its starting
// net against a rule, and bad options or a state of other options are refused with one line.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include "uavpursuit/common/atomic_file.h"
#include "uavpursuit/common/error.h"
#include "uavpursuit/env/learned_evader.h"
#include "uavpursuit/study/evader_training.h"
#include "../test_util.h"

namespace uavpursuit::study {
namespace {

env::Scenario Fan() {
  env::Scenario sc = test::ShippedScenario("3v1_fan");
  sc.time_limit_s = 40;  // short episodes: an escape is a timeout
  return sc;
}

EvaderTrainingOptions Tiny(const std::string& name) {
  EvaderTrainingOptions o;
  o.generations = 4;
  o.population = 8;
  o.elites = 3;
  o.episodes = 6;
  o.validation_episodes = 12;
  o.hidden = 4;
  o.seed = 3;
  o.threads = 1;
  o.out_dir = test::FreshTempDir("evader_training_" + name);
  return o;
}

// progress.csv without its wall-time column.
std::string Rows(const std::string& dir) {
  std::istringstream in(ReadFile(dir + "/progress.csv"));
  std::string line, out;
  while (std::getline(in, line)) out += line.substr(0, line.rfind(',')) + "\n";
  return out;
}

TEST(EvaderTrainingTest, SeededWhateverTheThreadsAndResumesExactly) {
  const env::Scenario sc = Fan();
  EvaderTrainingOptions a = Tiny("a");
  const EvaderTrainingResult ra = TrainEvader(sc, a);
  EXPECT_EQ(ra.generations_done, 4);
  EvaderTrainingOptions b = Tiny("b");
  b.threads = 2;
  TrainEvader(sc, b);
  EXPECT_EQ(ReadFile(a.out_dir + "/evader.json"), ReadFile(b.out_dir + "/evader.json"));
  EXPECT_EQ(Rows(a.out_dir), Rows(b.out_dir));
  EvaderTrainingOptions c = Tiny("c");
  c.stop_after = 2;
  EXPECT_EQ(TrainEvader(sc, c).generations_done, 2);
  c.stop_after = 0;
  try {
    TrainEvader(sc, c);
    ADD_FAILURE() << "an existing training was overwritten without --resume";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("--resume"), std::string::npos) << e.what();
  }
  c.resume = true;
  {
    // A state whose checksum was removed (read with a warning, as a file from before checksums) is still
    // checked for what the search can write: a negative spread is refused, not resumed from.
    const std::string state = c.out_dir + "/state.json", kept = ReadFile(state);
    nlohmann::json j = nlohmann::json::parse(kept);
    j.erase("checksum");
    j["std"][0] = -5.0;
    WriteFileAtomic(state, j.dump());
    try {
      TrainEvader(sc, c);
      ADD_FAILURE() << "resumed from a negative spread";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("state.json: std: must be finite"), std::string::npos) << e.what();
    }
    j["std"][0] = 0.1;
    j["best_generation"] = 3e39;
    WriteFileAtomic(state, j.dump());
    EXPECT_THROW(TrainEvader(sc, c), InputError);
    WriteFileAtomic(state, kept);
  }
  EXPECT_EQ(TrainEvader(sc, c).generations_done, 4);
  EXPECT_EQ(ReadFile(a.out_dir + "/evader.json"), ReadFile(c.out_dir + "/evader.json"));
  EXPECT_EQ(Rows(a.out_dir), Rows(c.out_dir));
  // A resume of the finished training whose kept evader was lost or damaged writes it again, the same file.
  const std::string kept_evader = ReadFile(c.out_dir + "/evader.json");
  WriteFileAtomic(c.out_dir + "/evader.json", "junk");
  EXPECT_EQ(TrainEvader(sc, c).generations_done, 4);
  EXPECT_EQ(ReadFile(c.out_dir + "/evader.json"), kept_evader);
  std::filesystem::remove(c.out_dir + "/evader.json");
  TrainEvader(sc, c);
  EXPECT_EQ(ReadFile(c.out_dir + "/evader.json"), kept_evader);
  // Other options on the same directory: refused, naming what it was trained with.
  c.population = 9;
  try {
    TrainEvader(sc, c);
    ADD_FAILURE() << "resumed with other options";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("population=8"), std::string::npos) << e.what();
  }
  // The file flies: a valid evader file of the options' size.
  const env::EvaderNet net = env::LoadEvaderFile(a.out_dir + "/evader.json");
  EXPECT_EQ(net.hidden, 4);
}

TEST(EvaderTrainingTest, ImprovesOnItsStartingNetAgainstIntercept) {
  EvaderTrainingOptions o = Tiny("improves");
  o.generations = 8;
  o.population = 16;
  o.elites = 4;
  o.episodes = 8;
  o.validation_episodes = 40;
  o.init_std = 0.3;
  const EvaderTrainingResult r = TrainEvader(Fan(), o);
  std::istringstream in(ReadFile(o.out_dir + "/progress.csv"));
  std::string header, first;
  std::getline(in, header);
  std::getline(in, first);
  // The best validated mean is at least the first generation's (kept by validation), and the elites of the
  // last generation beat the population mean (selection works).
  EXPECT_GE(r.best_validation_score, std::stod(first.substr(first.find(',', first.find(',', first.find(',') + 1) + 1) + 1)));
  EXPECT_GT(r.last.elite_score, r.last.mean_score);
}

// A pool scores each net by the mean over its pursuers: the same pursuer twice is that pursuer alone (the
// same generations, bit for bit), another one in the pool changes the search.
TEST(EvaderTrainingTest, APoolScoresTheMeanOverItsPursuers) {
  const env::Scenario sc = Fan();
  EvaderTrainingOptions one = Tiny("pool_one"), twice = Tiny("pool_twice"), two = Tiny("pool_two");
  twice.pursuers = {"intercept", "intercept"};
  two.pursuers = {"intercept", "pn"};
  TrainEvader(sc, one);
  TrainEvader(sc, twice);
  TrainEvader(sc, two);
  EXPECT_EQ(Rows(one.out_dir), Rows(twice.out_dir));
  EXPECT_NE(Rows(one.out_dir), Rows(two.out_dir));
  env::EvaderFileInfo info;
  env::LoadEvaderFile(two.out_dir + "/evader.json", &info);
  EXPECT_EQ(info.trained_against, "intercept + pn");
}

TEST(EvaderTrainingTest, BadOptionsAreOneLine) {
  const env::Scenario sc = Fan();
  auto expect = [&](EvaderTrainingOptions o, const std::string& needle) {
    try {
      TrainEvader(sc, o);
      ADD_FAILURE() << needle;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
      EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos);
    }
  };
  EvaderTrainingOptions o = Tiny("bad");
  o.elites = 8;
  expect(o, "--elites");
  o = Tiny("bad2");
  o.population = 1;
  expect(o, "--population");
  o = Tiny("bad3");
  o.pursuers = {"intercept", "no_such_rule"};
  expect(o, "--pursuers");
  o = Tiny("bad4");
  o.init_std = 0;
  expect(o, "--init-std");
}

}  // namespace
}  // namespace uavpursuit::study
