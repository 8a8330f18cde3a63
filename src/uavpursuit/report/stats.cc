#include "uavpursuit/report/stats.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>

#include <boost/math/distributions/normal.hpp>
#include <boost/math/distributions/students_t.hpp>

namespace uavpursuit::report {
namespace {

namespace bm = boost::math;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

// Boost.Math throws on domain, pole, overflow and evaluation errors by default. Reports must never throw on a
// legal but extreme input, so every error returns its IEEE value instead: NaN for a domain error, +-inf for an
// overflow (a quantile at p = 0 or 1), 0 for an underflow (a p-value below double range, which the report prints
// as "< 1e-300"). Doubles are still promoted to long double internally (Boost's default, for accuracy).
using Policy = bm::policies::policy<
    bm::policies::domain_error<bm::policies::ignore_error>, bm::policies::pole_error<bm::policies::ignore_error>,
    bm::policies::overflow_error<bm::policies::ignore_error>,
    bm::policies::underflow_error<bm::policies::ignore_error>,
    bm::policies::evaluation_error<bm::policies::ignore_error>,
    bm::policies::rounding_error<bm::policies::ignore_error>>;
using Normal = bm::normal_distribution<double, Policy>;
using StudentT = bm::students_t_distribution<double, Policy>;
using StudentTLong = bm::students_t_distribution<long double, Policy>;

/// Two-sided standard normal p-value P(|Z| >= |z|) (relative accuracy kept deep in the tail).
double NormalTwoSidedP(double z) { return 2.0 * bm::cdf(bm::complement(Normal(), std::fabs(z))); }

/// Throws std::invalid_argument unless 0 <= successes <= n.
void CheckCounts(int64_t successes, int64_t n, const char* what) {
  if (n < 0 || successes < 0 || successes > n) {
    throw std::invalid_argument(std::string(what) + ": need 0 <= successes <= n, got " + std::to_string(successes) +
                                " of " + std::to_string(n));
  }
}

/// Throws std::invalid_argument unless 0 < level < 1.
void CheckLevel(double level, const char* what) {
  if (!(level > 0.0 && level < 1.0)) {
    throw std::invalid_argument(std::string(what) + ": confidence level must be in (0, 1), got " +
                                std::to_string(level));
  }
}

/// Deterministic splitmix64 generator (Steele, Lea & Flood 2014), self-contained so that bootstrap results do
/// not depend on the standard library's distributions.
class SplitMix64 {
 public:
  explicit SplitMix64(uint64_t seed) : state_(seed) {}

  /// Next 64 uniformly distributed bits.
  uint64_t Next() {
    uint64_t z = (state_ += 0x9E3779B97F4A7C15ULL);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    return z ^ (z >> 31);
  }

  /// Unbiased uniform integer in [0, n), n >= 1 (rejection sampling).
  uint64_t Below(uint64_t n) {
    const uint64_t threshold = (0 - n) % n;  // 2^64 mod n
    for (;;) {
      const uint64_t r = Next();
      if (r >= threshold) return r % n;
    }
  }

 private:
  uint64_t state_;
};

/// Mean and sum of squared deviations (two-pass with correction), for a non-empty sample.
std::pair<double, double> MeanAndSsd(const std::vector<double>& xs) {
  const double n = static_cast<double>(xs.size());
  double sum = 0.0;
  for (double x : xs) sum += x;
  double mean = sum / n;
  double correction = 0.0;
  for (double x : xs) correction += x - mean;
  mean += correction / n;
  double ssd = 0.0;
  for (double x : xs) ssd += (x - mean) * (x - mean);
  return {mean, ssd};
}

/// log(n choose k).
double LogChoose(int64_t n, int64_t k) {
  return std::lgamma(static_cast<double>(n) + 1.0) - std::lgamma(static_cast<double>(k) + 1.0) -
         std::lgamma(static_cast<double>(n - k) + 1.0);
}

}  // namespace

Interval WilsonInterval(int64_t successes, int64_t n, double z) {
  CheckCounts(successes, n, "WilsonInterval");
  if (!(z >= 0.0)) throw std::invalid_argument("WilsonInterval: z must be >= 0");
  if (n == 0) return {0.0, 1.0};
  const double nn = static_cast<double>(n);
  const double p = static_cast<double>(successes) / nn;
  const double z2 = z * z;
  const double denom = 1.0 + z2 / nn;
  const double center = (p + z2 / (2.0 * nn)) / denom;
  const double half = z * std::sqrt(p * (1.0 - p) / nn + z2 / (4.0 * nn * nn)) / denom;
  Interval out{std::max(0.0, center - half), std::min(1.0, center + half)};
  if (successes == 0) out.lo = 0.0;
  if (successes == n) out.hi = 1.0;
  return out;
}

double NormalCdf(double x) { return bm::cdf(Normal(), x); }  // NaN -> NaN (domain-error policy)

double NormalQuantile(double p) {
  if (std::isnan(p) || p < 0.0 || p > 1.0) return kNaN;
  return bm::quantile(Normal(), p);  // -inf / +inf at p = 0 / 1 (overflow policy)
}

double StudentTCdf(double t, double dof) {
  if (std::isnan(t) || std::isnan(dof) || dof <= 0.0) return kNaN;
  // In long double, so that Boost's t * t cannot overflow for any finite double t (in double it does for
  // |t| > 1e154, which made StudentTCdf(-1e200, 1) 0 instead of 3.2e-201). +inf dof gives the normal CDF.
  return static_cast<double>(bm::cdf(StudentTLong(static_cast<long double>(dof)), static_cast<long double>(t)));
}

double StudentTQuantile(double p, int dof) {
  if (std::isnan(p) || p < 0.0 || p > 1.0 || dof < 1) return kNaN;
  return bm::quantile(StudentT(static_cast<double>(dof)), p);  // -inf / +inf at p = 0 / 1
}

MeanCi MeanWithTInterval(const std::vector<double>& xs, double level) {
  CheckLevel(level, "MeanWithTInterval");
  const int n = static_cast<int>(xs.size());
  if (n == 0) return {kNaN, kNaN, kNaN, 0};
  const auto [mean, ssd] = MeanAndSsd(xs);
  if (n == 1) return {mean, kNaN, kNaN, 1};  // no spread from one value: the interval is undefined, not [x, x]
  const double sd = std::sqrt(ssd / (n - 1));
  const double half = StudentTQuantile(1.0 - 0.5 * (1.0 - level), n - 1) * sd / std::sqrt(static_cast<double>(n));
  return {mean, mean - half, mean + half, n};
}

Interval BootstrapMeanInterval(const std::vector<double>& xs, uint64_t seed, int resamples, double level) {
  CheckLevel(level, "BootstrapMeanInterval");
  if (resamples < 1) throw std::invalid_argument("BootstrapMeanInterval: resamples must be >= 1");
  if (xs.empty()) return {kNaN, kNaN};
  const uint64_t n = xs.size();
  SplitMix64 rng(seed);
  std::vector<double> means(static_cast<size_t>(resamples));
  for (double& m : means) {
    double sum = 0.0;
    for (uint64_t i = 0; i < n; ++i) sum += xs[static_cast<size_t>(rng.Below(n))];
    m = sum / static_cast<double>(n);
  }
  std::sort(means.begin(), means.end());
  // Sample quantile with linear interpolation between order statistics (R type 7).
  const auto quantile = [&means](double prob) {
    const double h = (static_cast<double>(means.size()) - 1.0) * prob;
    const size_t k = static_cast<size_t>(std::floor(h));
    if (k + 1 >= means.size()) return means.back();
    return means[k] + (h - static_cast<double>(k)) * (means[k + 1] - means[k]);
  };
  const double alpha = 1.0 - level;
  return {quantile(0.5 * alpha), quantile(1.0 - 0.5 * alpha)};
}

TestResult FisherExactTwoSided(int64_t a_success, int64_t a_n, int64_t b_success, int64_t b_n) {
  CheckCounts(a_success, a_n, "FisherExactTwoSided (a)");
  CheckCounts(b_success, b_n, "FisherExactTwoSided (b)");
  const int64_t a_fail = a_n - a_success;
  const int64_t b_fail = b_n - b_success;
  const double num = static_cast<double>(a_success) * static_cast<double>(b_fail);
  const double den = static_cast<double>(a_fail) * static_cast<double>(b_success);
  const double odds_ratio = den != 0.0 ? num / den : (num != 0.0 ? kInf : kNaN);
  const double diff = (a_n > 0 && b_n > 0) ? static_cast<double>(a_success) / static_cast<double>(a_n) -
                                                 static_cast<double>(b_success) / static_cast<double>(b_n)
                                           : kNaN;
  // Hypergeometric distribution of the top-left cell given all margins, in log space with std::lgamma.
  // (Boost's hypergeometric_distribution pdf was measured far slower here: it factorises into primes for
  // 1755 <= n <= 104729, taking 1.3 s at n = 1e4 and 270 s at n = 1e5, against 0.1 ms and 18 ms for this loop.)
  const int64_t n = a_n + b_n;
  const int64_t k = a_success + b_success;
  const int64_t x_min = std::max<int64_t>(0, k - b_n);
  const int64_t x_max = std::min(k, a_n);
  const double log_denominator = LogChoose(n, k);
  const auto log_prob = [&](int64_t x) { return LogChoose(a_n, x) + LogChoose(b_n, k - x) - log_denominator; };
  const double threshold = log_prob(a_success) + std::log1p(1e-7);
  double p = 0.0;
  for (int64_t x = x_min; x <= x_max; ++x) {
    const double lp = log_prob(x);
    if (lp <= threshold) p += std::exp(lp);
  }
  return {odds_ratio, std::min(1.0, p), diff};
}

TestResult TwoProportionZTest(int64_t a_success, int64_t a_n, int64_t b_success, int64_t b_n) {
  CheckCounts(a_success, a_n, "TwoProportionZTest (a)");
  CheckCounts(b_success, b_n, "TwoProportionZTest (b)");
  if (a_n == 0 || b_n == 0) return {kNaN, kNaN, kNaN};
  const double na = static_cast<double>(a_n);
  const double nb = static_cast<double>(b_n);
  const double pa = static_cast<double>(a_success) / na;
  const double pb = static_cast<double>(b_success) / nb;
  const double pooled = static_cast<double>(a_success + b_success) / (na + nb);
  const double h = 2.0 * std::asin(std::sqrt(pa)) - 2.0 * std::asin(std::sqrt(pb));
  const double se = std::sqrt(pooled * (1.0 - pooled) * (1.0 / na + 1.0 / nb));
  if (se == 0.0) return {0.0, 1.0, h};  // pooled proportion 0 or 1: both groups identical
  const double z = (pa - pb) / se;
  return {z, NormalTwoSidedP(z), h};
}

TestResult MannWhitneyU(const std::vector<double>& a, const std::vector<double>& b) {
  if (a.empty() || b.empty()) return {kNaN, kNaN, kNaN};
  std::vector<std::pair<double, bool>> all;  // (value, is_from_a)
  all.reserve(a.size() + b.size());
  for (double x : a) all.emplace_back(x, true);
  for (double x : b) all.emplace_back(x, false);
  for (const auto& [x, from_a] : all) {
    if (std::isnan(x)) throw std::invalid_argument("MannWhitneyU: NaN in sample");
  }
  std::sort(all.begin(), all.end(), [](const auto& l, const auto& r) { return l.first < r.first; });
  double rank_sum_a = 0.0;
  double tie_term = 0.0;  // sum over tie groups of t^3 - t
  for (size_t i = 0; i < all.size();) {
    size_t j = i;
    while (j < all.size() && all[j].first == all[i].first) ++j;
    const double average_rank = 0.5 * static_cast<double>(i + 1 + j);  // ranks i+1 .. j
    for (size_t m = i; m < j; ++m) {
      if (all[m].second) rank_sum_a += average_rank;
    }
    const double t = static_cast<double>(j - i);
    tie_term += t * t * t - t;
    i = j;
  }
  const double na = static_cast<double>(a.size());
  const double nb = static_cast<double>(b.size());
  const double total = na + nb;
  const double u_a = rank_sum_a - na * (na + 1.0) / 2.0;
  const double r = 2.0 * u_a / (na * nb) - 1.0;
  const double variance = na * nb / 12.0 * ((total + 1.0) - tie_term / (total * (total - 1.0)));
  if (!(variance > 0.0)) return {u_a, 1.0, r};  // every value tied
  const double z = (std::fabs(u_a - na * nb / 2.0) - 0.5) / std::sqrt(variance);
  const double p = z <= 0.0 ? 1.0 : std::min(1.0, NormalTwoSidedP(z));
  return {u_a, p, r};
}

TestResult WelchTTest(const std::vector<double>& a, const std::vector<double>& b) {
  if (a.size() < 2 || b.size() < 2) return {kNaN, kNaN, kNaN};
  const double na = static_cast<double>(a.size());
  const double nb = static_cast<double>(b.size());
  const auto [mean_a, ssd_a] = MeanAndSsd(a);
  const auto [mean_b, ssd_b] = MeanAndSsd(b);
  const double var_a = ssd_a / (na - 1.0);
  const double var_b = ssd_b / (nb - 1.0);
  const double diff = mean_a - mean_b;
  const double d = diff / std::sqrt((ssd_a + ssd_b) / (na + nb - 2.0));
  const double wa = var_a / na;
  const double wb = var_b / nb;
  const double se2 = wa + wb;
  if (se2 == 0.0) {
    if (diff == 0.0) return {0.0, 1.0, d};
    return {diff > 0.0 ? kInf : -kInf, 0.0, d};
  }
  const double t = diff / std::sqrt(se2);
  const double dof = se2 * se2 / (wa * wa / (na - 1.0) + wb * wb / (nb - 1.0));
  const double p = std::min(1.0, 2.0 * StudentTCdf(-std::fabs(t), dof));
  return {t, p, d};
}

TestResult OneSampleTTest(const std::vector<double>& d) {
  if (d.size() < 2) return {kNaN, kNaN, kNaN};
  const double n = static_cast<double>(d.size());
  const auto [mean, ssd] = MeanAndSsd(d);
  const double sd = std::sqrt(ssd / (n - 1.0));
  const double dz = mean / sd;
  if (sd == 0.0) {
    if (mean == 0.0) return {0.0, 1.0, kNaN};
    return {mean > 0.0 ? kInf : -kInf, 0.0, dz};
  }
  const double t = mean / (sd / std::sqrt(n));
  return {t, std::min(1.0, 2.0 * StudentTCdf(-std::fabs(t), n - 1.0)), dz};
}

}  // namespace uavpursuit::report
