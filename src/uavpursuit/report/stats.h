// Small statistics for evaluation reports: confidence intervals for success rates and means across seeds,
// and two-sample tests comparing policies. The normal and Student t distributions come from Boost.Math
// (header-only; near machine precision), the rest is <cmath>. Everything is deterministic (the bootstrap uses
// its own seeded generator), so results are identical from run to run.
//
// Invalid arguments that are programming errors (counts out of range, confidence level outside (0, 1),
// NaN inside a rank test) throw std::invalid_argument. Degenerate but legal inputs (empty samples) give
// NaN results as documented on each function.
#pragma once

#include <cstdint>
#include <vector>

namespace uavpursuit::report {

/// A closed interval [lo, hi].
struct Interval {
  /// Lower bound.
  double lo;
  /// Upper bound.
  double hi;
};

/// Wilson score interval for a binomial proportion `successes / n` at normal quantile `z` (default: 95%).
/// Returns {0, 1} when n == 0; lo is exactly 0 when successes == 0 and hi exactly 1 when successes == n.
/// Throws std::invalid_argument unless 0 <= successes <= n and z >= 0.
Interval WilsonInterval(int64_t successes, int64_t n, double z = 1.959963984540054);

/// Standard normal cumulative distribution function P(Z <= x) (Boost.Math, full double accuracy; NaN for NaN).
double NormalCdf(double x);

/// Standard normal quantile: the x with NormalCdf(x) == p (Boost.Math, relative error ~1e-16). Returns -inf
/// for p == 0, +inf for p == 1, NaN outside [0, 1] or for NaN.
double NormalQuantile(double p);

/// Student t cumulative distribution function P(T <= t) with `dof` degrees of freedom (any real dof > 0;
/// +inf dof gives the normal CDF). Boost.Math's incomplete beta, evaluated in long double: ~1e-16 relative in
/// the lower tail for any dof (checked against mpmath up to dof 1e8) and for any finite t. Returns NaN for
/// NaN input or dof <= 0.
double StudentTCdf(double t, double dof);

/// Student t quantile: the t with StudentTCdf(t, dof) == p, for integer dof >= 1 (Boost.Math; StudentTCdf
/// of the result reproduces p to ~1e-13 relative, even for p ~ 1e-300).
/// Returns -inf / +inf for p == 0 / p == 1, NaN for p outside [0, 1] or dof < 1.
double StudentTQuantile(double p, int dof);

/// A sample mean with a two-sided confidence interval.
struct MeanCi {
  /// Sample mean.
  double mean;
  /// Lower confidence bound.
  double lo;
  /// Upper confidence bound.
  double hi;
  /// Number of observations.
  int n;
};

/// Mean of `xs` with the two-sided Student t confidence interval mean +- t_{(1+level)/2, n-1} * s / sqrt(n)
/// (s = sample standard deviation). n == 1 gives lo == hi == mean; n == 0 gives NaN mean and bounds.
/// Throws std::invalid_argument unless 0 < level < 1.
MeanCi MeanWithTInterval(const std::vector<double>& xs, double level = 0.95);

/// Percentile bootstrap interval for the mean of `xs`: `resamples` resamples with replacement drawn from a
/// splitmix64 generator seeded with `seed` (same inputs and seed -> same interval on every platform), bounds
/// at the (1 -+ level)/2 quantiles of the resampled means (linear interpolation). Empty `xs` gives
/// {NaN, NaN}. Throws std::invalid_argument unless resamples >= 1 and 0 < level < 1.
Interval BootstrapMeanInterval(const std::vector<double>& xs, uint64_t seed, int resamples = 2000,
                               double level = 0.95);

/// Result of a two-sample test; the meaning of each field is given by the test function.
struct TestResult {
  /// Test statistic (odds ratio, z, U or t).
  double statistic;
  /// Two-sided p-value in [0, 1].
  double p_value;
  /// Effect size (difference in proportions, Cohen's h, rank-biserial correlation or Cohen's d).
  double effect_size;
};

/// Fisher's exact test on the 2x2 table [[a_success, a_n - a_success], [b_success, b_n - b_success]].
/// p_value: two-sided, the sum of the hypergeometric probabilities of all tables with the same margins whose
/// probability is <= the observed one (relative tolerance 1e-7, as R's fisher.test); computed in log space
/// with lgamma so it works for n up to ~1e5 and beyond. statistic: sample odds ratio
/// a_success * (b_n - b_success) / ((a_n - a_success) * b_success), may be +inf (NaN for 0/0).
/// effect_size: a_success / a_n - b_success / b_n (NaN if a group is empty).
/// Throws std::invalid_argument unless 0 <= success <= n for both groups.
TestResult FisherExactTwoSided(int64_t a_success, int64_t a_n, int64_t b_success, int64_t b_n);

/// Two-proportion z-test with pooled variance. statistic: z = (p_a - p_b) / sqrt(p (1 - p) (1/a_n + 1/b_n))
/// with p the pooled proportion (z = 0, p_value = 1 when p is 0 or 1). p_value: two-sided normal.
/// effect_size: Cohen's h = 2 asin(sqrt(p_a)) - 2 asin(sqrt(p_b)). All NaN if a group is empty.
/// Throws std::invalid_argument unless 0 <= success <= n for both groups.
TestResult TwoProportionZTest(int64_t a_success, int64_t a_n, int64_t b_success, int64_t b_n);

/// Mann-Whitney U (Wilcoxon rank-sum) test. statistic: U of sample a (number of pairs with a > b, ties
/// counting 1/2), so U_a + U_b == n_a * n_b. p_value: two-sided normal approximation with tie correction and
/// continuity correction, capped at 1 (1 when every value is tied). effect_size: rank-biserial correlation
/// 2 U_a / (n_a n_b) - 1 in [-1, 1], positive when a tends to be larger. Any empty sample gives NaN for all
/// fields. Throws std::invalid_argument if a value is NaN.
TestResult MannWhitneyU(const std::vector<double>& a, const std::vector<double>& b);

/// Welch's unequal-variance t-test. statistic: t = (mean_a - mean_b) / sqrt(s_a^2 / n_a + s_b^2 / n_b).
/// p_value: two-sided, Student t with Welch-Satterthwaite degrees of freedom (if both variances are 0:
/// p = 1 for equal means, 0 otherwise). effect_size: Cohen's d with the pooled standard deviation (+-inf or
/// NaN when that is 0). All NaN unless both samples have at least 2 values.
TestResult WelchTTest(const std::vector<double>& a, const std::vector<double>& b);

/// One-sample t-test of mean(d) = 0, e.g. on paired differences d_i = a_i - b_i (the paired t-test).
/// statistic: t = mean / (s / sqrt(n)); p_value: two-sided, Student t with n - 1 degrees of freedom (if s is
/// 0: p = 1 for a zero mean, 0 otherwise); effect_size: mean / s (Cohen's d_z, +-inf or NaN when s is 0).
/// All NaN under 2 values.
TestResult OneSampleTTest(const std::vector<double>& d);

}  // namespace uavpursuit::report
