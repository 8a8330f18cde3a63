// File integrity: SHA-256 (OpenSSL) and the checksum footer that every binary file the project writes and later
// reads back carries (policy files, training checkpoints). See docs/integrity.md.
//
// A checksummed file is its payload (e.g. a torch archive, byte for byte what it would be without integrity)
// followed by one fixed-size text line, the footer:
//   "\n#uavpursuit-integrity-v1 sha256=<64 lower-case hex digits> bytes=<payload size, 20 decimal digits>\n"
// The SHA-256 is over the payload's bytes. So `head -c <bytes> FILE | sha256sum` checks a file with coreutils.
// A file without a footer is accepted only if it ends like a file of its format written before footers existed
// (an old file, loaded with a one-line warning); anything else (a damaged footer, a wrong size, a wrong digest)
// is an InputError "<path>: corrupted: ...".
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>

namespace uavpursuit {

/// Incremental SHA-256.
class Sha256 {
 public:
  Sha256();
  ~Sha256();
  Sha256(const Sha256&) = delete;
  Sha256& operator=(const Sha256&) = delete;
  void Update(const void* data, size_t n);
  /// The digest as 64 lower-case hex digits; the object must not be updated afterwards.
  std::string HexDigest();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// SHA-256 of a byte string / of a whole file (streamed; InputError if unreadable), as 64 hex digits.
std::string Sha256Hex(const std::string& bytes);
std::string Sha256OfFile(const std::string& path);

/// The footer's size in bytes and the footer for a payload.
inline constexpr size_t kIntegrityFooterSize = 125;
std::string IntegrityFooter(const std::string& sha256_hex, uint64_t payload_bytes);

/// A writer's byte sink: appends n bytes and returns n (always; a failed write is reported when the file is finished).
using ByteSink = std::function<size_t(const void* data, size_t n)>;

/// Writes `payload` + its footer to `path` atomically (common/atomic_file.h).
void WriteChecksummedFileAtomic(const std::string& path, const std::string& payload);
/// Streaming variant: `write(sink)` produces the payload through `sink`, hashed as it goes to the temporary
/// file (nothing is held in memory); the footer follows, then fsync and rename.
void WriteChecksummedFileAtomicWith(const std::string& path, const std::function<void(const ByteSink& sink)>& write);

/// Recognises a file of some format written before footers existed, from its last bytes (up to
/// kIntegrityFooterSize of them; fewer if the file is shorter).
using LegacyFormatTest = std::function<bool(const std::string& tail)>;
/// A zip archive (torch's format) ends with its end-of-central-directory record and no comment.
bool EndsLikeZipArchive(const std::string& tail);

/// Why the zip archive `zip` (the whole file) is damaged: an entry whose stored data does not match the
/// CRC-32 its central directory records, or headers outside the file; "" if every stored entry matches (zip64
/// archives and compressed entries are not checked). Both verifications apply it to an old file without footer
/// that ends like a zip archive (VerifyChecksummedFile reads such a file whole once), so a damaged old policy
/// file or checkpoint is refused, not loaded with a warning.
std::string ZipEntriesCrcMismatch(const std::string& zip);

/// What a verification found.
struct IntegrityResult {
  uint64_t payload_bytes = 0;  ///< the bytes before the footer (the whole file for an old file)
  bool verified = false;       ///< false: an old file without footer (a warning was issued)
};

/// Verifies the file at `path` (streamed, not held in memory). `what` names the kind of file for messages
/// ("policy file", "checkpoint"). Throws InputError "<path>: corrupted: ..." on a damaged footer, a size or
/// digest mismatch or a file without footer that `legacy` does not recognise; warns (WarnIntegrity) for an old
/// file `legacy` recognises.
IntegrityResult VerifyChecksummedFile(const std::string& path, const std::string& what, const LegacyFormatTest& legacy);
/// The same for a file already read into memory (`content` is the whole file).
IntegrityResult VerifyChecksummedBytes(const std::string& content, const std::string& path, const std::string& what,
                                       const LegacyFormatTest& legacy);
/// Reads, verifies and returns the payload of a checksummed file.
std::string ReadChecksummedFile(const std::string& path, const std::string& what, const LegacyFormatTest& legacy);

/// Integrity warnings (an old file without checksum): one line each, handed to the handler. The default prints
/// "warning: <message>" to stderr, each distinct message once per process. nullptr restores the default.
void WarnIntegrity(const std::string& message);
void SetIntegrityWarningHandler(std::function<void(const std::string&)> handler);

}  // namespace uavpursuit
