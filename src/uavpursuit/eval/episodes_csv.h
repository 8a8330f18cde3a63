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

/// What an episodes file was made on, recorded in its checksum file (each "" when not recorded: files from
/// before it). Written: `scenario` (the scenario's name: with the start seeds, what pairs files from before
/// the rows' start fingerprints), `scenario_file` (its file, whose SHA-256 is recorded), `scenario_digest`
/// (env::Scenario::content_digest: what an experiment's re-run checks its evaluations against) and
/// `policy_file` (a policy file evaluated, whose SHA-256 is recorded). Read back: the same, with the two files'
/// recorded SHA-256 in `scenario_file_sha256` and `policy_sha256`, and the episodes file's own.
struct EpisodesProvenance {
  std::string scenario, scenario_file, scenario_digest, policy_file;
  std::string trajectory_csv;  ///< a study's recording of the same evaluation ("" none), hashed beside it
  /// Read back; policy_sha256 also written when given (the policy as it was loaded), else hashed from policy_file.
  std::string scenario_file_sha256, policy_sha256, episodes_csv_sha256, trajectory_csv_sha256;
};

/// WriteEpisodesCsv with its checksum (EpisodesChecksumPath) written first, so a crash between the two leaves
/// no episodes file (an experiment evaluates it again) and a file changed since is detected when read back;
/// the checksum file also records `made_on`.
void WriteEpisodesCsvWithChecksum(const std::string& path, const std::vector<EpisodeResult>& episodes,
                                  const EpisodesProvenance& made_on);
/// The same two files staged among others (common/atomic_file.h StagedFiles): the checksum renamed first.
void StageEpisodesCsvWithChecksum(StagedFiles* files, const std::string& path, const std::vector<EpisodeResult>& episodes,
                                  const EpisodesProvenance& made_on);
/// ReadEpisodesCsv verified against the checksum beside it: InputError "<path>: corrupted evaluation ..." on a
/// mismatch (or a damaged checksum file); a file without one (written before checksums were recorded) is read
/// with one integrity warning. A file with the start column and no checksum beside it is refused (its checksum
/// was removed). `made_on` (optional): what the checksum file records (ReadEpisodesProvenance).
std::vector<EpisodeResult> ReadVerifiedEpisodesCsv(const std::string& path, EpisodesProvenance* made_on = nullptr);
/// The provenance a checksum file (EpisodesChecksumPath) records, verified; InputError on a damaged one.
EpisodesProvenance ReadEpisodesProvenance(const std::string& checksum_path);

}  // namespace uavpursuit::eval
