#include "uavpursuit/report/stats.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>

namespace uavpursuit::report {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kPi = 3.14159265358979323846264338327950288;
constexpr double kSqrt2 = 1.41421356237309504880168872420969808;
constexpr double kLogSqrt2Pi = 0.918938533204672741780329736405617640;  // log(sqrt(2 pi))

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

/// Lower-tail standard normal quantile for 0 < p <= 0.5 (result <= 0): Acklam + one Halley step.
double NormalQuantileLower(double p) {
  static constexpr double kA[] = {-3.969683028665376e+01, 2.209460984245205e+02, -2.759285104469687e+02,
                                  1.383577518672690e+02,  -3.066479806614716e+01, 2.506628277459239e+00};
  static constexpr double kB[] = {-5.447609879822406e+01, 1.615858368580409e+02, -1.556989798598866e+02,
                                  6.680131188771972e+01, -1.328068155288572e+01};
  static constexpr double kC[] = {-7.784894002430293e-03, -3.223964580411365e-01, -2.400758277161838e+00,
                                  -2.549732539343734e+00, 4.374664141464968e+00,  2.938163982698783e+00};
  static constexpr double kD[] = {7.784695709041462e-03, 3.224671290700398e-01, 2.445134137142996e+00,
                                  3.754408661907416e+00};
  double x;
  if (p < 0.02425) {
    const double q = std::sqrt(-2.0 * std::log(p));
    x = (((((kC[0] * q + kC[1]) * q + kC[2]) * q + kC[3]) * q + kC[4]) * q + kC[5]) /
        ((((kD[0] * q + kD[1]) * q + kD[2]) * q + kD[3]) * q + 1.0);
  } else {
    const double q = p - 0.5;
    const double r = q * q;
    x = (((((kA[0] * r + kA[1]) * r + kA[2]) * r + kA[3]) * r + kA[4]) * r + kA[5]) * q /
        (((((kB[0] * r + kB[1]) * r + kB[2]) * r + kB[3]) * r + kB[4]) * r + 1.0);
  }
  // Halley step on f(x) = Phi(x) - p. u = f / phi(x), evaluated in log space so that it neither overflows
  // nor underflows deep in the tail.
  const double e = 0.5 * std::erfc(-x / kSqrt2) - p;
  if (e != 0.0) {
    const double u = std::copysign(std::exp(std::log(std::fabs(e)) + kLogSqrt2Pi + 0.5 * x * x), e);
    x -= u / (1.0 + 0.5 * x * u);
  }
  return x;
}

/// Stirling-series remainder lgamma(x) - [(x - 1/2) log x - x + log sqrt(2 pi)], for x >= 100.
double StirlingRemainder(double x) {
  const double r = 1.0 / (x * x);
  return (1.0 / 12.0 - r * (1.0 / 360.0 - r * (1.0 / 1260.0 - r / 1680.0))) / x;
}

/// log(Beta(a, b)). When one argument is large, lgamma(big) - lgamma(big + small) is formed from the Stirling
/// series instead of subtracting two huge lgamma values (which would lose ~1e-9 absolute at dof ~ 1e6).
double LogBeta(double a, double b) {
  const double big = std::max(a, b);
  const double small = std::min(a, b);
  if (big < 100.0) return std::lgamma(a) + std::lgamma(b) - std::lgamma(a + b);
  const double log_ratio = -(big - 0.5) * std::log1p(small / big) - small * std::log(big + small) + small +
                           StirlingRemainder(big) - StirlingRemainder(big + small);
  return std::lgamma(small) + log_ratio;
}

/// Continued fraction for the incomplete beta function (modified Lentz, Numerical Recipes "betacf").
/// Converges quickly for x < (a + 1) / (a + b + 2).
double BetaContinuedFraction(double a, double b, double x) {
  constexpr int kMaxIterations = 1000000;
  constexpr double kEps = 1e-15;
  constexpr double kTiny = 1e-300;
  const double qab = a + b;
  const double qap = a + 1.0;
  const double qam = a - 1.0;
  double c = 1.0;
  double d = 1.0 - qab * x / qap;
  if (std::fabs(d) < kTiny) d = kTiny;
  d = 1.0 / d;
  double h = d;
  for (int m = 1; m <= kMaxIterations; ++m) {
    const double m2 = 2.0 * m;
    double aa = m * (b - m) * x / ((qam + m2) * (a + m2));
    d = 1.0 + aa * d;
    if (std::fabs(d) < kTiny) d = kTiny;
    c = 1.0 + aa / c;
    if (std::fabs(c) < kTiny) c = kTiny;
    d = 1.0 / d;
    h *= d * c;
    aa = -(a + m) * (qab + m) * x / ((a + m2) * (qap + m2));
    d = 1.0 + aa * d;
    if (std::fabs(d) < kTiny) d = kTiny;
    c = 1.0 + aa / c;
    if (std::fabs(c) < kTiny) c = kTiny;
    d = 1.0 / d;
    const double del = d * c;
    h *= del;
    if (std::fabs(del - 1.0) < kEps) break;
  }
  return h;
}

/// Regularized incomplete beta I_x(a, b) with y = 1 - x passed separately (so callers can supply an accurate
/// complement). a, b > 0.
double RegularizedIncompleteBeta(double a, double b, double x, double y) {
  if (x <= 0.0) return 0.0;
  if (y <= 0.0) return 1.0;
  const double log_x = x < 0.5 ? std::log(x) : std::log1p(-y);
  const double log_y = y < 0.5 ? std::log(y) : std::log1p(-x);
  const double log_front = a * log_x + b * log_y - LogBeta(a, b);
  if (x < (a + 1.0) / (a + b + 2.0)) return std::exp(log_front) * BetaContinuedFraction(a, b, x) / a;
  return 1.0 - std::exp(log_front) * BetaContinuedFraction(b, a, y) / b;
}

/// Upper tail P(T > t) for t >= 0 (relative accuracy kept deep in the tail).
double StudentTUpperTail(double t, double dof) {
  const double a = 0.5 * dof;
  if (t > dof) {
    // x = dof / (dof + t^2) computed without forming t^2 (which overflows for |t| > 1e154).
    const double r = (dof / t) / t;
    const double x = r / (1.0 + r);
    if (x < 1e-280) {
      // Far tail: I_x(a, 1/2) = x^a / (a B(a, 1/2)) * (1 + O(x)); x itself may underflow, so use logs.
      const double log_x = std::log(dof) - 2.0 * std::log(t) - std::log1p(r);
      return 0.5 * std::exp(a * log_x - std::log(a) - LogBeta(a, 0.5));
    }
    return 0.5 * RegularizedIncompleteBeta(a, 0.5, x, 1.0 / (1.0 + r));
  }
  const double t2 = t * t;
  if (t2 > dof) {
    const double r = dof / t2;
    return 0.5 * RegularizedIncompleteBeta(a, 0.5, r / (1.0 + r), 1.0 / (1.0 + r));
  }
  const double r = t2 / dof;
  return 0.5 * RegularizedIncompleteBeta(a, 0.5, 1.0 / (1.0 + r), r / (1.0 + r));
}

/// log of the Student t density, safe for huge |t|.
double StudentTLogPdf(double t, double dof) {
  const double at = std::fabs(t);
  const double log_kernel = at > 1e100 ? 2.0 * (std::log(at) - 0.5 * std::log(dof)) + std::log1p((dof / at) / at)
                                       : std::log1p(at * at / dof);  // log(1 + t^2 / dof)
  return -LogBeta(0.5 * dof, 0.5) - 0.5 * std::log(dof) - 0.5 * (dof + 1.0) * log_kernel;
}

/// Initial guess for the upper-tail t quantile (two-sided tail probability two_tail in (0, 1], dof > 2):
/// Hill (1970), algorithm 396, as used by R's qt().
double HillTQuantile(double two_tail, double dof) {
  const double a = 1.0 / (dof - 0.5);
  const double b = 48.0 / (a * a);
  double c = ((20700.0 * a / b - 98.0) * a - 16.0) * a + 96.36;
  const double d = ((94.5 / (b + c) - 3.0) / b + 1.0) * std::sqrt(a * kPi / 2.0) * dof;
  double y = std::pow(d * two_tail, 2.0 / dof);
  if (y > 0.05 + a) {
    // Asymptotic inverse expansion about the normal.
    const double x = NormalQuantileLower(0.5 * two_tail);
    y = x * x;
    if (dof < 5.0) c += 0.3 * (dof - 4.5) * (x + 0.6);
    c = (((0.05 * d * x - 5.0) * x - 7.0) * x - 2.0) * x + b + c;
    y = (((((0.4 * y + 6.3) * y + 36.0) * y + 94.5) / c - y - 3.0) / b + 1.0) * x;
    y = std::expm1(a * y * y);
  } else {
    y = ((1.0 / (((dof + 6.0) / (dof * y) - 0.089 * d - 0.822) * (dof + 2.0) * 3.0) + 0.5 / (dof + 4.0)) * y -
         1.0) * (dof + 1.0) / (dof + 2.0) +
        1.0 / y;
  }
  return std::sqrt(dof * y);
}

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

double NormalCdf(double x) { return 0.5 * std::erfc(-x / kSqrt2); }

double NormalQuantile(double p) {
  if (std::isnan(p) || p < 0.0 || p > 1.0) return kNaN;
  if (p == 0.0) return -kInf;
  if (p == 1.0) return kInf;
  if (p <= 0.5) return NormalQuantileLower(p);
  return -NormalQuantileLower(1.0 - p);  // 1 - p is exact for p in [0.5, 1]
}

double StudentTCdf(double t, double dof) {
  if (std::isnan(t) || std::isnan(dof) || dof <= 0.0) return kNaN;
  if (std::isinf(dof)) return NormalCdf(t);
  if (std::isinf(t)) return t > 0.0 ? 1.0 : 0.0;
  const double tail = StudentTUpperTail(std::fabs(t), dof);
  return t < 0.0 ? tail : 1.0 - tail;
}

double StudentTQuantile(double p, int dof) {
  if (std::isnan(p) || p < 0.0 || p > 1.0 || dof < 1) return kNaN;
  if (p == 0.0) return -kInf;
  if (p == 1.0) return kInf;
  if (p == 0.5) return 0.0;
  const double q = std::min(p, 1.0 - p);  // lower-tail probability, 1 - p exact for p >= 0.5
  const double sign = p < 0.5 ? -1.0 : 1.0;
  const double v = static_cast<double>(dof);
  if (dof == 1) {
    // Cauchy: t = tan(pi (q - 1/2)); formulated to stay accurate both near q = 0 and near q = 1/2.
    const double t = q < 0.25 ? 1.0 / std::tan(kPi * q) : std::tan(kPi * (0.5 - q));
    return sign * t;
  }
  if (dof == 2) {
    const double t = (1.0 - 2.0 * q) / std::sqrt(2.0 * q * (1.0 - q));
    return sign * t;
  }
  // Solve log UpperTail(t) = log q for t > 0 by Newton's method (in log space, so that steps stay large deep in
  // the tail), safeguarded by bisection on the bracket [lo, hi] (geometric bisection when it is wide).
  const double log_q = std::log(q);
  double t = HillTQuantile(2.0 * q, v);
  if (!(t > 0.0) || std::isinf(t)) t = 1.0;
  double lo = 0.0;
  double hi = kInf;
  for (int iter = 0; iter < 300; ++iter) {
    const double tail = StudentTUpperTail(t, v);
    const double g = tail > 0.0 ? std::log(tail) - log_q : -kInf;
    if (g == 0.0) break;
    if (g > 0.0) {
      lo = t;
    } else {
      hi = t;
    }
    // d/dt log S(t) = -pdf(t) / S(t).
    double next = tail > 0.0 ? t + g * std::exp(std::log(tail) - StudentTLogPdf(t, v)) : kNaN;
    if (!(next > lo && next < hi)) {
      if (std::isinf(hi)) {
        next = 2.0 * lo + 1.0;
      } else if (lo > 0.0 && hi > 4.0 * lo) {
        next = std::sqrt(lo) * std::sqrt(hi);
      } else {
        next = 0.5 * (lo + hi);
      }
    }
    const bool converged = std::fabs(next - t) <= 1e-15 * t;
    t = next;
    if (converged) break;
  }
  return sign * t;
}

MeanCi MeanWithTInterval(const std::vector<double>& xs, double level) {
  CheckLevel(level, "MeanWithTInterval");
  const int n = static_cast<int>(xs.size());
  if (n == 0) return {kNaN, kNaN, kNaN, 0};
  const auto [mean, ssd] = MeanAndSsd(xs);
  if (n == 1) return {mean, mean, mean, 1};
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
  // Hypergeometric distribution of the top-left cell given all margins.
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
  return {z, std::erfc(std::fabs(z) / kSqrt2), h};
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
  const double p = z <= 0.0 ? 1.0 : std::min(1.0, std::erfc(z / kSqrt2));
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

}  // namespace uavpursuit::report
