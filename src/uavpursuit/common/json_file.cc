#include "uavpursuit/common/json_file.h"

#include <climits>

#include "uavpursuit/common/atomic_file.h"
#include "uavpursuit/common/error.h"
#include "uavpursuit/common/integrity.h"

namespace uavpursuit {

namespace {
constexpr const char* kPrefix = "sha256:";
}

nlohmann::json ReadJsonFile(const std::string& path, bool warn_if_unchecked, bool* verified) {
  if (verified != nullptr) *verified = false;
  const std::string text = ReadFile(path);
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    throw InputError(path + ": not valid JSON (" + std::string(e.what()) + ")");
  }
  if (!j.is_object()) return j;
  const auto it = j.find(kJsonChecksumKey);
  if (it == j.end()) {
    if (warn_if_unchecked) WarnIntegrity(path + ": has no checksum (written before checksums were recorded); read unverified");
    return j;
  }
  const std::string recorded = it->is_string() ? it->get<std::string>() : std::string();
  j.erase(it);
  if (recorded.compare(0, std::string(kPrefix).size(), kPrefix) != 0 || recorded != kPrefix + Sha256Hex(DumpJson(j))) {
    throw InputError(path + ": corrupted (its " + std::string(kJsonChecksumKey) +
                     " does not match its content); restore it from a copy or produce it again");
  }
  if (verified != nullptr) *verified = true;
  return j;
}

std::string ChecksummedJsonText(const nlohmann::json& j) {
  UAVP_CHECK(j.is_object() && !j.contains(kJsonChecksumKey));
  nlohmann::json out = j;
  out[kJsonChecksumKey] = kPrefix + Sha256Hex(DumpJson(j));
  return DumpJson(out, 2) + "\n";
}

void WriteChecksummedJsonFile(const std::string& path, const nlohmann::json& j) {
  WriteFileAtomic(path, ChecksummedJsonText(j));
}

int JsonInt(const nlohmann::json& v, const std::string& what) {
  const bool ok = (v.is_number_unsigned() && v.get<uint64_t>() <= static_cast<uint64_t>(INT_MAX)) ||
                  (v.is_number_integer() && !v.is_number_unsigned() && v.get<int64_t>() >= INT_MIN &&
                   v.get<int64_t>() <= INT_MAX);
  if (!ok) throw InputError(what + ": must be an integer (got " + DumpJson(v).substr(0, 40) + ")");
  return static_cast<int>(v.get<int64_t>());
}

int JsonInt(const nlohmann::json& j, const char* key, int def, const std::string& what) {
  if (!j.is_object() || !j.contains(key)) return def;
  return JsonInt(j.at(key), what + ": " + key);
}

}  // namespace uavpursuit
