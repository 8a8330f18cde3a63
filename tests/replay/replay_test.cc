// The replay file: what BuildReplayHtml embeds (three.js, the viewer, the runs' data) and the input it refuses.
#include "uavpursuit/replay/replay.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "uavpursuit/common/atomic_file.h"
#include "uavpursuit/common/error.h"
#include "uavpursuit/env/comms.h"
#include "uavpursuit/eval/evaluator.h"
#include "uavpursuit/report/trajectory_csv.h"
#include "uavpursuit/policy/registry.h"

namespace uavpursuit::replay {
namespace {

const std::string kSrc = UAVP_SOURCE_DIR;

class ReplayTest : public ::testing::Test {
 protected:
  void SetUp() override {
    // One directory per test: ctest runs the tests of a fixture in parallel processes.
    dir_ = ::testing::TempDir() + "uavp_replay_test_" + ::testing::UnitTest::GetInstance()->current_test_info()->name();
    MakeDirs(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string Record(const std::string& scenario, const std::string& method, uint64_t seed, const std::string& name,
                     const std::string& comms = "") {
    env::Scenario sc = env::LoadScenario(kSrc + "/scenarios/" + scenario + ".yaml");
    if (!comms.empty()) sc.comms = env::ParseCommsOverride(comms, sc.comms, "comms");
    const env::RewardConfig reward;
    const auto pol = policy::MakePolicy(method, sc);
    eval::EvalOptions opt;
    opt.episodes = 1;
    opt.seed = seed;
    opt.threads = 1;
    opt.record_episodes = 1;
    const eval::EvalRun run = eval::Evaluate(sc, reward, *pol, opt);
    const std::string p = dir_ + "/" + name;
    eval::WriteTrajectoryCsv(p, sc, run.trajectory);
    return p;
  }
  std::string dir_;
};

void ExpectInputError(const std::vector<ReplayInput>& in, const ReplayOptions& o, const std::string& needle) {
  try {
    BuildReplayHtml(in, o);
    ADD_FAILURE() << "no InputError, expected: " << needle;
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos) << e.what();
  }
}

TEST_F(ReplayTest, EmbedsThreeViewerAndRuns) {
  if (FindThreeJs().empty()) GTEST_SKIP() << "web/node_modules/.uavp/three-bundle.txt not made (scripts/setup.sh)";
  const std::string a = Record("3v1_fan", "heuristic", 3, "a.csv"), b = Record("3v1_fan", "intercept", 3, "b.csv");
  ReplaySummary s;
  const std::string html = BuildReplayHtml({{a, "heuristic"}, {b, ""}}, {}, &s);
  EXPECT_EQ(s.scenario, "3v1_fan");
  EXPECT_EQ(s.runs, 2);
  EXPECT_EQ(s.uavs, 8);
  EXPECT_GT(s.duration_s, 10);
  EXPECT_EQ(s.bytes, html.size());
  EXPECT_LT(html.size(), 2000000u);
  // Self-contained: the three.js bundle inlined (its header line, then the base64 of its gzip: "H4sI" is the
  // gzip magic), no module import and no URL to fetch.
  EXPECT_NE(html.find("<script type=\"text/plain\" id=\"three\">/* uavpursuit replay: three.js " + s.three_version),
            std::string::npos);
  EXPECT_NE(html.find(" */\nH4sI"), std::string::npos);
  EXPECT_EQ(html.find("import("), std::string::npos);
  EXPECT_EQ(html.find("from'three'"), std::string::npos);
  EXPECT_EQ(html.find("from 'three'"), std::string::npos);
  EXPECT_EQ(html.find("<script src"), std::string::npos);
  EXPECT_EQ(html.find("<link "), std::string::npos);
  EXPECT_EQ(html.find("{{"), std::string::npos) << "every placeholder filled";
  EXPECT_NE(html.find("\"label\":\"heuristic\""), std::string::npos);
  EXPECT_NE(html.find("\"label\":\"b\""), std::string::npos) << "default label: the file's stem";
  EXPECT_NE(html.find("\"type\":\"capture\""), std::string::npos);
  EXPECT_NE(html.find("\"type\":\"collision\""), std::string::npos) << "seed 3: two heuristic pursuers collide";
  EXPECT_NE(html.find("\"capture_radius_m\":60"), std::string::npos);
  // Exactly one closing tag per script element (the embedded sources cannot close theirs).
  size_t scripts = 0;
  for (size_t p = html.find("</script>"); p != std::string::npos; p = html.find("</script>", p + 1)) ++scripts;
  EXPECT_EQ(scripts, 3u) << "the data, three.js, the viewer";
  EXPECT_NE(html.find("\"layout\":\"overlay\""), std::string::npos) << "auto: two runs overlaid";
  EXPECT_NE(html.find("\"perfect_channel\":true"), std::string::npos) << "the default channel delivers everything";
  ReplayOptions side;
  side.layout = "side-by-side";
  EXPECT_NE(BuildReplayHtml({{a, ""}, {b, ""}}, side).find("\"layout\":\"side-by-side\""), std::string::npos);
  const std::string c = Record("3v1_fan", "pn", 3, "c.csv");
  EXPECT_NE(BuildReplayHtml({{a, ""}, {b, ""}, {c, ""}}, {}).find("\"layout\":\"side-by-side\""), std::string::npos)
      << "auto: three runs side by side";
  const std::string lossy = Record("3v1_fan", "heuristic", 3, "lossy.csv", "loss: 0.3");
  EXPECT_NE(BuildReplayHtml({{lossy, ""}}, {}).find("\"perfect_channel\":false"), std::string::npos)
      << "30 % loss drops messages: the links carry information";
  // Deterministic: the same inputs give the same bytes.
  EXPECT_EQ(html, BuildReplayHtml({{a, "heuristic"}, {b, ""}}, {}));
}

TEST_F(ReplayTest, RefusesMixedOrForeignInput) {
  const std::string fan = Record("3v1_fan", "heuristic", 3, "fan.csv");
  const std::string fan4 = Record("3v1_fan", "heuristic", 4, "fan4.csv");
  const std::string tri = Record("3v1_triangle", "heuristic", 3, "tri.csv");
  ExpectInputError({}, {}, "at least one --input");
  ExpectInputError({{dir_ + "/none.csv", ""}}, {}, "none.csv: no such file");
  WriteFileAtomic(dir_ + "/metrics.csv", "episode,reward,success\n0,1,1\n");
  ExpectInputError({{dir_ + "/metrics.csv", ""}}, {}, "metrics.csv:1: header must be exactly");
  ExpectInputError({{fan, ""}, {tri, ""}}, {}, "tri.csv:2: scenario '3v1_triangle' differs from '3v1_fan'");
  ExpectInputError({{fan, ""}, {fan4, ""}}, {}, "does not start from the initial condition");
  ReplayOptions ep;
  ep.episode = 7;
  ExpectInputError({{fan, ""}}, ep, "episode 7 not found (available: 0)");
  ReplayOptions other;
  other.scenario_file = kSrc + "/scenarios/5v2.yaml";
  ExpectInputError({{fan, ""}}, other, "name '5v2' is not the scenario '3v1_fan'");
  ReplayOptions trail;
  trail.trail_s = -1;
  ExpectInputError({{fan, ""}}, trail, "--trail");
  ReplayOptions layout;
  layout.layout = "grid";
  ExpectInputError({{fan, ""}}, layout, "--layout 'grid': must be auto, overlay or side-by-side");
}

TEST_F(ReplayTest, MissingThreeJsSaysToRunSetup) {
  const std::string fan = Record("3v1_fan", "heuristic", 3, "fan.csv");
  ReplayOptions o;
  o.three_dir = dir_ + "/no_three";
  EXPECT_EQ(FindThreeJs(o.three_dir), "");
  try {
    BuildReplayHtml({{fan, ""}}, o);
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    ADD_FAILURE() << "a missing install is not bad input: " << e.what();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("run scripts/setup.sh"), std::string::npos) << e.what();
  }
  // A bundle made for another viewer (one the viewer's THREE.Name missing) or a file that is no bundle.
  MakeDirs(dir_ + "/stale");
  MakeDirs(dir_ + "/junk");
  WriteFileAtomic(dir_ + "/stale/three-bundle.txt",
                  "/* uavpursuit replay: three.js 0.1.0 (MIT licence, at the end), exports Color,OrbitControls */\nH4sIAAAA\n");
  WriteFileAtomic(dir_ + "/junk/three-bundle.txt", "var x = 1;\n");
  MakeDirs(dir_ + "/plain");  // the right header, then script text instead of base64
  WriteFileAtomic(dir_ + "/plain/three-bundle.txt",
                  "/* uavpursuit replay: three.js 0.1.0 (MIT licence, at the end), exports Color */\nvar x = 1;\n");
  for (const auto& [dir, needle] : std::vector<std::pair<std::string, std::string>>{
           {"stale", "lacks "}, {"junk", "is not a three.js bundle"}, {"plain", "is not a three.js bundle"}}) {
    o.three_dir = dir_ + "/" + dir;
    EXPECT_EQ(FindThreeJs(o.three_dir), o.three_dir);
    try {
      BuildReplayHtml({{fan, ""}}, o);
      ADD_FAILURE() << dir << ": no error";
    } catch (const InputError& e) {
      ADD_FAILURE() << "a stale install is not bad input: " << e.what();
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("run scripts/setup.sh"), std::string::npos) << e.what();
    }
  }
  EXPECT_TRUE(IsReplayableTrajectory(fan));
  WriteFileAtomic(dir_ + "/v1.csv", std::string(report::kTrajectoryCsvHeaderV1) + "\n");
  EXPECT_FALSE(IsReplayableTrajectory(dir_ + "/v1.csv"));
  EXPECT_FALSE(IsReplayableTrajectory(dir_ + "/absent.csv"));
}

}  // namespace
}  // namespace uavpursuit::replay
