// File integrity (common/integrity.h, common/json_file.h, common/atomic_file.h): SHA-256 against the standard's
// vectors, the checksum footer round trip, every single-byte and sampled multi-byte corruption and every
// truncation detected, old files accepted with a warning, JSON state files, and atomic writes that leave the
// previous file intact when the disk is full.
#include "uavpursuit/common/integrity.h"

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/resource.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "uavpursuit/common/atomic_file.h"
#include "uavpursuit/common/error.h"
#include "uavpursuit/common/json_file.h"
#include "uavpursuit/common/rng.h"
#include "../test_util.h"

namespace uavpursuit {
namespace {

namespace fs = std::filesystem;

std::string TempDir(const std::string& name) { return test::FreshTempDir("integrity_" + name); }

// Collects integrity warnings for the lifetime of the object.
struct WarningCollector {
  std::vector<std::string> lines;
  WarningCollector() {
    SetIntegrityWarningHandler([this](const std::string& m) { lines.push_back(m); });
  }
  ~WarningCollector() { SetIntegrityWarningHandler(nullptr); }
};

// A payload that ends like a zip archive (an end-of-central-directory record without comment), as torch
// archives do; `n` bytes in all.
// A genuine zip archive of n bytes (n >= 100): one stored entry "d" of n - 100 random bytes with its CRC-32
// (a bitwise CRC-32 here, independent of the zlib one the loader uses), as torch writes its archives.
std::string ZipLikePayload(size_t n, uint64_t seed) {
  Rng rng(seed);
  const size_t k = n - 100;
  std::string data(k, '\0');
  for (char& c : data) c = static_cast<char>(rng.NextU64() & 0xFF);
  uint32_t crc = 0xffffffffu;
  for (unsigned char c : data) {
    crc ^= c;
    for (int b = 0; b < 8; ++b) crc = (crc >> 1) ^ (0xedb88320u & (0u - (crc & 1u)));
  }
  crc = ~crc;
  auto le = [](uint32_t v, int bytes) {
    std::string out;
    for (int i = 0; i < bytes; ++i) out += static_cast<char>((v >> (8 * i)) & 0xFF);
    return out;
  };
  const uint32_t size = static_cast<uint32_t>(k);
  std::string z = "PK\x03\x04" + le(20, 2) + le(0, 2) + le(0, 2) + le(0, 4) + le(crc, 4) + le(size, 4) + le(size, 4) +
                  le(1, 2) + le(0, 2) + "d" + data;
  const uint32_t cd_at = static_cast<uint32_t>(z.size());
  z += "PK\x01\x02" + le(20, 2) + le(20, 2) + le(0, 2) + le(0, 2) + le(0, 4) + le(crc, 4) + le(size, 4) + le(size, 4) +
       le(1, 2) + le(0, 2) + le(0, 2) + le(0, 2) + le(0, 2) + le(0, 4) + le(0, 4) + "d";
  z += "PK\x05\x06" + le(0, 2) + le(0, 2) + le(1, 2) + le(1, 2) + le(47, 4) + le(cd_at, 4) + le(0, 2);
  EXPECT_EQ(z.size(), n);
  EXPECT_EQ(ZipEntriesCrcMismatch(z), "");
  return z;
}

bool IsCorrupted(const std::string& content) {
  try {
    VerifyChecksummedBytes(content, "f.bin", "test file", EndsLikeZipArchive);
    return false;
  } catch (const InputError& e) {
    return std::string(e.what()).find("f.bin: corrupted test file") == 0;
  }
}

TEST(Sha256Test, MatchesTheStandardVectors) {
  // FIPS 180-2 examples.
  EXPECT_EQ(Sha256Hex(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(Sha256Hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(Sha256Hex("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq"),
            "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
  // Incremental updates give the one-shot digest.
  Sha256 h;
  h.Update("ab", 2);
  h.Update("c", 1);
  EXPECT_EQ(h.HexDigest(), Sha256Hex("abc"));
}

TEST(IntegrityTest, FooterRoundTripAndCoreutilsCheck) {
  const std::string dir = TempDir("roundtrip");
  const std::string path = dir + "/a.bin", payload = ZipLikePayload(1000, 1);
  WriteChecksummedFileAtomic(path, payload);
  const std::string content = ReadFile(path);
  ASSERT_EQ(content.size(), payload.size() + kIntegrityFooterSize);
  EXPECT_EQ(content.substr(0, payload.size()), payload);  // the payload is unchanged
  EXPECT_EQ(content.substr(payload.size()), IntegrityFooter(Sha256Hex(payload), payload.size()));
  EXPECT_EQ(content.substr(payload.size()),
            "\n#uavpursuit-integrity-v1 sha256=" + Sha256Hex(payload) + " bytes=00000000000000001000\n");
  WarningCollector w;
  const IntegrityResult r = VerifyChecksummedFile(path, "test file", EndsLikeZipArchive);
  EXPECT_TRUE(r.verified);
  EXPECT_EQ(r.payload_bytes, payload.size());
  EXPECT_EQ(ReadChecksummedFile(path, "test file", EndsLikeZipArchive), payload);
  EXPECT_TRUE(w.lines.empty());
  // The streamed writer produces the same file.
  WriteChecksummedFileAtomicWith(dir + "/b.bin", [&](const ByteSink& sink) {
    sink(payload.data(), 400);
    sink(payload.data() + 400, payload.size() - 400);
  });
  EXPECT_EQ(ReadFile(dir + "/b.bin"), content);
  // `head -c <bytes> FILE | sha256sum` verifies it with coreutils (the documented manual check).
  const std::string cmd = "head -c " + std::to_string(payload.size()) + " " + path + " | sha256sum";
  std::FILE* p = ::popen(cmd.c_str(), "r");
  ASSERT_NE(p, nullptr);
  char buf[128] = {};
  ASSERT_NE(std::fgets(buf, sizeof buf, p), nullptr);
  ::pclose(p);
  EXPECT_EQ(std::string(buf).substr(0, 64), Sha256Hex(payload));
  fs::remove_all(dir);
}

// Every byte position of a small file, each with a one-bit flip and a whole-byte change: all detected.
TEST(IntegrityTest, EverySingleByteCorruptionIsDetected) {
  const std::string payload = ZipLikePayload(600, 2);
  const std::string good = payload + IntegrityFooter(Sha256Hex(payload), payload.size());
  ASSERT_FALSE(IsCorrupted(good));
  int trials = 0, detected = 0;
  for (size_t i = 0; i < good.size(); ++i) {
    for (unsigned char mask : {0x01, 0x80, 0xFF, 0x5A}) {
      std::string bad = good;
      bad[i] = static_cast<char>(bad[i] ^ mask);
      ++trials;
      detected += IsCorrupted(bad);
    }
  }
  EXPECT_EQ(detected, trials) << "of " << good.size() << " positions";
}

// Random multi-byte corruptions (2 to 16 bytes anywhere, deterministic seed): all detected.
TEST(IntegrityTest, RandomMultiByteCorruptionsAreDetected) {
  const std::string payload = ZipLikePayload(5000, 3);
  const std::string good = payload + IntegrityFooter(Sha256Hex(payload), payload.size());
  Rng rng(20240521);
  int detected = 0;
  const int trials = 3000;
  for (int t = 0; t < trials; ++t) {
    std::string bad = good;
    const int k = 2 + static_cast<int>(rng.NextU64() % 15);
    for (int j = 0; j < k; ++j) {
      const size_t pos = rng.NextU64() % bad.size();
      bad[pos] = static_cast<char>(bad[pos] ^ static_cast<char>(1 + rng.NextU64() % 255));
    }
    detected += IsCorrupted(bad);
  }
  EXPECT_EQ(detected, trials);
}

// A file cut short anywhere is refused; so is one with bytes appended.
TEST(IntegrityTest, TruncatedOrExtendedFilesAreDetected) {
  const std::string payload = ZipLikePayload(300, 4);
  const std::string good = payload + IntegrityFooter(Sha256Hex(payload), payload.size());
  WarningCollector w;
  for (size_t n = 0; n < good.size(); ++n) {
    if (n == payload.size()) continue;  // exactly the payload: a complete old-format file (below)
    EXPECT_TRUE(IsCorrupted(good.substr(0, n))) << "cut at " << n;
  }
  EXPECT_TRUE(IsCorrupted(good + "x"));
  EXPECT_TRUE(IsCorrupted(good + good));
  EXPECT_TRUE(w.lines.empty());
}

TEST(IntegrityTest, OldFileWithoutFooterLoadsWithOneWarning) {
  const std::string dir = TempDir("legacy");
  const std::string path = dir + "/old.pt", payload = ZipLikePayload(500, 5);
  WriteFileAtomic(path, payload);
  WarningCollector w;
  const IntegrityResult r = VerifyChecksummedFile(path, "policy file", EndsLikeZipArchive);
  EXPECT_FALSE(r.verified);
  EXPECT_EQ(r.payload_bytes, payload.size());
  ASSERT_EQ(w.lines.size(), 1u);
  EXPECT_EQ(w.lines[0], path + ": policy file has no checksum (written before checksums were recorded); loaded unverified");
  // Ending like the format but with damaged data (the entry's CRC-32 no longer matches): refused.
  std::string damaged = payload;
  damaged[60] = static_cast<char>(damaged[60] ^ 1);
  WriteFileAtomic(path, damaged);
  try {
    VerifyChecksummedFile(path, "policy file", EndsLikeZipArchive);
    ADD_FAILURE() << "loaded a damaged old file";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("no integrity footer, and entry d: its CRC-32 does not match its data"),
              std::string::npos) << e.what();
  }
  EXPECT_EQ(w.lines.size(), 1u);
  // Not ending like the format: refused, not warned about.
  WriteFileAtomic(path, payload.substr(0, 490));
  EXPECT_THROW(VerifyChecksummedFile(path, "policy file", EndsLikeZipArchive), InputError);
  EXPECT_EQ(w.lines.size(), 1u);
  EXPECT_THROW(VerifyChecksummedFile(dir + "/missing.pt", "policy file", EndsLikeZipArchive), InputError);
  fs::remove_all(dir);
}

TEST(JsonChecksumTest, RoundTripDetectsEditsAndWarnsOnOldFiles) {
  const std::string dir = TempDir("json");
  const std::string path = dir + "/done.json";
  const nlohmann::json j{{"episodes", 120}, {"wall_s", 12.345678901234567}, {"revisions", {"abc", "def"}},
                         {"seed", 18446744073709551615ULL}};
  WriteChecksummedJsonFile(path, j);
  EXPECT_EQ(ReadJsonFile(path), j);  // verified, returned without the checksum key
  const std::string text = ReadFile(path);
  EXPECT_NE(text.find("\"checksum\": \"sha256:"), std::string::npos);
  // A changed value is refused with one line naming the file.
  std::string edited = text;
  edited.replace(edited.find("120"), 3, "121");
  WriteFileAtomic(path, edited);
  try {
    ReadJsonFile(path);
    FAIL() << "an edited done.json was accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()).find(path + ": corrupted"), 0u) << e.what();
  }
  // Reformatting (spacing) does not change the content: accepted.
  nlohmann::json reparsed = nlohmann::json::parse(text);
  WriteFileAtomic(path, reparsed.dump(4));
  EXPECT_EQ(ReadJsonFile(path), j);
  // An old file without a checksum: read as is, a warning only when asked.
  WriteFileAtomic(path, j.dump());
  WarningCollector w;
  EXPECT_EQ(ReadJsonFile(path), j);
  EXPECT_TRUE(w.lines.empty());
  EXPECT_EQ(ReadJsonFile(path, true), j);
  ASSERT_EQ(w.lines.size(), 1u);
  EXPECT_NE(w.lines[0].find("has no checksum"), std::string::npos);
  fs::remove_all(dir);
}

// A write that fails for lack of space (the file-size limit stands in for a full disk) is one clear error and
// leaves the previous file as it was, with no temporary file behind.
TEST(AtomicFileTest, FailedWriteLeavesThePreviousFileIntact) {
  const std::string dir = TempDir("full");
  const std::string path = dir + "/checkpoint.pt", before = ZipLikePayload(2000, 6);
  WriteChecksummedFileAtomic(path, before);
  const std::string good = ReadFile(path);
  struct rlimit old_limit;
  ASSERT_EQ(::getrlimit(RLIMIT_FSIZE, &old_limit), 0);
  const auto old_handler = ::signal(SIGXFSZ, SIG_IGN);  // EFBIG instead of the signal
  struct rlimit small = old_limit;
  small.rlim_cur = 4096;
  ASSERT_EQ(::setrlimit(RLIMIT_FSIZE, &small), 0);
  std::string message1, message2, message3;
  try {
    WriteChecksummedFileAtomic(path, ZipLikePayload(100000, 7));
  } catch (const InputError& e) {
    message1 = e.what();
  }
  try {
    WriteChecksummedFileAtomicWith(path, [&](const ByteSink& sink) {
      const std::string chunk(1000, 'x');
      for (int i = 0; i < 100; ++i) sink(chunk.data(), chunk.size());
    });
  } catch (const InputError& e) {
    message2 = e.what();
  }
  try {
    WriteFileAtomic(path, std::string(100000, 'y'));
  } catch (const InputError& e) {
    message3 = e.what();
  }
  ::setrlimit(RLIMIT_FSIZE, &old_limit);
  ::signal(SIGXFSZ, old_handler);
  for (const std::string& m : {message1, message2, message3}) {
    EXPECT_EQ(m.find(path + ": write failed ("), 0u) << m;
    EXPECT_NE(m.find("the previous file is unchanged"), std::string::npos) << m;
    EXPECT_EQ(m.find('\n'), std::string::npos) << m;
  }
  EXPECT_EQ(ReadFile(path), good);
  int files = 0;
  for (const auto& e : fs::directory_iterator(dir)) files += e.is_regular_file();
  EXPECT_EQ(files, 1) << "a temporary file was left behind";
  fs::remove_all(dir);
}

// Temporary files of writers that were killed mid-write are removed by the next write of the same path; a
// temporary file of a live process is left alone.
TEST(AtomicFileTest, StaleTemporaryFilesOfDeadProcessesAreRemoved) {
  const std::string dir = TempDir("stale");
  const std::string path = dir + "/checkpoint.pt";
  // A pid above the kernel's maximum (4194304) belongs to no process.
  const std::string dead = path + ".tmp.99999999", live = path + ".tmp." + std::to_string(::getppid()),
                    other = dir + "/other.pt.tmp.99999999";
  for (const std::string& p : {dead, live, other}) std::ofstream(p) << "partial";
  WriteFileAtomic(path, "new");
  EXPECT_FALSE(fs::exists(dead));
  EXPECT_TRUE(fs::exists(live));
  EXPECT_TRUE(fs::exists(other));  // another file's temporaries are not this write's business
  EXPECT_EQ(ReadFile(path), "new");
  fs::remove_all(dir);
}

}  // namespace
}  // namespace uavpursuit
