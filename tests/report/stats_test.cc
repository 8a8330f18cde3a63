// Tests for uavpursuit::report statistics. Reference values are R / scipy results, re-derived here with
// 30-digit arithmetic (mpmath) or by hand; the derivation is noted next to each value.
#include "uavpursuit/report/stats.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <vector>

namespace uavpursuit::report {
namespace {

// ---------------------------------------------------------------- Wilson interval

TEST(WilsonIntervalTest, SixtyEightOfHundred) {
  // center = (0.68 + z^2/200) / (1 + z^2/100), half = z sqrt(0.68*0.32/100 + z^2/40000) / (1 + z^2/100).
  const Interval ci = WilsonInterval(68, 100);
  EXPECT_NEAR(ci.lo, 0.5833738139, 1e-9);
  EXPECT_NEAR(ci.hi, 0.7633085268, 1e-9);
}

TEST(WilsonIntervalTest, Extremes) {
  // 0/n: hi = z^2 / (n + z^2) = 3.841459 / 13.841459 = 0.2775328.
  const Interval none = WilsonInterval(0, 10);
  EXPECT_EQ(none.lo, 0.0);
  EXPECT_NEAR(none.hi, 0.2775327999, 1e-9);
  const Interval all = WilsonInterval(10, 10);
  EXPECT_EQ(all.hi, 1.0);
  EXPECT_NEAR(all.lo, 0.7224672001, 1e-9);
  const Interval empty = WilsonInterval(0, 0);
  EXPECT_EQ(empty.lo, 0.0);
  EXPECT_EQ(empty.hi, 1.0);
}

TEST(WilsonIntervalTest, CustomZAndSymmetry) {
  // z = 0 collapses to the point estimate; k/n and (n-k)/n are mirror images.
  const Interval point = WilsonInterval(3, 12, 0.0);
  EXPECT_DOUBLE_EQ(point.lo, 0.25);
  EXPECT_DOUBLE_EQ(point.hi, 0.25);
  const Interval x = WilsonInterval(7, 31);
  const Interval y = WilsonInterval(24, 31);
  EXPECT_NEAR(x.lo, 1.0 - y.hi, 1e-15);
  EXPECT_NEAR(x.hi, 1.0 - y.lo, 1e-15);
}

TEST(WilsonIntervalTest, RejectsBadCounts) {
  EXPECT_THROW(WilsonInterval(11, 10), std::invalid_argument);
  EXPECT_THROW(WilsonInterval(-1, 10), std::invalid_argument);
  EXPECT_THROW(WilsonInterval(0, -1), std::invalid_argument);
}

// ---------------------------------------------------------------- Normal distribution

TEST(NormalTest, CdfKnownValues) {
  EXPECT_NEAR(NormalCdf(1.96), 0.9750021048517796, 1e-15);
  EXPECT_NEAR(NormalCdf(0.0), 0.5, 1e-16);
  EXPECT_NEAR(NormalCdf(-1.0), 0.15865525393145705, 1e-15);
  EXPECT_NEAR(NormalCdf(-10.0) / 7.619853024160526e-24, 1.0, 1e-12);  // relative accuracy in the tail
}

TEST(NormalTest, QuantileKnownValues) {
  EXPECT_NEAR(NormalQuantile(0.975), 1.959963984540054, 1e-12);
  EXPECT_NEAR(NormalQuantile(0.025), -1.959963984540054, 1e-12);
  EXPECT_NEAR(NormalQuantile(0.3), -0.5244005127080408, 1e-12);
  EXPECT_NEAR(NormalQuantile(0.02425), -1.9729610513118849, 1e-12);  // Acklam region boundary
  EXPECT_NEAR(NormalQuantile(1e-10), -6.361340902404056, 1e-10);
  EXPECT_EQ(NormalQuantile(0.5), 0.0);
  EXPECT_EQ(NormalQuantile(0.0), -std::numeric_limits<double>::infinity());
  EXPECT_EQ(NormalQuantile(1.0), std::numeric_limits<double>::infinity());
  EXPECT_TRUE(std::isnan(NormalQuantile(1.5)));
  EXPECT_TRUE(std::isnan(NormalQuantile(-0.1)));
}

TEST(NormalTest, QuantileInvertsCdf) {
  for (double p : {1e-300, 1e-100, 1e-20, 1e-5, 0.001, 0.01, 0.1, 0.25, 0.4, 0.49, 0.5001, 0.6, 0.9, 0.999}) {
    EXPECT_NEAR(NormalCdf(NormalQuantile(p)) / p, 1.0, 1e-13) << "p=" << p;
  }
  for (double x : {-8.0, -3.0, -1.2, -0.01, 0.3, 2.5, 4.0}) {  // x > 0: cdf near 1 loses digits
    EXPECT_NEAR(NormalQuantile(NormalCdf(x)), x, 1e-9 * std::max(1.0, std::fabs(x))) << "x=" << x;
  }
}

// ---------------------------------------------------------------- Student t distribution

TEST(StudentTTest, QuantileKnownValues) {
  EXPECT_NEAR(StudentTQuantile(0.975, 1), 12.706204736174705, 1e-9);
  EXPECT_NEAR(StudentTQuantile(0.975, 2), 4.302652729749464, 1e-9);
  EXPECT_NEAR(StudentTQuantile(0.975, 4), 2.7764451051977944, 1e-9);
  EXPECT_NEAR(StudentTQuantile(0.975, 10), 2.2281388519862747, 1e-9);
  EXPECT_NEAR(StudentTQuantile(0.975, 29), 2.0452296421327043, 1e-9);
  EXPECT_NEAR(StudentTQuantile(0.975, 30), 2.0422724563012383, 1e-9);
  EXPECT_NEAR(StudentTQuantile(0.975, 1000), 1.9623390808264085, 1e-9);
  EXPECT_NEAR(StudentTQuantile(0.995, 3), 5.840909309733357, 1e-9);
  EXPECT_NEAR(StudentTQuantile(0.9, 2), 1.8856180831641267, 1e-9);
  EXPECT_NEAR(StudentTQuantile(0.6, 1), 0.3249196962329063, 1e-12);
  EXPECT_NEAR(StudentTQuantile(0.025, 4), -2.7764451051977944, 1e-9);
  EXPECT_EQ(StudentTQuantile(0.5, 7), 0.0);
  EXPECT_TRUE(std::isnan(StudentTQuantile(0.9, 0)));
  EXPECT_TRUE(std::isnan(StudentTQuantile(1.1, 3)));
}

TEST(StudentTTest, QuantileInvertsCdfForSeedCounts) {
  // Every dof used for 95% CIs across 2..31 seeds, and a wide grid of probabilities.
  for (int dof = 1; dof <= 30; ++dof) {
    for (double p : {1e-12, 1e-6, 0.001, 0.025, 0.05, 0.2, 0.45, 0.5 + 1e-9, 0.7, 0.95, 0.975, 0.995, 0.9999}) {
      const double t = StudentTQuantile(p, dof);
      const double back = StudentTCdf(t, dof);
      const double tail = std::min(p, 1.0 - p);
      EXPECT_NEAR(std::min(back, 1.0 - back) / tail, 1.0, 1e-10) << "dof=" << dof << " p=" << p;
    }
  }
}

TEST(StudentTTest, CdfKnownValues) {
  // mpmath: 1 - betainc(dof/2, 1/2, 0, dof/(dof+t^2), regularized)/2.
  EXPECT_NEAR(StudentTCdf(2.0, 5.0), 0.9490302605850708, 1e-13);
  EXPECT_NEAR(StudentTCdf(-1.5, 3.7), 0.10679908460100677, 1e-13);
  EXPECT_NEAR(StudentTCdf(10.0, 3.0), 0.9989358004707929, 1e-13);
  EXPECT_NEAR(StudentTCdf(-40.0, 2.5) / 7.097817145246691e-05, 1.0, 1e-11);
  EXPECT_NEAR(StudentTCdf(0.5, 1e6), 0.6914624062638143, 1e-12);
  // Large dof (Stirling path of log Beta; 99.5 is just below the switch).
  EXPECT_NEAR(StudentTCdf(1.3, 200.0), 0.9024514053455718, 1e-13);
  EXPECT_NEAR(StudentTCdf(-3.0, 150.5) / 0.0015803382209042011, 1.0, 1e-11);
  EXPECT_NEAR(StudentTCdf(-1.0, 99.5), 0.15986812700769342, 1e-13);
  EXPECT_NEAR(StudentTCdf(-2.5, 1e6) / 0.006209744751081623, 1.0, 1e-10);  // x = dof/(dof+t^2) rounding
  EXPECT_NEAR(StudentTCdf(0.5, 1e8), 0.691462460723911, 1e-12);
  // Cauchy closed form 1/2 + atan(t)/pi.
  EXPECT_NEAR(StudentTCdf(1.0, 1.0), 0.75, 1e-14);
  EXPECT_EQ(StudentTCdf(0.0, 3.0), 0.5);
  EXPECT_NEAR(StudentTCdf(1.0, std::numeric_limits<double>::infinity()), NormalCdf(1.0), 1e-16);
  EXPECT_TRUE(std::isnan(StudentTCdf(1.0, 0.0)));
}

TEST(StudentTTest, CdfExtremeArguments) {
  // mpmath: betainc(dof/2, 1/2, 0, dof/(dof+t^2), regularized)/2. Huge |t| (t^2 overflows a double) and huge
  // dof, where the former hand-written continued fraction was off by 1.7e-9 relative (dof 1e8, t = -3).
  EXPECT_NEAR(StudentTCdf(-1e200, 1.0) / 3.1830988618379068117e-201, 1.0, 1e-13);
  EXPECT_NEAR(StudentTCdf(-1e100, 3.0) / 1.1026577908435840464e-300, 1.0, 1e-13);
  EXPECT_NEAR(StudentTCdf(-3.0, 1e8) / 0.0013498983640187471935, 1.0, 1e-13);
  EXPECT_NEAR(StudentTCdf(-10.0, 1e8) / 7.6200473151239207228e-24, 1.0, 1e-13);
  EXPECT_EQ(StudentTCdf(-std::numeric_limits<double>::infinity(), 4.0), 0.0);
  EXPECT_EQ(StudentTCdf(std::numeric_limits<double>::infinity(), 4.0), 1.0);
  EXPECT_TRUE(std::isnan(StudentTCdf(std::nan(""), 4.0)));
  EXPECT_TRUE(std::isnan(NormalCdf(std::nan(""))));
}

// ---------------------------------------------------------------- Mean with t interval

TEST(MeanWithTIntervalTest, HandComputed) {
  // mean 3, s = sqrt(2.5), half = t_{0.975,4} * s / sqrt(5) = 2.7764451 * 0.7071068 = 1.96324316.
  const MeanCi ci = MeanWithTInterval({1, 2, 3, 4, 5});
  EXPECT_EQ(ci.n, 5);
  EXPECT_DOUBLE_EQ(ci.mean, 3.0);
  EXPECT_NEAR(ci.lo, 3.0 - 1.9632431615, 1e-9);
  EXPECT_NEAR(ci.hi, 3.0 + 1.9632431615, 1e-9);
  // 90%: t_{0.95,1} = 6.3137515, s = sqrt(2), half = 6.3137515 * sqrt(2) / sqrt(2).
  const MeanCi ci90 = MeanWithTInterval({1, 3}, 0.90);
  EXPECT_NEAR(ci90.hi - ci90.mean, 6.313751514675043, 1e-9);
}

TEST(MeanWithTIntervalTest, DegenerateSizes) {
  const MeanCi one = MeanWithTInterval({4.5});
  EXPECT_EQ(one.n, 1);
  EXPECT_EQ(one.mean, 4.5);
  EXPECT_TRUE(std::isnan(one.lo));  // undefined from one value (was [4.5, 4.5], a zero-width "interval")
  EXPECT_TRUE(std::isnan(one.hi));
  const MeanCi none = MeanWithTInterval({});
  EXPECT_EQ(none.n, 0);
  EXPECT_TRUE(std::isnan(none.mean));
  EXPECT_TRUE(std::isnan(none.lo));
  EXPECT_TRUE(std::isnan(none.hi));
  EXPECT_THROW(MeanWithTInterval({1, 2}, 1.0), std::invalid_argument);
}

// ---------------------------------------------------------------- Bootstrap

TEST(BootstrapMeanIntervalTest, DeterministicAndContainsMean) {
  const std::vector<double> xs = {0.12, 0.55, 0.31, 0.9, 0.47, 0.66, 0.05, 0.73, 0.38, 0.59, 0.81, 0.24};
  double mean = 0.0;
  for (double x : xs) mean += x;
  mean /= static_cast<double>(xs.size());
  const Interval a = BootstrapMeanInterval(xs, 42);
  const Interval b = BootstrapMeanInterval(xs, 42);
  EXPECT_EQ(a.lo, b.lo);
  EXPECT_EQ(a.hi, b.hi);
  EXPECT_LT(a.lo, mean);
  EXPECT_GT(a.hi, mean);
  // Roughly the normal-theory width: 2 * 1.96 * sd / sqrt(n) ~= 0.29 (bootstrap is a bit narrower).
  EXPECT_GT(a.hi - a.lo, 0.2);
  EXPECT_LT(a.hi - a.lo, 0.35);
  const Interval c = BootstrapMeanInterval(xs, 43);
  EXPECT_TRUE(c.lo != a.lo || c.hi != a.hi);
  // A narrower level gives a nested interval (same resamples).
  const Interval narrow = BootstrapMeanInterval(xs, 42, 2000, 0.5);
  EXPECT_GE(narrow.lo, a.lo);
  EXPECT_LE(narrow.hi, a.hi);
}

TEST(BootstrapMeanIntervalTest, Degenerate) {
  const Interval constant = BootstrapMeanInterval({2.0, 2.0, 2.0}, 7);
  EXPECT_EQ(constant.lo, 2.0);
  EXPECT_EQ(constant.hi, 2.0);
  const Interval empty = BootstrapMeanInterval({}, 7);
  EXPECT_TRUE(std::isnan(empty.lo));
  EXPECT_TRUE(std::isnan(empty.hi));
  EXPECT_THROW(BootstrapMeanInterval({1.0}, 7, 0), std::invalid_argument);
  EXPECT_THROW(BootstrapMeanInterval({1.0}, 7, 100, 0.0), std::invalid_argument);
}

// ---------------------------------------------------------------- Fisher exact

TEST(FisherExactTest, LadyTastingTea) {
  // [[3,1],[1,3]]: tables x=0..4 have probabilities 1,16,36,16,1 / 70; p = (1+16+16+1)/70 = 0.4857143.
  const TestResult r = FisherExactTwoSided(3, 4, 1, 4);
  EXPECT_NEAR(r.p_value, 34.0 / 70.0, 1e-12);
  EXPECT_NEAR(r.statistic, 9.0, 1e-12);  // (3*3)/(1*1)
  EXPECT_NEAR(r.effect_size, 0.5, 1e-15);
}

TEST(FisherExactTest, DietingTable) {
  // R: fisher.test(matrix(c(1, 9, 11, 3), 2)) -> p = 0.002759. The same table read by columns (1/12 vs 9/12)
  // or by rows (1/10 vs 11/14) must give the same p.
  const TestResult cols = FisherExactTwoSided(1, 12, 9, 12);
  EXPECT_NEAR(cols.p_value, 0.0027594561852200835, 1e-12);
  EXPECT_NEAR(cols.effect_size, 1.0 / 12.0 - 9.0 / 12.0, 1e-15);
  EXPECT_NEAR(cols.statistic, (1.0 * 3.0) / (11.0 * 9.0), 1e-15);
  const TestResult rows = FisherExactTwoSided(1, 10, 11, 14);
  EXPECT_NEAR(rows.p_value, 0.0027594561852200835, 1e-12);
  // Group order does not change p; the difference in proportions flips sign.
  const TestResult swapped = FisherExactTwoSided(9, 12, 1, 12);
  EXPECT_NEAR(swapped.p_value, cols.p_value, 1e-15);
  EXPECT_NEAR(swapped.effect_size, -cols.effect_size, 1e-15);
}

TEST(FisherExactTest, OtherTablesAndEdges) {
  // 1/10 vs 9/12 (table [[1,9],[9,3]]): p = 0.003691355 (exact sum over hypergeometric tables).
  EXPECT_NEAR(FisherExactTwoSided(1, 10, 9, 12).p_value, 0.003691355084543939, 1e-12);
  EXPECT_NEAR(FisherExactTwoSided(7, 20, 15, 25).p_value, 0.13616609851854534, 1e-12);
  // Tables whose probabilities tie exactly but are computed from different lgamma terms: the 1e-7 relative
  // tolerance must count them. 0/2 vs 5/8: P(x) = 56, 140, 56 / 252 for x = 0, 1, 2 -> p = 112/252 = 4/9.
  // 1/1 vs 4/9: P(x=0) = P(x=1) = 126/252 -> p = 1.
  EXPECT_NEAR(FisherExactTwoSided(0, 2, 5, 8).p_value, 4.0 / 9.0, 1e-12);
  EXPECT_NEAR(FisherExactTwoSided(1, 1, 4, 9).p_value, 1.0, 1e-12);
  // Identical proportions -> p = 1; zero cells -> infinite odds ratio.
  EXPECT_NEAR(FisherExactTwoSided(5, 10, 5, 10).p_value, 1.0, 1e-12);
  const TestResult perfect = FisherExactTwoSided(4, 4, 0, 4);
  EXPECT_TRUE(std::isinf(perfect.statistic));
  EXPECT_NEAR(perfect.p_value, 2.0 / 70.0, 1e-12);
  const TestResult empty = FisherExactTwoSided(0, 0, 3, 5);
  EXPECT_EQ(empty.p_value, 1.0);
  EXPECT_TRUE(std::isnan(empty.effect_size));
  EXPECT_THROW(FisherExactTwoSided(3, 2, 1, 4), std::invalid_argument);
}

TEST(FisherExactTest, LargeCounts) {
  // n = 1e5 per arm: must not overflow. Equal rates -> p ~ 1. 50% vs 51%: p = 1 - (mass of the tables more
  // likely than the observed one) = 7.898290e-6 (30-digit sum; close to the z-test's 2*Phi(-4.47) ~ 7.7e-6).
  EXPECT_GT(FisherExactTwoSided(50000, 100000, 50000, 100000).p_value, 0.99);
  const TestResult r = FisherExactTwoSided(50000, 100000, 51000, 100000);
  EXPECT_NEAR(r.p_value / 7.898289557214895e-06, 1.0, 1e-6);
  EXPECT_NEAR(r.effect_size, -0.01, 1e-12);
}

// ---------------------------------------------------------------- Two-proportion z

TEST(TwoProportionZTest, EightyVersusSixty) {
  // pooled 0.7, se = sqrt(0.7*0.3*0.02) = 0.0648074, z = 0.2/se = 3.0860670, p = 0.0020282.
  const TestResult r = TwoProportionZTest(80, 100, 60, 100);
  EXPECT_NEAR(r.statistic, 3.0860669992418382, 1e-12);
  EXPECT_NEAR(r.p_value, 0.0020282311484520802, 1e-12);
  EXPECT_NEAR(r.effect_size, 0.4421431880029536, 1e-12);  // 2 asin(sqrt(.8)) - 2 asin(sqrt(.6))
  const TestResult swapped = TwoProportionZTest(60, 100, 80, 100);
  EXPECT_NEAR(swapped.statistic, -r.statistic, 1e-12);
  EXPECT_NEAR(swapped.p_value, r.p_value, 1e-15);
}

TEST(TwoProportionZTest, Edges) {
  const TestResult all = TwoProportionZTest(10, 10, 20, 20);
  EXPECT_EQ(all.statistic, 0.0);
  EXPECT_EQ(all.p_value, 1.0);
  EXPECT_EQ(all.effect_size, 0.0);
  EXPECT_TRUE(std::isnan(TwoProportionZTest(0, 0, 1, 2).p_value));
}

// ---------------------------------------------------------------- Mann-Whitney U

TEST(MannWhitneyUTest, CompleteSeparation) {
  // U_a = 0; mean 4.5, var = 9/12 * 7 = 5.25, z = (4.5 - 0.5)/sqrt(5.25); R wilcox.test(exact=FALSE): 0.08086.
  const TestResult r = MannWhitneyU({1, 2, 3}, {4, 5, 6});
  EXPECT_EQ(r.statistic, 0.0);
  EXPECT_EQ(r.effect_size, -1.0);
  EXPECT_NEAR(r.p_value, 0.08085559837005229, 1e-12);
  const TestResult s = MannWhitneyU({4, 5, 6}, {1, 2, 3});
  EXPECT_EQ(s.statistic, 9.0);
  EXPECT_EQ(s.effect_size, 1.0);
  EXPECT_NEAR(s.p_value, r.p_value, 1e-15);
}

TEST(MannWhitneyUTest, WithTies) {
  // Pooled sorted 1,2,2,2,3,3,4 -> ranks 1,3,3,3,5.5,5.5,7. R_a = 1+3+3+5.5 = 12.5, U_a = 12.5 - 10 = 2.5.
  // Ties: groups of 3 and 2 -> sum(t^3 - t) = 30; var = 12/12 * (8 - 30/42); z = (|2.5 - 6| - 0.5)/sd.
  const std::vector<double> a = {1, 2, 2, 3};
  const std::vector<double> b = {2, 3, 4};
  const TestResult r = MannWhitneyU(a, b);
  EXPECT_DOUBLE_EQ(r.statistic, 2.5);
  EXPECT_NEAR(r.effect_size, 2.0 * 2.5 / 12.0 - 1.0, 1e-15);
  EXPECT_NEAR(r.p_value, 0.2663799233424826, 1e-12);
  const TestResult s = MannWhitneyU(b, a);
  EXPECT_DOUBLE_EQ(r.statistic + s.statistic, 12.0);  // U_a + U_b = n_a n_b
  EXPECT_NEAR(s.effect_size, -r.effect_size, 1e-15);
  EXPECT_NEAR(s.p_value, r.p_value, 1e-15);
}

TEST(MannWhitneyUTest, Degenerate) {
  const TestResult all_tied = MannWhitneyU({1, 1}, {1, 1, 1});
  EXPECT_EQ(all_tied.statistic, 3.0);
  EXPECT_EQ(all_tied.p_value, 1.0);
  EXPECT_EQ(all_tied.effect_size, 0.0);
  const TestResult empty = MannWhitneyU({}, {1, 2});
  EXPECT_TRUE(std::isnan(empty.p_value));
  EXPECT_THROW(MannWhitneyU({std::nan("")}, {1.0}), std::invalid_argument);
}

TEST(MannWhitneyUTest, TinyPValues) {
  // Completely separated samples: z = (n^2/2 - 1/2) / sqrt(n^2 (2n + 1) / 12); p = erfc(z / sqrt 2) (mpmath).
  // At n = 3000 the true p (1.2e-979) is below double range: it must come back as 0 (not throw, not NaN), which
  // the study report prints as "< 1e-300".
  std::vector<double> a(400), b(400);
  for (size_t i = 0; i < a.size(); ++i) {
    a[i] = static_cast<double>(i);
    b[i] = 1000.0 + static_cast<double>(i);
  }
  EXPECT_NEAR(MannWhitneyU(a, b).p_value / 2.4454330676475731414e-132, 1.0, 1e-12);
  std::vector<double> c(3000), d(3000);
  for (size_t i = 0; i < c.size(); ++i) {
    c[i] = static_cast<double>(i);
    d[i] = 10000.0 + static_cast<double>(i);
  }
  const TestResult tiny = MannWhitneyU(c, d);
  EXPECT_GE(tiny.p_value, 0.0);
  EXPECT_LT(tiny.p_value, 1e-300);
  // The same for the z-test and Fisher's exact test (0/2000 vs 2000/2000: p = 2 / C(4000, 2000) ~ 1e-1203).
  EXPECT_EQ(TwoProportionZTest(0, 100000, 100000, 100000).p_value, 0.0);
  EXPECT_EQ(FisherExactTwoSided(0, 2000, 2000, 2000).p_value, 0.0);
}

// ---------------------------------------------------------------- Welch t

TEST(WelchTTestTest, HandComputed) {
  // a: mean 3, var 2.5; b: mean 6, var 20/3. se^2 = 2.5/5 + (20/3)/4 = 13/6, t = -3/sqrt(13/6) = -2.0380987.
  // dof = (13/6)^2 / (0.5^2/4 + (5/3)^2/3) = 4.7494145; p = 2 P(T_4.749 < -2.038) = 0.1000838 (R t.test).
  // Cohen's d: pooled var (4*2.5 + 3*20/3)/7 = 30/7, d = -3/sqrt(30/7) = -1.4491377.
  const TestResult r = WelchTTest({1, 2, 3, 4, 5}, {3, 5, 7, 9});
  EXPECT_NEAR(r.statistic, -2.0380986614602724, 1e-12);
  EXPECT_NEAR(r.p_value, 0.1000838090350076, 1e-10);
  EXPECT_NEAR(r.effect_size, -1.4491376746189439, 1e-12);
  const TestResult s = WelchTTest({3, 5, 7, 9}, {1, 2, 3, 4, 5});
  EXPECT_NEAR(s.statistic, -r.statistic, 1e-12);
  EXPECT_NEAR(s.p_value, r.p_value, 1e-14);
}

TEST(WelchTTestTest, Edges) {
  const TestResult same = WelchTTest({2, 2}, {2, 2, 2});
  EXPECT_EQ(same.p_value, 1.0);
  const TestResult apart = WelchTTest({1, 1}, {2, 2});
  EXPECT_EQ(apart.p_value, 0.0);
  EXPECT_TRUE(std::isinf(apart.statistic));
  EXPECT_TRUE(std::isnan(WelchTTest({1}, {2, 3}).p_value));
  // Identical samples: t = 0, p = 1.
  const TestResult identical = WelchTTest({1, 2, 3}, {1, 2, 3});
  EXPECT_EQ(identical.statistic, 0.0);
  EXPECT_NEAR(identical.p_value, 1.0, 1e-14);
}

// ---------------------------------------------------------------- one-sample (paired) t-test

TEST(OneSampleTTestTest, OneToFour) {
  // mean 2.5, s = sqrt(5/3), t = 2.5 / (s / 2) = 3.8730; dof 3, whose CDF is closed-form:
  // F(t) = 1/2 + (x / (1 + x^2) + atan(x)) / pi with x = t / sqrt(3), p = 2 (1 - F(t)).
  const TestResult r = OneSampleTTest({1, 2, 3, 4});
  EXPECT_NEAR(r.statistic, 3.872983346207417, 1e-12);
  EXPECT_NEAR(r.p_value, 0.030466291662170963, 1e-12);
  EXPECT_NEAR(r.effect_size, 1.9364916731037085, 1e-12);
  const TestResult neg = OneSampleTTest({-1, -2, -3, -4});  // two-sided: the same p
  EXPECT_NEAR(neg.statistic, -r.statistic, 1e-12);
  EXPECT_NEAR(neg.p_value, r.p_value, 1e-15);
}

TEST(OneSampleTTestTest, DegenerateSamples) {
  EXPECT_TRUE(std::isnan(OneSampleTTest({}).p_value));
  EXPECT_TRUE(std::isnan(OneSampleTTest({3}).p_value));
  EXPECT_DOUBLE_EQ(OneSampleTTest({0, 0, 0}).p_value, 1.0);
  const TestResult c = OneSampleTTest({2, 2});
  EXPECT_DOUBLE_EQ(c.p_value, 0.0);
  EXPECT_TRUE(std::isinf(c.statistic) && c.statistic > 0);
}

}  // namespace
}  // namespace uavpursuit::report
