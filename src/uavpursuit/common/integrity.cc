#include "uavpursuit/common/integrity.h"

#include <openssl/evp.h>
#include <zlib.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <iostream>
#include <memory>
#include <mutex>
#include <set>
#include <vector>

#include "uavpursuit/common/atomic_file.h"
#include "uavpursuit/common/error.h"

namespace uavpursuit {

// ---- SHA-256 through OpenSSL's EVP interface (SHA-NI where the CPU has it) ----

struct Sha256::Impl {
  EVP_MD_CTX* ctx = nullptr;
};

Sha256::Sha256() : impl_(std::make_unique<Impl>()) {
  impl_->ctx = EVP_MD_CTX_new();
  UAVP_CHECK(impl_->ctx != nullptr && EVP_DigestInit_ex(impl_->ctx, EVP_sha256(), nullptr) == 1);
}

Sha256::~Sha256() { EVP_MD_CTX_free(impl_->ctx); }

void Sha256::Update(const void* data, size_t n) {
  if (n > 0) UAVP_CHECK(EVP_DigestUpdate(impl_->ctx, data, n) == 1);
}

std::string Sha256::HexDigest() {
  unsigned char md[EVP_MAX_MD_SIZE];
  unsigned int len = 0;
  UAVP_CHECK(EVP_DigestFinal_ex(impl_->ctx, md, &len) == 1 && len == 32);
  static const char* kHex = "0123456789abcdef";
  std::string out(64, '0');
  for (unsigned i = 0; i < 32; ++i) {
    out[2 * i] = kHex[md[i] >> 4];
    out[2 * i + 1] = kHex[md[i] & 15];
  }
  return out;
}

std::string Sha256Hex(const std::string& bytes) {
  Sha256 h;
  h.Update(bytes.data(), bytes.size());
  return h.HexDigest();
}

namespace {

// An open file closed on scope exit.
struct File {
  explicit File(std::FILE* f) : f(f) {}
  ~File() {
    if (f != nullptr) std::fclose(f);
  }
  std::FILE* f;
};

// Hashes the first `n` bytes of an open file (from its start). False if it has fewer.
bool HashPrefix(std::FILE* f, uint64_t n, Sha256* h) {
  if (std::fseek(f, 0, SEEK_SET) != 0) return false;
  // At most 1 MB, no larger than the prefix and not zeroed: a small file's check costs no megabyte memset
  // (it was 37 % of fuzz_checkpoint's time).
  const size_t cap = static_cast<size_t>(std::min<uint64_t>(std::max<uint64_t>(n, 1), 1 << 20));
  const std::unique_ptr<char[]> buf(new char[cap]);
  while (n > 0) {
    const size_t want = static_cast<size_t>(std::min<uint64_t>(n, cap));
    const size_t got = std::fread(buf.get(), 1, want, f);
    if (got != want) return false;
    h->Update(buf.get(), got);
    n -= got;
  }
  return true;
}

constexpr const char* kFooterHead = "\n#uavpursuit-integrity-v1 sha256=";
constexpr const char* kFooterBytes = " bytes=";

bool IsLowerHex(char c) { return (c >= '0' && c <= '9') || (c >= 'a' && c <= 'f'); }

// Parses a footer candidate (exactly kIntegrityFooterSize bytes). Returns false if it does not look like a footer
// at all; sets *damaged if it starts like one but is not well formed.
bool ParseFooter(const std::string& f, std::string* sha, uint64_t* bytes, bool* damaged) {
  *damaged = false;
  const size_t head = std::strlen(kFooterHead), mid = std::strlen(kFooterBytes);
  if (f.size() != kIntegrityFooterSize) return false;
  // "Looks like a footer": its fixed text mostly there. A single flipped byte in it is a damaged footer, not
  // an old file (an old file of our formats ends in a zip record, which shares nothing with this text).
  const std::string tmpl = IntegrityFooter(std::string(64, '0'), 0);
  int fixed_diff = 0;
  for (size_t i = 0; i < f.size(); ++i) {
    const bool variable = (i >= head && i < head + 64) || (i >= head + 64 + mid && i < f.size() - 1);
    if (!variable && f[i] != tmpl[i]) ++fixed_diff;
  }
  if (fixed_diff > 8) return false;
  *damaged = true;
  if (fixed_diff != 0) return true;
  *sha = f.substr(head, 64);
  for (char c : *sha)
    if (!IsLowerHex(c)) return true;
  uint64_t n = 0;
  for (size_t i = head + 64 + mid; i < f.size() - 1; ++i) {
    if (f[i] < '0' || f[i] > '9') return true;
    n = n * 10 + static_cast<uint64_t>(f[i] - '0');
  }
  *bytes = n;
  *damaged = false;
  return true;
}

std::string Corrupted(const std::string& path, const std::string& what, const std::string& why) {
  return path + ": corrupted " + what + " (" + why + "); restore it from a copy or produce it again";
}

// The shared part of both verifications, given the file's size, its tail and a way to hash a prefix.
// `legacy_body`: for an old file `legacy` recognises, what is wrong with its body ("" = nothing; null = not
// checked).
// `head`: the file's first 4 bytes (fewer if it is shorter).
IntegrityResult Verify(uint64_t size, const std::string& head, const std::string& tail,
                       const std::function<bool(uint64_t, Sha256*)>& hash, const std::string& path,
                       const std::string& what, const LegacyFormatTest& legacy,
                       const std::function<std::string()>& legacy_body = nullptr) {
  IntegrityResult r;
  std::string sha;
  uint64_t bytes = 0;
  bool damaged = false;
  const bool footer =
      tail.size() == kIntegrityFooterSize && ParseFooter(tail, &sha, &bytes, &damaged);
  if (!footer) {
    if (legacy && legacy(tail)) {
      if (legacy_body) {
        const std::string why = legacy_body();
        if (!why.empty()) throw InputError(Corrupted(path, what, "no integrity footer, and " + why));
      }
      WarnIntegrity(path + ": " + what + " has no checksum (written before checksums were recorded); loaded unverified");
      r.payload_bytes = size;
      return r;
    }
    // Neither end is one of ours (a zip archive starts PK\3\4): another kind of file, not a damaged one.
    if (head.size() == 4 && head != std::string("PK\x03\x04", 4))
      throw InputError(path + ": not a " + what + " (neither this program's checksum line at its end nor a torch "
                       "archive at its start: another kind of file?)");
    throw InputError(Corrupted(path, what, "no integrity footer and not a " + what + " of an older version"));
  }
  if (damaged) throw InputError(Corrupted(path, what, "damaged integrity footer"));
  if (bytes != size - kIntegrityFooterSize) {
    throw InputError(Corrupted(path, what, "the footer records " + std::to_string(bytes) + " bytes, the file has " +
                                               std::to_string(size - kIntegrityFooterSize)));
  }
  Sha256 h;
  if (!hash(bytes, &h)) throw InputError(path + ": cannot read the " + what + " to verify it");
  if (h.HexDigest() != sha) throw InputError(Corrupted(path, what, "SHA-256 mismatch"));
  r.payload_bytes = bytes;
  r.verified = true;
  return r;
}

// Writes, hashing what it writes, to an open temporary file; errors carry the final path.
class HashingWriter {
 public:
  HashingWriter(std::FILE* f, std::string path) : f_(f), path_(std::move(path)) {}
  // On a failed write the error is kept and the rest is discarded, but the caller is told all was written: the
  // caller may be torch's zip writer, which on a short count throws from its destructor and so terminates the
  // process (found by tests/apps/cli_corrupted_files.sh with a full disk). ThrowIfFailed() reports it after.
  size_t Write(const void* data, size_t n) {
    if (n == 0 || error_ != 0) return n;
    if (std::fwrite(data, 1, n, f_) != n) {
      error_ = errno != 0 ? errno : EIO;
      return n;
    }
    h_.Update(data, n);
    bytes_ += n;
    return n;
  }
  void Finish() {
    ThrowIfFailed();
    const std::string footer = IntegrityFooter(h_.HexDigest(), bytes_);
    if (std::fwrite(footer.data(), 1, footer.size(), f_) != footer.size() || std::fflush(f_) != 0) {
      error_ = errno != 0 ? errno : EIO;
      ThrowIfFailed();
    }
  }
  void ThrowIfFailed() const {
    if (error_ != 0)
      throw InputError(path_ + ": write failed (" + std::strerror(error_) + "); the previous file is unchanged");
  }

 private:
  std::FILE* f_;
  std::string path_;
  Sha256 h_;
  uint64_t bytes_ = 0;
  int error_ = 0;
};

std::mutex& WarnMutex() {
  static std::mutex m;
  return m;
}
std::function<void(const std::string&)>& WarnHandler() {
  static std::function<void(const std::string&)> h;
  return h;
}

}  // namespace

std::string Sha256OfFile(const std::string& path) {
  CheckRegularFile(path);
  File f(std::fopen(path.c_str(), "rb"));
  if (f.f == nullptr) throw InputError(path + ": cannot open (missing or unreadable)");
  Sha256 h;
  std::vector<char> buf(1 << 20);
  for (size_t got; (got = std::fread(buf.data(), 1, buf.size(), f.f)) > 0;) h.Update(buf.data(), got);
  if (std::ferror(f.f)) throw InputError(path + ": read error");
  return h.HexDigest();
}

std::string IntegrityFooter(const std::string& sha256_hex, uint64_t payload_bytes) {
  UAVP_CHECK_EQ(sha256_hex.size(), size_t{64});
  char n[32];
  std::snprintf(n, sizeof n, "%020llu", static_cast<unsigned long long>(payload_bytes));
  std::string f = std::string(kFooterHead) + sha256_hex + kFooterBytes + n + "\n";
  UAVP_CHECK_EQ(f.size(), kIntegrityFooterSize);
  return f;
}

void WriteChecksummedFileAtomic(const std::string& path, const std::string& payload) {
  WriteChecksummedFileAtomicWith(path, [&](const ByteSink& sink) { sink(payload.data(), payload.size()); });
}

void WriteChecksummedFileAtomicWith(const std::string& path, const std::function<void(const ByteSink& sink)>& write) {
  WriteFileAtomicWith(path, [&](const std::string& tmp) {
    File f(std::fopen(tmp.c_str(), "wb"));
    if (f.f == nullptr) throw InputError(path + ": cannot write (" + std::strerror(errno) + ")");
    HashingWriter w(f.f, path);
    try {
      write([&](const void* data, size_t n) { return w.Write(data, n); });
    } catch (...) {
      w.ThrowIfFailed();  // a writer's own error after a failed write: say what failed instead
      throw;
    }
    w.Finish();  // throws if a write failed
  });
}

bool EndsLikeZipArchive(const std::string& tail) {
  // End of central directory: signature PK\5\6, ..., comment length (last 2 bytes) 0.
  if (tail.size() < 22) return false;
  const std::string e = tail.substr(tail.size() - 22);
  return e.compare(0, 4, "PK\x05\x06") == 0 && e[20] == 0 && e[21] == 0;
}

IntegrityResult VerifyChecksummedFile(const std::string& path, const std::string& what, const LegacyFormatTest& legacy) {
  CheckRegularFile(path);
  File f(std::fopen(path.c_str(), "rb"));
  if (f.f == nullptr) throw InputError(path + ": cannot open (missing or unreadable)");
  if (std::fseek(f.f, 0, SEEK_END) != 0) throw InputError(path + ": cannot read (not a regular file?)");
  const long end = std::ftell(f.f);
  if (end < 0) throw InputError(path + ": cannot read (not a regular file?)");
  const uint64_t size = static_cast<uint64_t>(end);
  const size_t tail_n = static_cast<size_t>(std::min<uint64_t>(size, kIntegrityFooterSize));
  std::string tail(tail_n, '\0');
  if (std::fseek(f.f, static_cast<long>(size - tail_n), SEEK_SET) != 0 ||
      std::fread(tail.data(), 1, tail_n, f.f) != tail_n)
    throw InputError(path + ": cannot read");
  std::string head(static_cast<size_t>(std::min<uint64_t>(size, 4)), '\0');
  if (std::fseek(f.f, 0, SEEK_SET) != 0 || std::fread(head.data(), 1, head.size(), f.f) != head.size())
    throw InputError(path + ": cannot read");
  // An old file (no footer: rare, from before checksums) is read whole once for its zip entries' CRC-32s.
  return Verify(size, head, tail, [&](uint64_t n, Sha256* h) { return HashPrefix(f.f, n, h); }, path, what, legacy,
                [&] { return EndsLikeZipArchive(tail) ? ZipEntriesCrcMismatch(ReadFile(path)) : std::string(); });
}

IntegrityResult VerifyChecksummedBytes(const std::string& content, const std::string& path, const std::string& what,
                                       const LegacyFormatTest& legacy) {
  const size_t tail_n = std::min(content.size(), kIntegrityFooterSize);
  const std::string tail = content.substr(content.size() - tail_n);
  return Verify(
      content.size(), content.substr(0, 4), tail,
      [&](uint64_t n, Sha256* h) {
        h->Update(content.data(), static_cast<size_t>(n));
        return true;
      },
      path, what, legacy, [&] { return EndsLikeZipArchive(tail) ? ZipEntriesCrcMismatch(content) : std::string(); });
}

std::string ZipEntriesCrcMismatch(const std::string& zip) {
  // APPNOTE.TXT 4.3: end of central directory (22 bytes, no comment: EndsLikeZipArchive), central directory
  // file headers (PK\1\2, 46 bytes + name + extra + comment), local file headers (PK\3\4, 30 bytes + name +
  // extra) before each entry's data. Little-endian fields.
  const auto u16 = [&](size_t at) -> uint32_t {
    return static_cast<uint8_t>(zip[at]) | static_cast<uint32_t>(static_cast<uint8_t>(zip[at + 1])) << 8;
  };
  const auto u32 = [&](size_t at) -> uint32_t { return u16(at) | u16(at + 2) << 16; };
  if (zip.size() < 22) return "not a zip archive";
  const size_t eocd = zip.size() - 22;
  const uint32_t entries = u16(eocd + 10), cd_size = u32(eocd + 12), cd_at = u32(eocd + 16);
  if (cd_at == 0xffffffffu || entries == 0xffffu) return "";  // zip64: its records are not read here
  if (static_cast<uint64_t>(cd_at) + cd_size > eocd) return "its central directory lies outside the file";
  size_t at = cd_at;
  for (uint32_t e = 0; e < entries; ++e) {
    if (at + 46 > eocd || zip.compare(at, 4, "PK\x01\x02") != 0) return "its central directory is damaged";
    const uint32_t method = u16(at + 10), crc = u32(at + 16), csize = u32(at + 20);
    const uint32_t name_n = u16(at + 28), extra_n = u16(at + 30), comment_n = u16(at + 32), local = u32(at + 42);
    const std::string name = at + 46 + name_n <= eocd ? zip.substr(at + 46, name_n) : std::string("?");
    at += 46 + static_cast<size_t>(name_n) + extra_n + comment_n;
    if (static_cast<uint64_t>(local) + 30 > cd_at || zip.compare(local, 4, "PK\x03\x04") != 0)
      return "entry " + name + ": its local header is damaged";
    const uint64_t data = static_cast<uint64_t>(local) + 30 + u16(local + 26) + u16(local + 28);
    if (data + csize > cd_at) return "entry " + name + ": its data lies outside the file";
    if (method != 0) continue;  // compressed (torch stores its entries): not inflated here
    uLong c = crc32(0L, Z_NULL, 0);
    for (uint64_t off = 0; off < csize;) {  // crc32 takes at most 4 GiB a call
      const uInt n = static_cast<uInt>(std::min<uint64_t>(csize - off, 1u << 30));
      c = crc32(c, reinterpret_cast<const Bytef*>(zip.data() + data + off), n);
      off += n;
    }
    if (static_cast<uint32_t>(c) != crc) return "entry " + name + ": its CRC-32 does not match its data";
  }
  return "";
}

std::string ReadChecksummedFile(const std::string& path, const std::string& what, const LegacyFormatTest& legacy) {
  std::string content = ReadFile(path);
  content.resize(static_cast<size_t>(VerifyChecksummedBytes(content, path, what, legacy).payload_bytes));
  return content;
}

void WarnIntegrity(const std::string& raw) {
  const std::string message = OneLine(raw);  // a path quoted into it may hold any byte
  std::lock_guard<std::mutex> lock(WarnMutex());
  if (WarnHandler()) {
    WarnHandler()(message);
    return;
  }
  static std::set<std::string> seen;  // a file loaded many times (an evaluation per seed) warns once
  if (seen.insert(message).second) std::cerr << "warning: " << message << "\n";
}

void SetIntegrityWarningHandler(std::function<void(const std::string&)> handler) {
  std::lock_guard<std::mutex> lock(WarnMutex());
  WarnHandler() = std::move(handler);
}

}  // namespace uavpursuit
