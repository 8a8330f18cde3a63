#include "uavpursuit/common/json_file.h"

#include "uavpursuit/common/atomic_file.h"
#include "uavpursuit/common/error.h"

namespace uavpursuit {

nlohmann::json ReadJsonFile(const std::string& path) {
  const std::string text = ReadFile(path);
  try {
    return nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    throw InputError(path + ": not valid JSON (" + std::string(e.what()) + ")");
  }
}

}  // namespace uavpursuit
