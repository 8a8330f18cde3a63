// Two methods on the same evaluation episodes (`eval --episodes-csv` with the same --scenario and --seed, or
// an experiment's eval/<scenario>/<method>/seed<s>.episodes.csv): the paired comparison of their successes
// and capture times. Pairing by initial condition is what separates methods whose success rates differ by
// a point or two; the unpaired tests of the report (Fisher) need far more episodes for the same power.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "uavpursuit/eval/evaluator.h"
#include "uavpursuit/report/stats.h"

namespace uavpursuit::eval {

struct PairedComparison {
  int64_t episodes = 0;
  int64_t a_successes = 0, b_successes = 0;
  report::Interval a_ci{0, 0}, b_ci{0, 0};  ///< Wilson 95 %
  /// The discordant episodes (captured by one method only) and the episodes both fail, with the count
  /// expected if the two methods' failures were independent (fails_a x fails_b / episodes).
  int64_t only_a = 0, only_b = 0, both_fail = 0;
  double both_fail_if_independent = 0;
  /// Exact McNemar test: two-sided binomial p of min(only_a, only_b) among the discordant at 1/2 (1 if none).
  double mcnemar_p = 1;
  /// Capture time a - b over the episodes both capture: mean with its 95 % t-interval (NaN if none) and the
  /// paired t-test's two-sided p (report::OneSampleTTest of the differences: NaN under 2 pairs).
  report::MeanCi capture_diff{0, 0, 0, 0};
  double capture_p = 1;
  /// Whether every episode's start fingerprint was recorded in both files and compared (files written
  /// before the fingerprints have none: then only the start seeds were).
  bool starts_compared = true;
};

/// Exact two-sided McNemar p for `only_a` and `only_b` discordant pairs: min(1, 2 P(X <= min)), X ~ Bin(n, 1/2).
double McNemarExactP(int64_t only_a, int64_t only_b);

/// Compares `a` and `b` episode by episode. InputError naming a file and the rule unless both hold episodes
/// (`a` at least one) in the same order from the same starts: episode index, start seed and, where both
/// files recorded it, start fingerprint (env::StartFingerprint) of every row. Files from before the
/// fingerprints: `compare` checks the scenario names their checksum files record instead.
PairedComparison ComparePaired(const std::vector<EpisodeResult>& a, const std::vector<EpisodeResult>& b,
                               const std::string& a_name, const std::string& b_name);

}  // namespace uavpursuit::eval
