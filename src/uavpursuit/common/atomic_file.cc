#include "uavpursuit/common/atomic_file.h"

#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "uavpursuit/common/error.h"

namespace uavpursuit {

namespace {

// Flushes the finished temporary file to disk and renames it over `path`; removes it on failure.
void SyncAndRename(const std::string& tmp, const std::string& path) {
  std::FILE* f = std::fopen(tmp.c_str(), "rb+");
  const bool ok = f != nullptr && ::fsync(::fileno(f)) == 0;
  if (f != nullptr) std::fclose(f);
  if (!ok) {
    std::remove(tmp.c_str());
    throw InputError(path + ": write failed (disk full?)");
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    std::remove(tmp.c_str());
    throw InputError(path + ": cannot rename into place (" + std::strerror(errno) + ")");
  }
}

std::string TempPathFor(const std::string& path) { return path + ".tmp." + std::to_string(::getpid()); }

}  // namespace

void WriteFileAtomic(const std::string& path, const std::string& content) {
  WriteFileAtomicWith(path, [&](const std::string& tmp) {
    std::FILE* f = std::fopen(tmp.c_str(), "wb");
    if (f == nullptr) throw InputError(path + ": cannot write (" + std::strerror(errno) + ")");
    const size_t n = std::fwrite(content.data(), 1, content.size(), f);
    const bool ok = n == content.size() && std::fflush(f) == 0;
    std::fclose(f);
    if (!ok) throw InputError(path + ": write failed (disk full?)");
  });
}

void WriteFileAtomicWith(const std::string& path, const std::function<void(const std::string& tmp_path)>& write) {
  const std::string tmp = TempPathFor(path);
  try {
    write(tmp);
  } catch (...) {
    std::remove(tmp.c_str());
    throw;
  }
  SyncAndRename(tmp, path);
}

std::string ReadFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot open (missing or unreadable)");
  std::ostringstream os;
  os << in.rdbuf();
  return os.str();
}

void MakeDirs(const std::string& path) {
  std::error_code ec;
  std::filesystem::create_directories(path, ec);
  if (ec) throw InputError(path + ": cannot create directory (" + ec.message() + ")");
}

}  // namespace uavpursuit
