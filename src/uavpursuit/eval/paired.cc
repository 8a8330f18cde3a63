#include "uavpursuit/eval/paired.h"

#include <algorithm>
#include <cmath>

#include <boost/math/distributions/binomial.hpp>

#include "uavpursuit/common/error.h"

namespace uavpursuit::eval {

double McNemarExactP(int64_t only_a, int64_t only_b) {
  const int64_t n = only_a + only_b;
  if (n == 0) return 1;
  const boost::math::binomial_distribution<double> bin(static_cast<double>(n), 0.5);
  return std::min(1.0, 2 * boost::math::cdf(bin, static_cast<double>(std::min(only_a, only_b))));
}

PairedComparison ComparePaired(const std::vector<EpisodeResult>& a, const std::vector<EpisodeResult>& b,
                               const std::string& a_name, const std::string& b_name) {
  if (a.size() != b.size()) {
    throw InputError(b_name + ": " + std::to_string(b.size()) + " episodes against " + std::to_string(a.size()) +
                     " in " + a_name + " (the same --episodes and --seed pair them)");
  }
  if (a.empty()) throw InputError(a_name + ": no episodes");
  PairedComparison c;
  c.episodes = static_cast<int64_t>(a.size());
  std::vector<double> diffs;
  for (size_t i = 0; i < a.size(); ++i) {
    if (a[i].episode != b[i].episode || a[i].seed != b[i].seed) {
      throw InputError(b_name + ": episode row " + std::to_string(i + 1) + " is episode " + std::to_string(b[i].episode) +
                       " from start seed " + std::to_string(b[i].seed) + ", " + a_name + "'s is episode " +
                       std::to_string(a[i].episode) + " from " + std::to_string(a[i].seed) +
                       ": not the same initial conditions (evaluate both with the same --scenario and --seed)");
    }
    if (a[i].start != 0 && b[i].start != 0 && a[i].start != b[i].start) {
      throw InputError(b_name + ": episode " + std::to_string(b[i].episode) +
                       " starts from another initial condition than in " + a_name +
                       " (its start fingerprint differs: another scenario or --seed, a scenario file changed, or a build "
                       "whose math library rounds differently)");
    }
    if (a[i].start == 0 || b[i].start == 0) c.starts_compared = false;
    const bool sa = a[i].stats.success(), sb = b[i].stats.success();
    c.a_successes += sa;
    c.b_successes += sb;
    c.only_a += sa && !sb;
    c.only_b += sb && !sa;
    c.both_fail += !sa && !sb;
    if (sa && sb) diffs.push_back(a[i].stats.capture_time_s - b[i].stats.capture_time_s);
  }
  c.a_ci = report::WilsonInterval(c.a_successes, c.episodes);
  c.b_ci = report::WilsonInterval(c.b_successes, c.episodes);
  c.both_fail_if_independent =
      static_cast<double>(c.episodes - c.a_successes) * static_cast<double>(c.episodes - c.b_successes) / c.episodes;
  c.mcnemar_p = McNemarExactP(c.only_a, c.only_b);
  c.capture_diff = report::MeanWithTInterval(diffs);
  c.capture_p = report::OneSampleTTest(diffs).p_value;
  return c;
}

}  // namespace uavpursuit::eval
