// extends: (a base experiment file merged under the file's keys, methods by name) and the command line's
// --set / --seeds (ExperimentOverrides): what they resolve to, and errors that name the source of the key.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <string>
#include <vector>

#include "uavpursuit/common/atomic_file.h"
#include "uavpursuit/common/error.h"
#include "uavpursuit/study/experiment.h"

namespace uavpursuit::study {
namespace {

namespace fs = std::filesystem;

class ExperimentExtendsTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("uavp_extends_test_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_ / "sub");
    const std::string src = UAVP_SOURCE_DIR;
    Write("base.yaml", "title: base\n"
                       "scenarios:\n"
                       "  - {name: 3v1_fan, file: " + src + "/scenarios/3v1_fan.yaml, episodes: 100}\n"
                       "  - {name: 5v2, file: " + src + "/scenarios/5v2.yaml, episodes: 200}\n"
                       "methods:\n"
                       "  - {name: brnn, algo: brnn, config: brnn_local.yaml, overrides: {steps_per_update: 8}}\n"
                       "  - {name: maddpg, algo: maddpg, overrides: {steps_per_update: 8}}\n"
                       "  - {name: heuristic, algo: heuristic}\n"
                       "seeds: [1]\n"
                       "eval: {episodes: 50, seed: 7}\n");
    // Beside the base only: a relative path in a base resolves beside the base.
    Write("brnn_local.yaml", "algo: brnn\nbatch_size: 64\n");
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string Write(const std::string& name, const std::string& text) {
    const std::string p = (dir_ / name).string();
    WriteFileAtomic(p, text);
    return p;
  }
  // The InputError message of loading `name` (fails the test if it loads).
  std::string Error(const std::string& name, const ExperimentOverrides& ov = {}) {
    try {
      LoadExperimentConfig((dir_ / name).string(), ov);
    } catch (const InputError& e) {
      return e.what();
    }
    ADD_FAILURE() << name << " loaded";
    return "";
  }
  static const MethodEntry& Method(const ExperimentConfig& c, const std::string& name) {
    for (const auto& m : c.methods)
      if (m.name == name) return m;
    throw std::runtime_error("no method " + name);
  }
  fs::path dir_;
};

TEST_F(ExperimentExtendsTest, ChildKeysMergeOverTheBase) {
  const std::string child = Write("sub/child.yaml",
                                  "extends: ../base.yaml\n"
                                  "title: child\n"
                                  "seeds: [2, 3]\n"
                                  "eval: {seed: 9}\n"
                                  "methods:\n"
                                  "  - {name: brnn, overrides: {replay_capacity: 5000}}\n"
                                  "  - {name: maddpg, drop: true}\n"
                                  "  - {name: brnn_b, algo: brnn}\n");
  const ExperimentConfig c = LoadExperimentConfig(child);
  EXPECT_EQ(c.title, "child");
  EXPECT_EQ(c.seeds, (std::vector<int>{2, 3}));           // a list replaces
  EXPECT_EQ(c.eval_episodes, 50);                          // a map merges key by key
  EXPECT_EQ(c.eval_seed, 9u);
  ASSERT_EQ(c.scenarios.size(), 2u);                       // inherited
  ASSERT_EQ(c.methods.size(), 3u);                         // maddpg dropped, brnn_b appended
  EXPECT_EQ(c.methods[0].name, "brnn");
  EXPECT_EQ(c.methods[1].name, "heuristic");
  EXPECT_EQ(c.methods[2].name, "brnn_b");
  EXPECT_EQ(c.methods[0].config.steps_per_update, 8);      // the base's override stays ...
  EXPECT_EQ(c.methods[0].config.replay_capacity, 5000);    // ... the child's is added
  EXPECT_EQ(c.methods[0].config.batch_size, 64);           // config: resolved beside the base
  EXPECT_EQ(c.reference, "brnn");

  // A chain: the grandchild over the child over the base.
  const std::string grand = Write("grand.yaml", "extends: sub/child.yaml\nseeds: [4]\n");
  const ExperimentConfig g = LoadExperimentConfig(grand);
  EXPECT_EQ(g.seeds, std::vector<int>{4});
  EXPECT_EQ(g.title, "child");
  EXPECT_EQ(g.methods.size(), 3u);
  EXPECT_EQ(g.methods[0].config.replay_capacity, 5000);

  // A file that only adds seeds resolves to the base with those seeds.
  Write("two_seeds.yaml", "extends: base.yaml\nseeds: [1, 2]\n");
  ExperimentConfig base = LoadExperimentConfig((dir_ / "base.yaml").string());
  base.seeds = {1, 2};
  EXPECT_EQ(LoadExperimentConfig((dir_ / "two_seeds.yaml").string()).Resolved(), base.Resolved());
}

// Dropping a method that is not the last one keeps every other entry as it was, in order (the entries are
// yaml-cpp nodes, whose assignment rebinds shared data: erasing by shifting them once duplicated the later ones).
TEST_F(ExperimentExtendsTest, DroppingTheFirstMethodKeepsTheOthersInOrder) {
  Write("drop_first.yaml", "extends: base.yaml\nmethods: [{name: brnn, drop: true}, {name: pn, algo: pn}]\n");
  const ExperimentConfig c = LoadExperimentConfig((dir_ / "drop_first.yaml").string());
  ASSERT_EQ(c.methods.size(), 3u);
  EXPECT_EQ(c.methods[0].name, "maddpg");
  EXPECT_EQ(c.methods[0].algo, "maddpg");
  EXPECT_EQ(c.methods[0].config.steps_per_update, 8);
  EXPECT_EQ(c.methods[1].name, "heuristic");
  EXPECT_EQ(c.methods[1].algo, "heuristic");
  EXPECT_EQ(c.methods[2].name, "pn");
  Write("drop_middle.yaml", "extends: base.yaml\nmethods: [{name: maddpg, drop: true}]\n");
  const ExperimentConfig m = LoadExperimentConfig((dir_ / "drop_middle.yaml").string());
  ASSERT_EQ(m.methods.size(), 2u);
  EXPECT_EQ(m.methods[0].name, "brnn");
  EXPECT_EQ(m.methods[1].name, "heuristic");
}

TEST_F(ExperimentExtendsTest, ErrorsNameTheFileTheKeyCameFrom) {
  // A bad key in the base is named in the base, one in the child in the child.
  Write("bad_base.yaml", "extends: base.yaml\neval: {episodes: 0}\n");
  Write("bad_grand.yaml", "extends: bad_base.yaml\ntitle: x\n");
  EXPECT_NE(Error("bad_grand.yaml").find((dir_ / "bad_base.yaml").string() + ": eval.episodes = 0: must be >= 1"),
            std::string::npos)
      << Error("bad_grand.yaml");
  Write("unknown.yaml", "extends: base.yaml\nseedz: [1]\n");
  EXPECT_NE(Error("unknown.yaml").find((dir_ / "unknown.yaml").string() + ": seedz: unknown key"), std::string::npos)
      << Error("unknown.yaml");
  // Overrides merged from both files (the training config parses them together): named
  // "<child> (after extends: <base>)".
  Write("bad_override.yaml", "extends: base.yaml\nmethods: [{name: brnn, overrides: {lr_actor: -1}}]\n");
  const std::string merged = Error("bad_override.yaml");
  EXPECT_EQ(merged.rfind((dir_ / "bad_override.yaml").string() + " (after extends: " + (dir_ / "base.yaml").string() +
                             "): methods[0].overrides",
                         0),
            0u)
      << merged;
  EXPECT_NE(merged.find("lr_actor"), std::string::npos) << merged;
  // Dropping a method the base does not have; a drop without extends; a missing base; a cycle.
  Write("drop.yaml", "extends: base.yaml\nmethods: [{name: ppo, drop: true}]\n");
  EXPECT_NE(Error("drop.yaml").find("methods[0].name = ppo: no such method to drop (base methods: brnn, maddpg"),
            std::string::npos)
      << Error("drop.yaml");
  Write("drop_alone.yaml", "methods: [{name: brnn, drop: true}]\n");
  EXPECT_NE(Error("drop_alone.yaml").find("methods[0].drop: only in a file with extends:"), std::string::npos);
  Write("missing.yaml", "extends: nope.yaml\n");
  EXPECT_NE(Error("missing.yaml").find("missing.yaml: extends = nope.yaml: no such file"), std::string::npos);
  Write("a.yaml", "extends: b.yaml\n");
  Write("b.yaml", "extends: a.yaml\n");
  const std::string cycle = Error("a.yaml");
  EXPECT_NE(cycle.find("extends cycle"), std::string::npos) << cycle;
  EXPECT_NE(cycle.find("a.yaml -> "), std::string::npos) << cycle;
  EXPECT_NE(cycle.find("b.yaml -> "), std::string::npos) << cycle;
  Write("self.yaml", "extends: self.yaml\n");
  EXPECT_NE(Error("self.yaml").find("extends cycle"), std::string::npos);
}

TEST_F(ExperimentExtendsTest, SetAndSeedsChangeTheResolvedConfig) {
  const std::string base = (dir_ / "base.yaml").string();
  const ExperimentConfig c = LoadExperimentConfig(
      base, {{"eval.episodes=20", "title=other", "methods.brnn.overrides.replay_capacity=7000",
              "methods.maddpg.overrides.reward.encircle_shaping=potential", "scenarios.5v2.episodes=30",
              "seeds=[5, 6, 7]"},
             "3,4"});
  EXPECT_EQ(c.eval_episodes, 20);
  EXPECT_EQ(c.eval_seed, 7u);
  EXPECT_EQ(c.title, "other");
  EXPECT_EQ(Method(c, "brnn").config.replay_capacity, 7000);
  EXPECT_EQ(Method(c, "brnn").config.steps_per_update, 8);  // the file's overrides stay
  EXPECT_EQ(Method(c, "maddpg").config.reward.encircle_shaping, env::EncircleShaping::kPotential);
  EXPECT_EQ(c.scenarios[1].episodes, 30);
  EXPECT_EQ(c.seeds, (std::vector<int>{3, 4}));  // --seeds after --set
  const ExperimentConfig plain = LoadExperimentConfig(base);
  EXPECT_FALSE(SameResolvedExperiment(plain.Resolved(), "plain", c.Resolved()));
  ExperimentConfig seeded = plain;
  seeded.seeds = {3, 4};
  EXPECT_EQ(LoadExperimentConfig(base, {{}, "3,4"}).Resolved(), seeded.Resolved());
}

TEST_F(ExperimentExtendsTest, BadSetNamesTheEntry) {
  auto set_error = [&](const std::string& kv) { return Error("base.yaml", {{kv}, ""}); };
  EXPECT_NE(set_error("evl.episodes=3").find("--set evl.episodes=3: evl: unknown key"), std::string::npos)
      << set_error("evl.episodes=3");
  EXPECT_NE(set_error("eval.episods=3").find("--set eval.episods=3"), std::string::npos);
  EXPECT_NE(set_error("eval.episodes=many").find("--set eval.episodes=many: eval.episodes = many: must be an integer"),
            std::string::npos)
      << set_error("eval.episodes=many");
  EXPECT_NE(set_error("methods.ppo.overrides.lr_actor=1")
                .find("--set methods.ppo.overrides.lr_actor=1: methods has no entry named 'ppo' (names: brnn, maddpg, "
                      "heuristic)"),
            std::string::npos)
      << set_error("methods.ppo.overrides.lr_actor=1");
  const std::string override_error = set_error("methods.brnn.overrides.lr_actor=-1");
  EXPECT_EQ(override_error.rfind("--set methods.brnn.overrides.lr_actor=-1 (over ", 0), 0u) << override_error;
  EXPECT_NE(override_error.find("lr_actor"), std::string::npos) << override_error;
  EXPECT_NE(set_error("title").find("--set title: expected KEY=VALUE"), std::string::npos);
  EXPECT_NE(set_error("title.x=1").find("--set title.x=1: title is not a map"), std::string::npos);
  EXPECT_NE(set_error("methods=[]").find("--set methods=[]: methods: must be a non-empty list"), std::string::npos)
      << set_error("methods=[]");
  EXPECT_NE(set_error("extends=x.yaml").find("cannot be set"), std::string::npos);
  EXPECT_NE(Error("base.yaml", {{}, "1,x"}).find("--seeds 1,x: must be a comma-separated list"), std::string::npos);
  EXPECT_NE(Error("base.yaml", {{}, "2,2"}).find("--seeds 2,2: seeds: seeds must be distinct"), std::string::npos)
      << Error("base.yaml", {{}, "2,2"});
}

// Scenario, method and transfer-target names name folders under --out: none may reach outside it.
TEST_F(ExperimentExtendsTest, NamesThatWouldLeaveTheOutputDirectoryAreErrors) {
  const std::string src = UAVP_SOURCE_DIR;
  const std::string fan = src + "/scenarios/3v1_fan.yaml";
  auto with = [&](const std::string& scenario, const std::string& method, const std::string& target) {
    Write("names.yaml", "scenarios:\n  - {name: " + scenario + ", file: " + fan + ", episodes: 1, transfer: [{file: " +
                            fan + ", name: " + target + "}]}\nmethods:\n  - {name: " + method + ", algo: pn}\n");
    return Error("names.yaml");
  };
  for (const std::string bad : {"'../../escape'", "'..'", "'a/b'", "''", "'a b'"}) {
    EXPECT_NE(with(bad, "m", "t").find("scenarios[0].name"), std::string::npos) << bad << ": " << with(bad, "m", "t");
    EXPECT_NE(with("s", bad, "t").find("methods[0].name"), std::string::npos) << bad << ": " << with("s", bad, "t");
    EXPECT_NE(with("s", "m", bad).find("name"), std::string::npos) << bad;
    EXPECT_NE(with("s", "m", bad).find("it names a folder"), std::string::npos) << bad << ": " << with("s", "m", bad);
  }
  Write("names.yaml", "scenarios:\n  - {name: s.v2-x_1, file: " + fan + ", episodes: 1}\nmethods:\n  - {name: m, algo: pn}\n");
  EXPECT_NO_THROW(LoadExperimentConfig((dir_ / "names.yaml").string()));
}

}  // namespace
}  // namespace uavpursuit::study
