// Per-episode evaluation results on disk (an experiment's eval/<scenario>/<method>/seed<s>.episodes.csv).
#pragma once

#include <string>
#include <vector>

#include "uavpursuit/eval/evaluator.h"

namespace uavpursuit::eval {

/// Header `episode,seed,outcome,success,capture_time_s,collisions,crashes,team_reward`; atomic write.
void WriteEpisodesCsv(const std::string& path, const std::vector<EpisodeResult>& episodes);
/// The text WriteEpisodesCsv writes (e.g. to record its checksum first).
std::string EpisodesCsvText(const std::vector<EpisodeResult>& episodes);
/// Reads a file written by WriteEpisodesCsv; InputError "<path>:<line>: <rule>" on anything else.
std::vector<EpisodeResult> ReadEpisodesCsv(const std::string& path);

}  // namespace uavpursuit::eval
