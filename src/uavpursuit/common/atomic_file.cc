#include "uavpursuit/common/atomic_file.h"

#include <fcntl.h>
#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "uavpursuit/common/error.h"

namespace uavpursuit {

namespace {

// ---- crash points for the crash-safety harness (scripts/crash_test.sh; docs/integrity.md) ----
// UAVP_CRASH_POINT="<path substring>:<stage>:<k>" kills the process with SIGKILL at `stage` of the k-th atomic
// write (counting from 1) whose path contains the substring. Stages: "written" (temporary file complete, not
// yet synced), "synced" (synced, not renamed), "renamed" (renamed, directory not synced). Unset: no effect.
struct CrashPoint {
  std::string substring, stage;
  long k = 0;
  std::atomic<long> seen{0};
};

CrashPoint* ParseCrashPoint() {
  const char* v = std::getenv("UAVP_CRASH_POINT");
  if (v == nullptr || *v == '\0') return nullptr;
  const std::string s = v;
  const size_t b = s.rfind(':'), a = b == std::string::npos ? b : s.rfind(':', b - 1);
  if (a == std::string::npos) return nullptr;
  auto* c = new CrashPoint;  // lives for the process
  c->substring = s.substr(0, a);
  c->stage = s.substr(a + 1, b - a - 1);
  c->k = std::atol(s.c_str() + b + 1);
  return c;
}

CrashPoint* TheCrashPoint() {
  static CrashPoint* const c = ParseCrashPoint();
  return c;
}

// Which ordinal this write is among those matching the crash point (0: it does not match).
long CrashOrdinal(const std::string& path) {
  CrashPoint* const c = TheCrashPoint();
  if (c == nullptr || path.find(c->substring) == std::string::npos) return 0;
  return ++c->seen;
}

void MaybeCrash(long ordinal, const char* stage) {
  CrashPoint* const c = TheCrashPoint();
  if (c != nullptr && ordinal == c->k && c->stage == stage) ::raise(SIGKILL);
}

// Syncs the directory holding `path` so the rename itself survives a power loss (best effort: some file
// systems refuse fsync on a directory).
void SyncParentDir(const std::string& path) {
  std::string dir = std::filesystem::path(path).parent_path().string();
  if (dir.empty()) dir = ".";
  const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY);
  if (fd < 0) return;
  ::fsync(fd);
  ::close(fd);
}

// Flushes the finished temporary file of `path` to disk; removes it on failure.
void SyncTemp(const std::string& tmp, const std::string& path, long ordinal) {
  MaybeCrash(ordinal, "written");
  const int fd = ::open(tmp.c_str(), O_RDWR);
  const int err = fd < 0 ? errno : (::fsync(fd) == 0 ? 0 : errno);
  const bool closed = fd < 0 || ::close(fd) == 0;
  if (err != 0 || !closed) {
    std::remove(tmp.c_str());
    throw InputError(path + ": write failed (" + std::strerror(err != 0 ? err : errno) +
                     "); the previous file is unchanged");
  }
  MaybeCrash(ordinal, "synced");
}

// Renames the synced temporary file over `path`; removes it on failure.
void RenameIntoPlace(const std::string& tmp, const std::string& path, long ordinal) {
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const int e = errno;
    std::remove(tmp.c_str());
    throw InputError(path + ": cannot rename into place (" + std::strerror(e) + ")");
  }
  MaybeCrash(ordinal, "renamed");
  SyncParentDir(path);
}

constexpr const char* kTmpInfix = ".tmp.";

std::string TempPathFor(const std::string& path) { return path + kTmpInfix + std::to_string(::getpid()); }

// Removes temporary files of `path` left by processes that no longer run (killed mid-write): a killed
// training would otherwise leave a checkpoint-sized file behind at every kill.
void RemoveStaleTemps(const std::string& path) {
  namespace fs = std::filesystem;
  const fs::path p(path);
  const std::string prefix = p.filename().string() + kTmpInfix;
  std::error_code ec;
  const fs::path dir = p.parent_path().empty() ? fs::path(".") : p.parent_path();
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (name.compare(0, prefix.size(), prefix) != 0) continue;
    const std::string pid_s = name.substr(prefix.size());
    if (pid_s.empty() || pid_s.find_first_not_of("0123456789") != std::string::npos) continue;
    const long pid = std::atol(pid_s.c_str());
    if (pid == ::getpid() || pid <= 0) continue;
    if (::kill(static_cast<pid_t>(pid), 0) != 0 && errno == ESRCH) fs::remove(it->path(), ec);
  }
}

// Writes `content` to the temporary file `tmp` of `path` (not yet synced); InputError naming `path` on failure.
void WriteTemp(const std::string& tmp, const std::string& path, const std::string& content) {
  std::FILE* f = std::fopen(tmp.c_str(), "wb");
  if (f == nullptr) throw InputError(path + ": cannot write (" + std::strerror(errno) + ")");
  const size_t n = std::fwrite(content.data(), 1, content.size(), f);
  int err = n == content.size() ? 0 : errno;
  if (err == 0 && std::fflush(f) != 0) err = errno;
  if (std::fclose(f) != 0 && err == 0) err = errno;
  if (err != 0 || n != content.size())
    throw InputError(path + ": write failed (" + std::strerror(err != 0 ? err : EIO) + "); the previous file is unchanged");
}

}  // namespace

void WriteFileAtomic(const std::string& path, const std::string& content) {
  WriteFileAtomicWith(path, [&](const std::string& tmp) { WriteTemp(tmp, path, content); });
}

void WriteFileAtomicWith(const std::string& path, const std::function<void(const std::string& tmp_path)>& write) {
  CheckRegularFile(path);
  const long ordinal = CrashOrdinal(path);
  RemoveStaleTemps(path);
  const std::string tmp = TempPathFor(path);
  try {
    write(tmp);
  } catch (...) {
    std::remove(tmp.c_str());
    throw;
  }
  SyncTemp(tmp, path, ordinal);
  RenameIntoPlace(tmp, path, ordinal);
}

StagedFiles::~StagedFiles() {
  for (const Staged& f : staged_) std::remove(f.tmp.c_str());
}

void StagedFiles::Add(const std::string& path, const std::string& content) {
  namespace fs = std::filesystem;
  for (const Staged& f : staged_) {
    std::error_code ea, eb;
    const fs::path pa = fs::weakly_canonical(f.path, ea), pb = fs::weakly_canonical(path, eb);
    if (f.path == path || (!ea && !eb && pa == pb))
      throw InputError(path + ": the same file twice among one command's outputs (one would overwrite the other)");
  }
  CheckRegularFile(path);
  const long ordinal = CrashOrdinal(path);
  RemoveStaleTemps(path);
  const std::string tmp = TempPathFor(path);
  try {
    WriteTemp(tmp, path, content);
  } catch (...) {
    std::remove(tmp.c_str());
    throw;
  }
  SyncTemp(tmp, path, ordinal);
  staged_.push_back({path, tmp, ordinal});
}

void StagedFiles::Commit() {
  std::vector<Staged> files;
  files.swap(staged_);
  for (size_t i = 0; i < files.size(); ++i) {
    try {
      RenameIntoPlace(files[i].tmp, files[i].path, files[i].ordinal);
    } catch (...) {
      for (size_t j = i + 1; j < files.size(); ++j) std::remove(files[j].tmp.c_str());
      throw;
    }
  }
}

void CheckRegularFile(const std::string& path) {
  std::error_code ec;
  const std::filesystem::file_status st = std::filesystem::status(path, ec);
  if (ec || !std::filesystem::exists(st) || std::filesystem::is_regular_file(st)) return;
  const char* kind = std::filesystem::is_directory(st) ? "a directory" : "a device, FIFO or socket";
  throw InputError(path + ": not a regular file (" + kind + ")");
}

std::string ReadFile(const std::string& path) {
  CheckRegularFile(path);
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot open (missing or unreadable)");
  std::ostringstream os;
  os << in.rdbuf();
  return os.str();
}

bool PathExists(const std::string& path) noexcept {
  std::error_code ec;
  return std::filesystem::exists(path, ec) && !ec;
}

void MakeDirs(const std::string& path) {
  std::error_code ec;
  std::filesystem::create_directories(path, ec);
  if (ec) throw InputError(path + ": cannot create directory (" + ec.message() + ")");
}

}  // namespace uavpursuit
