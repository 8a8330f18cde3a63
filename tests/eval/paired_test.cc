// Tests for the paired comparison of two methods' evaluation episodes (eval/paired.h).
#include "uavpursuit/eval/paired.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "uavpursuit/common/error.h"

namespace uavpursuit::eval {
namespace {

std::vector<EpisodeResult> Episodes(const std::vector<double>& capture_times) {  // NaN: a timeout
  std::vector<EpisodeResult> out;
  for (size_t i = 0; i < capture_times.size(); ++i) {
    EpisodeResult r;
    r.episode = static_cast<int>(i);
    r.seed = 1000 + i;
    r.stats.outcome = std::isnan(capture_times[i]) ? env::Outcome::kTimeout : env::Outcome::kSuccess;
    r.stats.capture_time_s = std::isnan(capture_times[i]) ? 0 : capture_times[i];
    out.push_back(r);
  }
  return out;
}

TEST(McNemarTest, ExactBinomialTwoSided) {
  EXPECT_DOUBLE_EQ(McNemarExactP(0, 5), 2.0 / 32);           // 2 P(X <= 0), X ~ Bin(5, 1/2)
  EXPECT_DOUBLE_EQ(McNemarExactP(9, 1), 2.0 * 11 / 1024);    // 2 (1 + 10) / 2^10, symmetric in its arguments
  EXPECT_DOUBLE_EQ(McNemarExactP(1, 9), McNemarExactP(9, 1));
  EXPECT_DOUBLE_EQ(McNemarExactP(5, 5), 1.0);                // capped
  EXPECT_DOUBLE_EQ(McNemarExactP(0, 0), 1.0);                // no discordant pair
  // 158 against 177 of 335 (the 8v3 comparison in docs/results.md): Python's exact sum of math.comb.
  EXPECT_NEAR(McNemarExactP(158, 177), 0.32539286944434104, 1e-12);
}

TEST(PairedComparisonTest, CountsAndCaptureTimesOfAHandExample) {
  const double F = std::nan("");
  // Episode:        0   1   2   3   4   5
  const auto a = Episodes({10, 20, F, F, 30, 40});
  const auto b = Episodes({12, F, 15, F, F, 41});
  const PairedComparison c = ComparePaired(a, b, "a.csv", "b.csv");
  EXPECT_EQ(c.episodes, 6);
  EXPECT_EQ(c.a_successes, 4);
  EXPECT_EQ(c.b_successes, 3);
  EXPECT_EQ(c.only_a, 2);
  EXPECT_EQ(c.only_b, 1);
  EXPECT_EQ(c.both_fail, 1);
  EXPECT_DOUBLE_EQ(c.both_fail_if_independent, 2.0 * 3 / 6);
  EXPECT_DOUBLE_EQ(c.mcnemar_p, 1.0);  // 2 P(X <= 1), X ~ Bin(3, 1/2) = 2 * 4/8
  // Both capture episodes 0 and 5: differences -2 and -1, mean -1.5, se 0.5, t = -3 on 1 dof:
  // p = 1 - 2 atan(3) / pi.
  EXPECT_EQ(c.capture_diff.n, 2);
  EXPECT_DOUBLE_EQ(c.capture_diff.mean, -1.5);
  EXPECT_NEAR(c.capture_p, 0.20483276469913347, 1e-12);
  EXPECT_LT(c.capture_diff.lo, -1.5);
  EXPECT_GT(c.capture_diff.hi, -1.5);
  EXPECT_NEAR(c.a_ci.lo, report::WilsonInterval(4, 6).lo, 1e-15);
  // A against itself: nothing discordant, no capture-time difference.
  const PairedComparison self = ComparePaired(a, a, "a.csv", "a.csv");
  EXPECT_EQ(self.only_a + self.only_b, 0);
  EXPECT_DOUBLE_EQ(self.mcnemar_p, 1.0);
  EXPECT_DOUBLE_EQ(self.capture_diff.mean, 0.0);
  EXPECT_DOUBLE_EQ(self.capture_p, 1.0);
}

TEST(PairedComparisonTest, RefusesEpisodesFromOtherStarts) {
  const auto a = Episodes({10, 20, 30});
  auto b = Episodes({10, 20, 30});
  b[2].seed += 1;  // another --seed (or scenario) gives other starts
  try {
    ComparePaired(a, b, "a.csv", "b.csv");
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_EQ(m.rfind("b.csv: episode row 3 ", 0), 0u) << m;
    EXPECT_NE(m.find("not the same initial conditions"), std::string::npos) << m;
  }
  EXPECT_THROW(ComparePaired(a, Episodes({10, 20}), "a.csv", "b.csv"), InputError);
  EXPECT_THROW(ComparePaired({}, {}, "a.csv", "b.csv"), InputError);
}

TEST(PairedComparisonTest, ComparesStartFingerprintsWhereBothFilesRecordedThem) {
  auto a = Episodes({10, 20, 30});
  auto b = Episodes({10, 20, 30});
  EXPECT_FALSE(ComparePaired(a, b, "a.csv", "b.csv").starts_compared);  // files from before the fingerprints
  for (size_t i = 0; i < a.size(); ++i) a[i].start = b[i].start = 0xabc0 + i;
  EXPECT_TRUE(ComparePaired(a, b, "a.csv", "b.csv").starts_compared);
  b[1].start += 1;  // the same seed, another initial condition: a scenario file changed under its name
  try {
    ComparePaired(a, b, "a.csv", "b.csv");
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_EQ(m.rfind("b.csv: episode 1 starts from another initial condition than in a.csv", 0), 0u) << m;
  }
  b[1].start = 0;  // one file without them: seeds only, and said so
  EXPECT_FALSE(ComparePaired(a, b, "a.csv", "b.csv").starts_compared);
}

}  // namespace
}  // namespace uavpursuit::eval
