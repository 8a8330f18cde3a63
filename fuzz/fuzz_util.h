// Shared by the libFuzzer targets (fuzz/*.cc; docs/integrity.md "Fuzzing"). A target feeds one input to one
// parser or loader of what a user can hand the program. Bad input must end in an InputError with a one-line
// message: anything else (another exception, a crash, a sanitizer report, a multi-line message) is a finding.
#pragma once

#include <unistd.h>

#include <cstdint>
#include <cstdlib>
#include <cstdio>
#include <filesystem>
#include <string>

#include "uavpursuit/common/atomic_file.h"
#include "uavpursuit/common/error.h"
#include "uavpursuit/common/integrity.h"

namespace uavpursuit::fuzz {

/// A directory of this fuzzing process (under $TMPDIR), created once; files in it are rewritten per input.
inline const std::string& WorkDir() {
  static const std::string dir = [] {
    const std::filesystem::path d =
        std::filesystem::temp_directory_path() / ("uavp_fuzz_" + std::to_string(::getpid()));
    std::filesystem::create_directories(d);
    SetIntegrityWarningHandler([](const std::string&) {});  // old-file warnings are expected, not findings
    return d.string();
  }();
  return dir;
}

/// Writes `bytes` to WorkDir()/name and returns the path.
inline std::string PutFile(const std::string& name, const std::string& bytes) {
  const std::string p = WorkDir() + "/" + name;
  std::FILE* f = std::fopen(p.c_str(), "wb");
  if (f == nullptr) std::abort();
  std::fwrite(bytes.data(), 1, bytes.size(), f);
  std::fclose(f);
  return p;
}

/// The first input byte chooses how a binary file is presented: odd = with a valid checksum footer added (so
/// the parser behind the checksum sees the fuzzed bytes), even = as is (the checksum layer itself).
inline std::string AsBinaryFile(const uint8_t* data, size_t size) {
  if (size == 0) return std::string();
  const std::string rest(reinterpret_cast<const char*>(data) + 1, size - 1);
  if ((data[0] & 1) == 0) return rest;
  return rest + IntegrityFooter(Sha256Hex(rest), rest.size());
}

/// Runs `fn`; an InputError is the expected answer to bad input, but its message must be one line
/// (UAVP_FUZZ_VERBOSE=1 prints it: what refused an input).
template <class Fn>
void ExpectInputErrorOrSuccess(Fn&& fn) {
  try {
    fn();
  } catch (const InputError& e) {
    const std::string m = e.what();
    if (std::getenv("UAVP_FUZZ_VERBOSE")) std::fprintf(stderr, "refused: %s\n", m.c_str());
    if (m.empty() || m.find('\n') != std::string::npos) {
      std::fprintf(stderr, "finding: InputError message is not one line: <<%s>>\n", m.c_str());
      std::abort();
    }
  }
}

}  // namespace uavpursuit::fuzz
