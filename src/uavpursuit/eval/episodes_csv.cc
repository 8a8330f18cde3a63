#include "uavpursuit/eval/episodes_csv.h"

#include <cmath>
#include <cstdio>
#include <sstream>

#include "uavpursuit/common/atomic_file.h"
#include "uavpursuit/common/csv.h"
#include "uavpursuit/common/error.h"
#include "uavpursuit/common/integrity.h"
#include "uavpursuit/common/json_file.h"

namespace uavpursuit::eval {
namespace {

// The columns of files from before the start fingerprint; the current files add `start` after them.
constexpr const char* kHeader = "episode,seed,outcome,success,capture_time_s,collisions,crashes,team_reward";

// A start fingerprint as 16 hex digits ("" when not recorded).
std::string StartHex(uint64_t start) {
  if (start == 0) return "";
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(start));
  return buf;
}

}  // namespace

// ReadEpisodesCsv, telling (if asked) whether the file has the start column (a file of this version).
static std::vector<EpisodeResult> ParseEpisodesCsv(const std::string& path, bool* has_start_column);

void WriteEpisodesCsv(const std::string& path, const std::vector<EpisodeResult>& episodes) {
  WriteFileAtomic(path, EpisodesCsvText(episodes));
}

std::string EpisodesCsvText(const std::vector<EpisodeResult>& episodes) {
  std::ostringstream os;
  os.precision(10);
  os << kHeader << ",start\n";
  for (const auto& e : episodes) {
    os << e.episode << ',' << e.seed << ',' << env::ToString(e.stats.outcome) << ',' << (e.stats.success() ? 1 : 0)
       << ',' << (e.stats.success() ? e.stats.capture_time_s : NAN) << ',' << e.stats.collisions << ','
       << e.stats.crashes << ',' << e.stats.team_reward << ',' << StartHex(e.start) << '\n';
  }
  return os.str();
}

std::vector<EpisodeResult> ReadEpisodesCsv(const std::string& path) { return ParseEpisodesCsv(path, nullptr); }

static std::vector<EpisodeResult> ParseEpisodesCsv(const std::string& path, bool* has_start_column) {
  const std::vector<std::string> lines = csv::SplitLines(ReadFile(path));
  const std::string header = lines.empty() ? std::string() : lines[0];
  const bool with_start = header == std::string(kHeader) + ",start";
  if (has_start_column != nullptr) *has_start_column = with_start;
  if (!with_start && header != kHeader)
    throw InputError(path + ":1: unexpected header (expected " + kHeader + ",start)");
  const size_t fields = with_start ? 9 : 8;
  std::vector<EpisodeResult> out;
  for (size_t n = 1; n < lines.size(); ++n) {
    if (lines[n].empty()) continue;
    const size_t lineno = n + 1;
    const std::vector<std::string> f = csv::SplitCommas(lines[n]);
    const std::string where = csv::Where(path, lineno);
    if (f.size() != fields)
      throw InputError(where + "expected " + std::to_string(fields) + " fields, got " + std::to_string(f.size()));
    EpisodeResult r;
    r.episode = static_cast<int>(csv::ParseInt(f[0], path, lineno, "episode", 0));
    if (f[1].empty() || f[1].size() > 20 || f[1].find_first_not_of("0123456789") != std::string::npos ||
        (f[1].size() == 20 && f[1] > "18446744073709551615"))
      throw InputError(where + "column seed must be a whole number in [0, 2^64), got '" + f[1] + "'");
    r.seed = std::stoull(f[1]);
    if (f[3] != "0" && f[3] != "1") throw InputError(where + "column success must be 0 or 1, got '" + f[3] + "'");
    const bool ok = f[3] == "1";
    static const env::Outcome kOutcomes[] = {env::Outcome::kSuccess, env::Outcome::kTimeout,
                                             env::Outcome::kPursuersLost, env::Outcome::kNumericalFailure,
                                             env::Outcome::kEvadersLost};
    bool known = false;
    for (const env::Outcome o : kOutcomes) {
      if (f[2] == env::ToString(o)) r.stats.outcome = o, known = true;
    }
    if (!known)
      throw InputError(where + "column outcome must be success, timeout, pursuers_lost, numerical_failure or "
                       "evaders_lost, got '" + f[2] + "'");
    if (ok != (r.stats.outcome == env::Outcome::kSuccess))
      throw InputError(where + "outcome = " + f[2] + ", success = " + f[3] +
                       ": disagree (success is 1 iff the outcome is success)");
    if (ok) {
      // A successful episode's capture time is a finite time in [0, 1e6] s (the writer never writes another;
      // a NaN one reached the report's Mann-Whitney test: fuzz_study_dir).
      r.stats.capture_time_s = csv::ParseFinite(f[4], path, lineno, "capture_time_s");
      if (!(r.stats.capture_time_s >= 0 && r.stats.capture_time_s <= 1e6))
        throw InputError(where + "capture_time_s = " + f[4] +
                         ": a successful episode's capture time must be a finite number of seconds in [0, 1e6]");
    } else if (f[4] != "nan" && !f[4].empty()) {
      throw InputError(where + "capture_time_s = " + f[4] + ": a failed episode has no capture time (nan)");
    }
    r.stats.collisions = static_cast<int>(csv::ParseInt(f[5], path, lineno, "collisions", 0));
    r.stats.crashes = static_cast<int>(csv::ParseInt(f[6], path, lineno, "crashes", 0));
    r.stats.team_reward = csv::ParseFinite(f[7], path, lineno, "team_reward");
    // Every writer of the column records every episode's fingerprint: an empty one would skip the check.
    if (with_start && (f[8].size() != 16 || f[8].find_first_not_of("0123456789abcdef") != std::string::npos ||
                       (r.start = std::stoull(f[8], nullptr, 16)) == 0))
      throw InputError(where + "start = " + f[8] + ": must be 16 lower-case hex digits, not all zero (a start fingerprint)");
    out.push_back(r);
  }
  return out;
}

std::string EpisodesChecksumPath(const std::string& episodes_csv) { return episodes_csv + ".sha256.json"; }

void WriteEpisodesCsvWithChecksum(const std::string& path, const std::vector<EpisodeResult>& episodes,
                                  const EpisodesProvenance& made_on) {
  StagedFiles files;
  StageEpisodesCsvWithChecksum(&files, path, episodes, made_on);
  files.Commit();
}

void StageEpisodesCsvWithChecksum(StagedFiles* files, const std::string& path, const std::vector<EpisodeResult>& episodes,
                                  const EpisodesProvenance& made_on) {
  const std::string text = EpisodesCsvText(episodes);
  nlohmann::json sum = {{"episodes_csv_sha256", Sha256Hex(text)}, {"scenario", made_on.scenario}};
  if (!made_on.scenario_file.empty() && PathExists(made_on.scenario_file))
    sum["scenario_file_sha256"] = Sha256OfFile(made_on.scenario_file);
  if (!made_on.scenario_digest.empty()) sum["scenario_digest"] = made_on.scenario_digest;
  if (!made_on.policy_sha256.empty()) sum["policy_sha256"] = made_on.policy_sha256;  // the caller's (as loaded)
  else if (!made_on.policy_file.empty() && PathExists(made_on.policy_file))
    sum["policy_sha256"] = Sha256OfFile(made_on.policy_file);
  if (!made_on.trajectory_csv.empty() && PathExists(made_on.trajectory_csv))
    sum["trajectory_csv_sha256"] = Sha256OfFile(made_on.trajectory_csv);
  files->Add(EpisodesChecksumPath(path), ChecksummedJsonText(sum));
  files->Add(path, text);
}

EpisodesProvenance ReadEpisodesProvenance(const std::string& sum_path) {
  const nlohmann::json sum = ReadJsonFile(sum_path);
  if (!sum.is_object() || !sum.contains("episodes_csv_sha256") || !sum["episodes_csv_sha256"].is_string())
    throw InputError(sum_path + ": episodes_csv_sha256: must be the SHA-256 of its episodes file");
  EpisodesProvenance p;
  p.episodes_csv_sha256 = sum["episodes_csv_sha256"].get<std::string>();
  // Each optional: absent in files written before it was recorded.
  const auto text = [&](const char* key, const char* rule, std::string* out) {
    if (!sum.contains(key)) return;
    if (!sum[key].is_string()) throw InputError(sum_path + ": " + key + ": must be " + rule + " (a string)");
    *out = sum[key].get<std::string>();
  };
  text("scenario", "a scenario name", &p.scenario);
  text("scenario_file_sha256", "a SHA-256", &p.scenario_file_sha256);
  text("scenario_digest", "a SHA-256", &p.scenario_digest);
  text("policy_sha256", "a SHA-256", &p.policy_sha256);
  text("trajectory_csv_sha256", "a SHA-256", &p.trajectory_csv_sha256);
  return p;
}

std::vector<EpisodeResult> ReadVerifiedEpisodesCsv(const std::string& path, EpisodesProvenance* made_on) {
  if (made_on != nullptr) *made_on = EpisodesProvenance{};
  // The file itself first: a missing one or a directory is that, not a file without a checksum.
  CheckRegularFile(path);
  if (!PathExists(path)) throw InputError(path + ": cannot open (missing or unreadable)");
  const std::string sum_path = EpisodesChecksumPath(path);
  if (PathExists(sum_path)) {
    const EpisodesProvenance p = ReadEpisodesProvenance(sum_path);
    if (p.episodes_csv_sha256 != Sha256OfFile(path))
      throw InputError(path + ": corrupted evaluation (its SHA-256 differs from the one " + sum_path +
                       " records); delete both to evaluate again");
    if (made_on != nullptr) *made_on = p;
    return ReadEpisodesCsv(path);
  }
  // Files with start fingerprints were always written with their checksum: without it, it was removed.
  bool with_start = false;
  std::vector<EpisodeResult> rows = ParseEpisodesCsv(path, &with_start);
  if (with_start)
    throw InputError(path + ": its checksum file " + sum_path + " is missing (every file with a start column is "
                     "written with one): cannot verify it; evaluate again");
  WarnIntegrity(path + ": evaluation has no checksum (written before checksums were recorded); read unverified");
  return rows;
}

}  // namespace uavpursuit::eval
