#include "uavpursuit/common/data_path.h"

#include <filesystem>
#include <system_error>

namespace uavpursuit {

std::string FindDataPath(const std::string& rel) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (rel.empty() || fs::path(rel).is_absolute() || fs::exists(rel, ec)) return rel;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const fs::path beside = exe.parent_path().parent_path() / rel;
    if (fs::exists(beside, ec)) return beside.string();
  }
#ifdef UAVP_SOURCE_DIR
  const fs::path src = fs::path(UAVP_SOURCE_DIR) / rel;
  if (fs::exists(src, ec)) return src.string();
#endif
  return rel;
}

std::string ResolveConfigPath(const std::string& p, const std::string& cfg_path) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (p.empty() || fs::path(p).is_absolute() || fs::exists(p, ec)) return p;
  const fs::path beside = fs::path(cfg_path).parent_path() / p;
  if (fs::exists(beside, ec)) return beside.string();
  return FindDataPath(p);
}

}  // namespace uavpursuit
