#include "uavpursuit/report/plot.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "uavpursuit/common/error.h"

namespace uavpursuit::report {
namespace {

namespace fs = std::filesystem;

class PlotTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ =
        fs::temp_directory_path() / ("uavp_plot_test_" + std::to_string(::getpid()) + "_" + std::string(info->name()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    if (!::testing::Test::HasFailure() && std::getenv("UAVP_KEEP_TEST_PNG") == nullptr) fs::remove_all(dir_);
  }
  std::string Write(const std::string& name, const std::string& content) {
    const fs::path p = dir_ / name;
    std::ofstream(p, std::ios::binary) << content;
    return p.string();
  }
  fs::path dir_;
};

const char* const kTrajHeader = "episode,t_s,uav,role,x_m,y_m,z_m,v_mps,status\n";
const char* const kMetricsHeader = "episode,reward,success,capture_time_s,steps,collisions\n";

// 2 pursuers closing in on 1 evader over 7 decision steps (21 rows); the evader is captured on the last row.
std::string TinyTrajectory(int episode) {
  std::string s;
  const int steps = 7;
  for (int i = 0; i < steps; ++i) {
    const double t = i * 1.0;
    const double ex = 300 + 25 * i, ey = 250 + 10 * i, ez = 100 + 2 * i;
    const double f = static_cast<double>(i) / (steps - 1);
    const double p1x = 0 + f * (ex - 0) * 0.98, p1y = 0 + f * ey * 0.99, p1z = 60 + f * (ez - 60);
    const double p2x = 500 + f * (ex - 500) * 1.01, p2y = -50 + f * (ey + 50) * 0.98, p2z = 140 + f * (ez - 140);
    const std::string ev_status = i + 1 == steps ? "captured" : "active";
    auto row = [&](const char* name, const char* role, double x, double y, double z, const std::string& st) {
      s += std::to_string(episode) + "," + std::to_string(t) + "," + name + "," + role + "," + std::to_string(x) + "," +
           std::to_string(y) + "," + std::to_string(z) + ",20.0," + st + "\n";
    };
    row("PUAV1", "pursuer", p1x, p1y, p1z, "active");
    row("PUAV2", "pursuer", p2x, p2y, p2z, "active");
    row("EUAV1", "evader", ex, ey, ez, ev_status);
  }
  return s;
}

// Noisy learning curve: reward rises from -50 to ~+80, success probability from 0 to ~0.9.
std::string Metrics(int episodes, unsigned seed, double speed) {
  std::string s = kMetricsHeader;
  unsigned state = seed * 2654435761u + 1;
  auto rnd = [&]() {
    state = state * 1664525u + 1013904223u;
    return (state >> 8) / static_cast<double>(1u << 24);
  };
  for (int e = 0; e < episodes; ++e) {
    const double p = 1.0 - std::exp(-speed * e / episodes);
    const bool ok = rnd() < 0.9 * p;
    const double reward = -50 + 130 * p + 30 * (rnd() - 0.5);
    s += std::to_string(e) + "," + std::to_string(reward) + "," + (ok ? "1" : "0") + "," +
         (ok ? std::to_string(20 + 30 * rnd()) : std::string(e % 2 ? "nan" : "")) + ",120," +
         std::to_string(rnd() < 0.05 ? 1 : 0) + "\n";
  }
  return s;
}

bool IsPng(const std::string& path, uintmax_t min_bytes) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return false;
  char sig[8] = {};
  in.read(sig, 8);
  const unsigned char want[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  for (int i = 0; i < 8; ++i) {
    if (static_cast<unsigned char>(sig[i]) != want[i]) return false;
  }
  return fs::file_size(path) > min_bytes;
}

// Expects `fn` to throw InputError whose message contains every string in `parts`.
template <typename F>
void ExpectInputError(F fn, const std::vector<std::string>& parts) {
  try {
    fn();
    ADD_FAILURE() << "expected InputError";
  } catch (const InputError& e) {
    const std::string msg = e.what();
    for (const std::string& p : parts) EXPECT_NE(msg.find(p), std::string::npos) << "'" << p << "' not in: " << msg;
    EXPECT_EQ(msg.find('\n'), std::string::npos) << "message must be one line: " << msg;
  }
}

// ------------------------------------------------------------------------------------------------

TEST(MovingAverageTest, TrailingWindowAveragesWhatExists) {
  const std::vector<double> x = {1, 2, 3, 4, 5, 6};
  const std::vector<double> y = MovingAverage(x, 3);
  const std::vector<double> want = {1, 1.5, 2, 3, 4, 5};
  ASSERT_EQ(y.size(), want.size());
  for (size_t i = 0; i < y.size(); ++i) EXPECT_DOUBLE_EQ(y[i], want[i]) << i;
}

TEST(MovingAverageTest, WindowOneIsIdentityAndLargeWindowIsCumulativeMean) {
  const std::vector<double> x = {4, -2, 7, 0.5};
  EXPECT_EQ(MovingAverage(x, 1), x);
  const std::vector<double> y = MovingAverage(x, 100);
  EXPECT_DOUBLE_EQ(y[0], 4);
  EXPECT_DOUBLE_EQ(y[1], 1);
  EXPECT_DOUBLE_EQ(y[2], 3);
  EXPECT_DOUBLE_EQ(y[3], 2.375);
  EXPECT_TRUE(MovingAverage({}, 5).empty());
}

TEST(MovingAverageTest, ZeroOneSuccessAndLongInputStayExact) {
  std::vector<double> x(100000);
  for (size_t i = 0; i < x.size(); ++i) x[i] = (i % 4 == 0) ? 1.0 : 0.0;
  const std::vector<double> y = MovingAverage(x, 1000);
  EXPECT_NEAR(y.back(), 0.25, 1e-12);
  EXPECT_NEAR(y[1], 0.5, 1e-12);
}

TEST(MovingAverageTest, WindowBelowOneThrows) {
  EXPECT_THROW(MovingAverage({1, 2}, 0), InputError);
  EXPECT_THROW(MovingAverage({1, 2}, -3), InputError);
}

// ---- trajectory CSV validation (no gnuplot needed: parsing happens before rendering) ----

TEST_F(PlotTest, TrajectoryBadHeaderNamesPathAndLine) {
  const std::string csv =
      Write("bad_header.csv", "episode,t,uav,role,x,y,z,v,status\n0,0,PUAV1,pursuer,0,0,0,0,active\n");
  ExpectInputError([&] { PlotTrajectory(csv, (dir_ / "o.png").string(), {}); }, {csv + ":1:", "header"});
}

TEST_F(PlotTest, TrajectoryEmptyFileAndMissingFile) {
  const std::string csv = Write("empty.csv", "");
  ExpectInputError([&] { PlotTrajectory(csv, (dir_ / "o.png").string(), {}); }, {csv + ":1:"});
  const std::string header_only = Write("header_only.csv", kTrajHeader);
  ExpectInputError([&] { PlotTrajectory(header_only, (dir_ / "o.png").string(), {}); }, {header_only, "no data"});
  const std::string missing = (dir_ / "nope.csv").string();
  ExpectInputError([&] { PlotTrajectory(missing, (dir_ / "o.png").string(), {}); }, {missing});
}

TEST_F(PlotTest, TrajectoryBadNumberNamesPathAndLine) {
  const std::string csv = Write("bad_number.csv", std::string(kTrajHeader) +
                                                      "0,0,PUAV1,pursuer,0,0,50,20,active\n"
                                                      "0,1,PUAV1,pursuer,1.5,abc,50,20,active\n");
  ExpectInputError([&] { PlotTrajectory(csv, (dir_ / "o.png").string(), {}); }, {csv + ":3:", "y_m", "abc"});
}

TEST_F(PlotTest, TrajectoryBadColumnCountRoleStatus) {
  const std::string cols = Write("cols.csv", std::string(kTrajHeader) + "0,0,PUAV1,pursuer,0,0,50,20\n");
  ExpectInputError([&] { PlotTrajectory(cols, (dir_ / "o.png").string(), {}); }, {cols + ":2:", "9"});
  const std::string role = Write("role.csv", std::string(kTrajHeader) + "0,0,PUAV1,chaser,0,0,50,20,active\n");
  ExpectInputError([&] { PlotTrajectory(role, (dir_ / "o.png").string(), {}); }, {role + ":2:", "role"});
  const std::string status = Write("status.csv", std::string(kTrajHeader) + "0,0,PUAV1,pursuer,0,0,50,20,dead\n");
  ExpectInputError([&] { PlotTrajectory(status, (dir_ / "o.png").string(), {}); }, {status + ":2:", "status"});
  const std::string inf = Write("inf.csv", std::string(kTrajHeader) + "0,0,PUAV1,pursuer,inf,0,50,20,active\n");
  ExpectInputError([&] { PlotTrajectory(inf, (dir_ / "o.png").string(), {}); }, {inf + ":2:", "x_m"});
}

TEST_F(PlotTest, TrajectoryRowAfterRemovalIsRejected) {
  const std::string csv = Write("after.csv", std::string(kTrajHeader) +
                                                 "0,0,PUAV1,pursuer,0,0,50,20,active\n"
                                                 "0,1,PUAV1,pursuer,1,0,50,20,crashed\n"
                                                 "0,2,PUAV1,pursuer,2,0,50,20,active\n");
  ExpectInputError([&] { PlotTrajectory(csv, (dir_ / "o.png").string(), {}); }, {csv + ":4:", "crashed"});
}

TEST_F(PlotTest, TrajectoryMissingEpisodeListsAvailable) {
  const std::string csv = Write("eps.csv", std::string(kTrajHeader) + TinyTrajectory(3) + TinyTrajectory(5));
  TrajectoryPlotOptions opt;
  opt.episode = 4;
  ExpectInputError([&] { PlotTrajectory(csv, (dir_ / "o.png").string(), opt); }, {csv, "episode 4", "3, 5"});
  EXPECT_FALSE(fs::exists(dir_ / "o.png"));
}

// ---- metrics CSV validation ----

TEST_F(PlotTest, CurvesValidation) {
  const std::string good = Write("good.csv", Metrics(50, 1, 3));
  const std::string png = (dir_ / "c.png").string();
  CurvePlotOptions opt;
  opt.window = -1;
  EXPECT_THROW(PlotCurves({{"a", {good}}}, png, opt), InputError);
  opt.window = 0;  // automatic: a twentieth of the 50-episode run (not a running mean over 1000)
  EXPECT_NO_THROW(PlotCurves({{"a", {good}}}, (dir_ / "auto.png").string(), opt));
  opt.window = 10;
  EXPECT_THROW(PlotCurves({}, png, opt), InputError);
  EXPECT_THROW(PlotCurves({{"a", {}}}, png, opt), InputError);

  const std::string bad_header = Write("bh.csv", "episode,reward,success\n0,1,1\n");
  ExpectInputError([&] { PlotCurves({{"a", {good, bad_header}}}, png, opt); }, {bad_header + ":1:", "header"});
  const std::string bad_num = Write("bn.csv", std::string(kMetricsHeader) + "0,1.5,1,20,100,0\n1,x1,0,,100,0\n");
  ExpectInputError([&] { PlotCurves({{"a", {bad_num}}}, png, opt); }, {bad_num + ":3:", "reward"});
  const std::string bad_succ = Write("bs.csv", std::string(kMetricsHeader) + "0,1.5,2,20,100,0\n");
  ExpectInputError([&] { PlotCurves({{"a", {bad_succ}}}, png, opt); }, {bad_succ + ":2:", "success"});
  const std::string bad_order = Write("bo.csv", std::string(kMetricsHeader) + "1,1.5,1,20,100,0\n1,1.5,0,nan,100,0\n");
  ExpectInputError([&] { PlotCurves({{"a", {bad_order}}}, png, opt); }, {bad_order + ":3:", "increase"});
  EXPECT_FALSE(fs::exists(png));
}

// ---- rendering ----

// Number of this process's plot temporary directories currently in the temp dir (they must be removed).
int LeftoverTempDirs() {
  const std::string prefix = "uavp_plot_" + std::to_string(::getpid()) + "_";
  int n = 0;
  for (const auto& e : fs::directory_iterator(fs::temp_directory_path())) {
    if (e.path().filename().string().rfind(prefix, 0) == 0) ++n;
  }
  return n;
}

TEST_F(PlotTest, MissingGnuplotIsAClearError) {
  const std::string csv = Write("traj.csv", std::string(kTrajHeader) + TinyTrajectory(0));
  const char* old = std::getenv("PATH");
  const std::string saved = old ? old : "";
  ::setenv("PATH", (dir_ / "no_such_bin").c_str(), 1);
  std::string msg;
  try {
    PlotTrajectory(csv, (dir_ / "o.png").string(), {});
  } catch (const std::runtime_error& e) {
    msg = e.what();
  }
  ::setenv("PATH", saved.c_str(), 1);
  EXPECT_NE(msg.find("gnuplot not found: run scripts/setup.sh"), std::string::npos) << msg;
  EXPECT_FALSE(fs::exists(dir_ / "o.png"));
  EXPECT_EQ(LeftoverTempDirs(), 0);
}

TEST_F(PlotTest, TrajectoryRendersPng) {
  if (!GnuplotAvailable()) GTEST_SKIP() << "gnuplot not on PATH";
  const std::string csv = Write("traj.csv", std::string(kTrajHeader) + TinyTrajectory(0) + TinyTrajectory(1));
  const std::string png = (dir_ / "sub" / "traj.png").string();  // parent directory is created
  TrajectoryPlotOptions opt;
  opt.title = "2 PUAVs vs 1 EUAV (test_episode)";
  PlotTrajectory(csv, png, opt);
  EXPECT_TRUE(IsPng(png, 10 * 1024)) << png;
  EXPECT_FALSE(fs::exists(png + ".tmp.png"));
  opt.episode = 1;
  opt.width_px = 800;
  opt.height_px = 600;
  PlotTrajectory(csv, png, opt);  // overwrite in place
  EXPECT_TRUE(IsPng(png, 10 * 1024));
  EXPECT_EQ(LeftoverTempDirs(), 0);
}

TEST_F(PlotTest, TrajectoryWithCrashAndCollisionRenders) {
  if (!GnuplotAvailable()) GTEST_SKIP() << "gnuplot not on PATH";
  std::string s = kTrajHeader;
  for (int i = 0; i < 3; ++i) {  // PUAV1 crashes, PUAV2 collides at t=2; the evader stays active
    const std::string t = std::to_string(i);
    s += "0," + t + ",PUAV1,pursuer," + std::to_string(10 * i) + ",0,50,20," + (i == 2 ? "crashed" : "active") + "\n";
    s += "0," + t + ",PUAV2,pursuer,0," + std::to_string(10 * i) + ",50,20," + (i == 2 ? "collided" : "active") + "\n";
    s += "0," + t + ",EUAV1,evader,100,100,50,20,active\n";  // flat flight: z range is degenerate
  }
  const std::string csv = Write("crash.csv", s);
  const std::string png = (dir_ / "crash.png").string();
  PlotTrajectory(csv, png, {});
  EXPECT_TRUE(IsPng(png, 10 * 1024));
}

TEST_F(PlotTest, CurvesRenderPngForTwoSeriesTwoSeeds) {
  if (!GnuplotAvailable()) GTEST_SKIP() << "gnuplot not on PATH";
  const std::string a1 = Write("a1.csv", Metrics(3000, 1, 4)), a2 = Write("a2.csv", Metrics(2800, 2, 4));
  const std::string b1 = Write("b1.csv", Metrics(3000, 3, 2)), b2 = Write("b2.csv", Metrics(3000, 4, 2));
  const std::string png = (dir_ / "curves.png").string();
  CurvePlotOptions opt;
  opt.window = 100;
  opt.title = "Training curves, 2 vs 1 (test)";
  PlotCurves({{"AM-MAPPO", {a1, a2}}, {"MAPPO", {b1, b2}}}, png, opt);
  EXPECT_TRUE(IsPng(png, 10 * 1024)) << png;
  EXPECT_FALSE(fs::exists(png + ".tmp.png"));
  // A single seed (no band) also renders.
  PlotCurves({{"", {a1}}}, png, opt);
  EXPECT_TRUE(IsPng(png, 5 * 1024));
  EXPECT_EQ(LeftoverTempDirs(), 0);
}

// More UAVs than one figure's legend can hold (gnuplot failed with "Illegal value for size", naming no file):
// an InputError naming the input.
TEST_F(PlotTest, TrajectoryOfMoreUavsThanTheLegendHoldsIsAnInputError) {
  if (!GnuplotAvailable()) GTEST_SKIP() << "gnuplot not on PATH";
  std::string s = kTrajHeader;
  for (int u = 0; u < 1000; ++u) s += "0,0,P" + std::to_string(u) + ",pursuer," + std::to_string(u) + ",0,50,20,active\n";
  s += "0,0,E1,evader,100,100,50,20,active\n";
  const std::string csv = Write("many.csv", s);
  try {
    PlotTrajectory(csv, (dir_ / "many.png").string(), {});
    ADD_FAILURE() << "plotted 1000 UAVs";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(csv + ": 1001 UAVs in episode 0 do not fit"), std::string::npos) << e.what();
  }
}

// A statistic that is NaN throughout (the actor loss of a run too short to update its actor) made gnuplot
// fail ("all points y value undefined"): the panel is drawn empty, with a note, and the others as usual.
TEST_F(PlotTest, LinePanelWithoutAFiniteValueRenders) {
  if (!GnuplotAvailable()) GTEST_SKIP() << "gnuplot not on PATH";
  LinePanel ok{"success", {{"a", {1, 2, 3}, {0.1, 0.5, 0.9}}}};
  LinePanel none{"actor loss", {{"a", {1, 2, 3}, {NAN, NAN, NAN}}}};
  LinePanel none_log{"grad norm", {{"a", {1, 2, 3}, {0, -1, NAN}}}};
  none_log.log_y = true;
  const std::string png = (dir_ / "panels.png").string();
  PlotLinePanels({ok, none, none_log}, png, {});
  EXPECT_TRUE(IsPng(png, 5 * 1024)) << png;
}

}  // namespace
}  // namespace uavpursuit::report
