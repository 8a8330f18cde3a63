#include "uavpursuit/eval/episodes_csv.h"

#include <cmath>
#include <cstdio>
#include <sstream>

#include "uavpursuit/common/atomic_file.h"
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

std::vector<EpisodeResult> ReadEpisodesCsv(const std::string& path) {
  std::istringstream in(ReadFile(path));
  std::string line;
  std::getline(in, line);
  const bool with_start = line == std::string(kHeader) + ",start";
  if (!with_start && line != kHeader)
    throw InputError(path + ":1: unexpected header (expected " + kHeader + ",start)");
  const size_t fields = with_start ? 9 : 8;
  std::vector<EpisodeResult> out;
  int lineno = 1;
  while (std::getline(in, line)) {
    ++lineno;
    if (line.empty()) continue;
    std::vector<std::string> f;
    std::stringstream ss(line);
    std::string x;
    while (std::getline(ss, x, ',')) f.push_back(x);
    if (with_start && f.size() == 8 && !line.empty() && line.back() == ',') f.emplace_back();  // getline drops a last empty field
    if (f.size() != fields)
      throw InputError(path + ":" + std::to_string(lineno) + ": expected " + std::to_string(fields) + " fields");
    const std::string where = path + ":" + std::to_string(lineno) + ": ";
    // Whole numbers as the writer writes them: digits only (std::stoi would read "0.5" as 0 and "-3" as -3).
    const auto whole = [&](const std::string& v, const char* key) {
      if (v.empty() || v.size() > 9 || v.find_first_not_of("0123456789") != std::string::npos)
        throw InputError(where + key + " = " + v + ": must be a whole number >= 0");
      return std::stoi(v);
    };
    const auto number = [&](const std::string& v, const char* key) {  // the whole field, not a prefix of it
      size_t used = 0;
      const double d = std::stod(v, &used);
      if (used != v.size()) throw InputError(where + key + " = " + v + ": must be a number");
      return d;
    };
    try {
      EpisodeResult r;
      r.episode = whole(f[0], "episode");
      if (f[1].empty() || f[1].find_first_not_of("0123456789") != std::string::npos)
        throw InputError(where + "seed = " + f[1] + ": must be a whole number >= 0 (a start seed)");
      r.seed = std::stoull(f[1]);
      if (f[3] != "0" && f[3] != "1") throw InputError(where + "success = " + f[3] + ": must be 0 or 1");
      const bool ok = f[3] == "1";
      static const env::Outcome kOutcomes[] = {env::Outcome::kSuccess, env::Outcome::kTimeout,
                                               env::Outcome::kPursuersLost, env::Outcome::kNumericalFailure,
                                               env::Outcome::kEvadersLost};
      bool known = false;
      for (const env::Outcome o : kOutcomes) {
        if (f[2] == env::ToString(o)) r.stats.outcome = o, known = true;
      }
      if (!known)
        throw InputError(where + "outcome = " + f[2] +
                         ": must be success, timeout, pursuers_lost, numerical_failure or evaders_lost");
      if (ok != (r.stats.outcome == env::Outcome::kSuccess))
        throw InputError(where + "outcome = " + f[2] + ", success = " + f[3] + ": disagree (success is 1 iff the outcome is success)");
      if (!ok && f[4] != "nan" && !f[4].empty())
        throw InputError(where + "capture_time_s = " + f[4] + ": a failed episode has no capture time (nan)");
      r.stats.capture_time_s = ok ? number(f[4], "capture_time_s") : 0.0;
      r.stats.collisions = whole(f[5], "collisions");
      r.stats.crashes = whole(f[6], "crashes");
      r.stats.team_reward = number(f[7], "team_reward");
      // A successful episode's capture time is a finite time in [0, 1e6] s (the writer never writes another;
      // a NaN one reached the report's Mann-Whitney test: fuzz_study_dir).
      if (ok && !(r.stats.capture_time_s >= 0 && r.stats.capture_time_s <= 1e6))
        throw InputError(where + "capture_time_s = " + f[4] +
                         ": a successful episode's capture time must be a finite number of seconds >= 0");
      if (!std::isfinite(r.stats.team_reward))
        throw InputError(where + "team_reward = " + f[7] + ": must be finite");
      if (with_start && !f[8].empty()) {
        if (f[8].size() != 16 || f[8].find_first_not_of("0123456789abcdef") != std::string::npos ||
            (r.start = std::stoull(f[8], nullptr, 16)) == 0)
          throw InputError(path + ":" + std::to_string(lineno) + ": start = " + f[8] +
                           ": must be 16 lower-case hex digits, not all zero (a start fingerprint), or empty");
      }
      out.push_back(r);
    } catch (const InputError&) {
      throw;
    } catch (const std::exception&) {
      throw InputError(path + ":" + std::to_string(lineno) + ": malformed number");
    }
  }
  return out;
}

std::string EpisodesChecksumPath(const std::string& episodes_csv) { return episodes_csv + ".sha256.json"; }

void WriteEpisodesCsvWithChecksum(const std::string& path, const std::vector<EpisodeResult>& episodes,
                                  const std::string& scenario) {
  StagedFiles files;
  StageEpisodesCsvWithChecksum(&files, path, episodes, scenario);
  files.Commit();
}

void StageEpisodesCsvWithChecksum(StagedFiles* files, const std::string& path, const std::vector<EpisodeResult>& episodes,
                                  const std::string& scenario) {
  const std::string text = EpisodesCsvText(episodes);
  files->Add(EpisodesChecksumPath(path),
             ChecksummedJsonText({{"episodes_csv_sha256", Sha256Hex(text)}, {"scenario", scenario}}));
  files->Add(path, text);
}

std::vector<EpisodeResult> ReadVerifiedEpisodesCsv(const std::string& path, std::string* scenario) {
  // The file itself first: a missing one or a directory is that, not a file without a checksum.
  CheckRegularFile(path);
  if (!PathExists(path)) throw InputError(path + ": cannot open (missing or unreadable)");
  const std::string sum_path = EpisodesChecksumPath(path);
  if (scenario != nullptr) scenario->clear();
  if (PathExists(sum_path)) {
    const nlohmann::json sum = ReadJsonFile(sum_path);
    if (!sum.is_object() || !sum.contains("episodes_csv_sha256") || !sum["episodes_csv_sha256"].is_string())
      throw InputError(sum_path + ": episodes_csv_sha256: must be the SHA-256 of " + path);
    if (sum["episodes_csv_sha256"].get<std::string>() != Sha256OfFile(path))
      throw InputError(path + ": corrupted evaluation (its SHA-256 differs from the one " + sum_path +
                       " records); delete both to evaluate again");
    if (sum.contains("scenario")) {  // absent in files written before it was recorded
      if (!sum["scenario"].is_string()) throw InputError(sum_path + ": scenario: must be a scenario name (a string)");
      if (scenario != nullptr) *scenario = sum["scenario"].get<std::string>();
    }
  } else {
    WarnIntegrity(path + ": evaluation has no checksum (written before checksums were recorded); read unverified");
  }
  return ReadEpisodesCsv(path);
}

}  // namespace uavpursuit::eval
