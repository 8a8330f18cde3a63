// Per-episode evaluation results on disk (an experiment's eval/<scenario>/<method>/seed<s>.episodes.csv).
#pragma once

#include <string>
#include <vector>

#include "uavpursuit/common/atomic_file.h"
#include "uavpursuit/eval/evaluator.h"

namespace uavpursuit::eval {

/// Header `episode,seed,outcome,success,capture_time_s,collisions,crashes,team_reward,start` (start: the
/// episode's env::StartFingerprint in 16 hex digits); atomic write.
void WriteEpisodesCsv(const std::string& path, const std::vector<EpisodeResult>& episodes);
/// The text WriteEpisodesCsv writes (e.g. to record its checksum first).
std::string EpisodesCsvText(const std::vector<EpisodeResult>& episodes);
/// Reads a file written by WriteEpisodesCsv, or by the writer before `start` (read as 0: not recorded);
/// InputError "<path>:<line>: <rule>" on anything else.
std::vector<EpisodeResult> ReadEpisodesCsv(const std::string& path);

/// Beside an `.episodes.csv`: the checksummed JSON recording its SHA-256 ("episodes_csv_sha256").
std::string EpisodesChecksumPath(const std::string& episodes_csv);
/// WriteEpisodesCsv with its checksum (EpisodesChecksumPath) written first, so a crash between the two leaves
/// no episodes file (an experiment evaluates it again) and a file changed since is detected when read back.
/// The checksum file also records the name of the scenario the episodes ran on ("scenario"): with the start
/// seeds, what pairs files from before the rows' start fingerprints.
/// `scenario_file` (optional): the scenario's file, whose SHA-256 is recorded too ("scenario_file_sha256"), so a
/// comparison can tell two files evaluated on the same starts of differently edited scenarios apart.
/// `scenario_digest` (optional): the scenario's env::Scenario::content_digest ("scenario_digest"), what an
/// experiment's re-run checks its finished evaluations against.
void WriteEpisodesCsvWithChecksum(const std::string& path, const std::vector<EpisodeResult>& episodes,
                                  const std::string& scenario, const std::string& scenario_file = "",
                                  const std::string& scenario_digest = "");
/// The same two files staged among others (common/atomic_file.h StagedFiles): the checksum renamed first.
void StageEpisodesCsvWithChecksum(StagedFiles* files, const std::string& path, const std::vector<EpisodeResult>& episodes,
                                  const std::string& scenario, const std::string& scenario_file = "",
                                  const std::string& scenario_digest = "");
/// ReadEpisodesCsv verified against the checksum beside it: InputError "<path>: corrupted evaluation ..." on a
/// mismatch (or a damaged checksum file); a file without one (written before checksums were recorded) is read
/// with one integrity warning. `scenario` (optional): the recorded scenario name, "" if none was recorded.
/// A file with the start column and no checksum beside it is refused (its checksum was removed).
/// `scenario_file_sha256`, `scenario_digest` (optional): the recorded scenario file's SHA-256 and content
/// digest, "" if not recorded.
std::vector<EpisodeResult> ReadVerifiedEpisodesCsv(const std::string& path, std::string* scenario = nullptr,
                                                   std::string* scenario_file_sha256 = nullptr,
                                                   std::string* scenario_digest = nullptr);

}  // namespace uavpursuit::eval
