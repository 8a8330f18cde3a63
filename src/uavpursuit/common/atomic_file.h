// Atomic file writes: write to "<path>.tmp.<pid>", flush, then rename over <path>. A crash or an error never
// leaves a half-written file where a finished one stood.
#pragma once

#include <functional>
#include <string>
#include <vector>

namespace uavpursuit {

/// Writes `content` to `path` atomically. Throws InputError naming the path if it cannot be written.
void WriteFileAtomic(const std::string& path, const std::string& content);

/// (Both refuse, with an InputError, a `path` that exists and is not a regular file: renaming over a device or
/// a FIFO would replace it.)
///
/// Atomic write by a writer that needs a file name (e.g. a streaming serializer): `write(tmp_path)` fills a
/// temporary file beside `path`, which is then flushed to disk and renamed over `path`. Nothing of the
/// content is held in memory here. If `write` throws, the temporary file is removed and the error propagates.
void WriteFileAtomicWith(const std::string& path, const std::function<void(const std::string& tmp_path)>& write);

/// Several files written as one: each Add writes its content to a temporary file beside its path and flushes
/// it to disk; Commit then renames them into place, in the order added. An Add that fails (a path that cannot
/// be written) throws InputError naming it, and a set destroyed before Commit removes its temporary files:
/// either way every file of the set stands as it was. (Commit's renames, one per file, are the only step a
/// crash can interrupt between two files.)
class StagedFiles {
 public:
  StagedFiles() = default;
  StagedFiles(const StagedFiles&) = delete;
  StagedFiles& operator=(const StagedFiles&) = delete;
  ~StagedFiles();
  /// Stages `content` for `path`; InputError if `path` cannot be written or was already added.
  void Add(const std::string& path, const std::string& content);
  /// Renames every staged file into place; InputError naming the first that fails (the earlier stay renamed).
  void Commit();

 private:
  struct Staged {
    std::string path, tmp;
    long ordinal;
  };
  std::vector<Staged> staged_;
};

/// Reads a whole file. Throws InputError("<path>: cannot open ...") if missing/unreadable, and
/// CheckRegularFile's error if it is not a regular file.
std::string ReadFile(const std::string& path);

/// InputError("<path>: not a regular file (...)") if `path` exists and is anything else (a directory, a
/// device such as /dev/zero, a FIFO): the readers would wait or read forever. A missing path passes (the
/// caller's open reports it). Symbolic links are followed.
void CheckRegularFile(const std::string& path);

/// Whether something exists at `path`; false also when the path cannot be examined (too long, a component not
/// a directory, no permission) -- never throws, unlike std::filesystem::exists, so a user's path reaches the
/// caller's one-line error (found by fuzz_experiment_config: a 300-character scenario path terminated the run).
bool PathExists(const std::string& path) noexcept;

/// Creates a directory and its parents if missing. Throws InputError on failure.
void MakeDirs(const std::string& path);

}  // namespace uavpursuit
