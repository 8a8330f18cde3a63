// Reading the project's own JSON outputs back (study.json, done.json, eval summaries) with user-facing errors,
// and writing the state files that are read back with a checksum inside them.
#pragma once

#include <cmath>
#include <string>

#include <nlohmann/json.hpp>

namespace uavpursuit {

/// The key of a JSON object's own checksum: "sha256:<hex>" of the object without that key, dumped compactly
/// (nlohmann's dump(): sorted keys, no spaces). Checks the content, not its spacing.
inline constexpr const char* kJsonChecksumKey = "checksum";

/// Reads and parses a JSON file. Throws InputError "<path>: cannot open ..." if it is missing or unreadable and
/// "<path>: not valid JSON (...)" if it does not parse. An object holding kJsonChecksumKey is verified
/// ("<path>: corrupted ..." on a mismatch) and returned without that key; one without it is returned as is,
/// with a one-line warning (common/integrity.h) if `warn_if_unchecked`.
/// `verified` (optional) tells whether a checksum was there and held.
nlohmann::json ReadJsonFile(const std::string& path, bool warn_if_unchecked = false, bool* verified = nullptr);

/// An integer of a JSON file read back: `v` must be a JSON integer within int's range (nlohmann's get<int>()
/// of a float such as 3e39 is undefined behaviour: fuzz_study_dir); otherwise InputError "<what>: must be an
/// integer". JsonInt(j, key, def, what): the same for j[key], `def` when the key is absent.
int JsonInt(const nlohmann::json& v, const std::string& what);
int JsonInt(const nlohmann::json& j, const char* key, int def, const std::string& what);

/// A number for a JSON file: `v`, or null where it is NaN or infinite (JSON has neither).
inline nlohmann::json FiniteOrNull(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

/// `j` as JSON text (indent < 0: compact): nlohmann's dump, with any byte of a string that is not UTF-8 (a
/// path or a label given on the command line) written as U+FFFD instead of throwing. Every JSON the project
/// writes goes through it.
inline std::string DumpJson(const nlohmann::json& j, int indent = -1) {
  return j.dump(indent, ' ', false, nlohmann::json::error_handler_t::replace);
}

/// Writes the object `j` atomically as indented JSON with its checksum (kJsonChecksumKey) added.
void WriteChecksummedJsonFile(const std::string& path, const nlohmann::json& j);
/// The text WriteChecksummedJsonFile writes (e.g. to stage it with other files: common/atomic_file.h).
std::string ChecksummedJsonText(const nlohmann::json& j);

}  // namespace uavpursuit
