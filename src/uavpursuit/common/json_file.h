// Reading the project's own JSON outputs back (study.json, done.json, eval summaries) with user-facing errors.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

namespace uavpursuit {

/// Reads and parses a JSON file. Throws InputError "<path>: cannot open ..." if it is missing or unreadable and
/// "<path>: not valid JSON (...)" if it does not parse.
nlohmann::json ReadJsonFile(const std::string& path);

}  // namespace uavpursuit
