// Issue 21's finding, reproduced and fixed: bit flips in a policy file or a checkpoint used to load silently.
// Now every corruption is refused with one line naming the file (every byte position of a small policy file and
// of a checkpoint's every 7th byte, random multi-byte flips through the real loaders), an old file without
// checksum loads with a warning, and a shipped policy is checked against its manifest's SHA-256.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <nlohmann/json.hpp>

#include "uavpursuit/common/atomic_file.h"
#include "uavpursuit/common/error.h"
#include "uavpursuit/common/integrity.h"
#include "uavpursuit/common/json_file.h"
#include "uavpursuit/env/scenario.h"
#include "uavpursuit/env/vec_env.h"
#include "uavpursuit/rl/checkpoint.h"
#include "uavpursuit/rl/learner.h"
#include "uavpursuit/rl/policy_file.h"
#include "uavpursuit/rl/train_config.h"
#include "../test_util.h"

namespace uavpursuit::rl {
namespace {

namespace fs = std::filesystem;

std::string TempDir(const std::string& name) { return test::FreshTempDir("rl_integrity_" + name); }

struct WarningCollector {
  std::vector<std::string> lines;
  WarningCollector() {
    SetIntegrityWarningHandler([this](const std::string& m) { lines.push_back(m); });
  }
  ~WarningCollector() { SetIntegrityWarningHandler(nullptr); }
};

// The error of `fn`, "" if it did not throw InputError.
std::string InputErrorOf(const std::function<void()>& fn) {
  try {
    fn();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

// Flips 1 to `max_bytes` random bytes (random non-zero masks) of `s`.
std::string Corrupt(const std::string& s, Rng& rng, int max_bytes) {
  std::string bad = s;
  const int k = 1 + static_cast<int>(rng.NextU64() % static_cast<uint64_t>(max_bytes));
  for (int j = 0; j < k; ++j) {
    const size_t pos = rng.NextU64() % bad.size();
    bad[pos] = static_cast<char>(bad[pos] ^ static_cast<char>(1 + rng.NextU64() % 255));
  }
  return bad;
}

struct Small {
  env::Scenario sc = env::LoadScenario(std::string(UAVP_SOURCE_DIR) + "/scenarios/3v1_fan.yaml");
  TrainConfig cfg;
  int D = env::ObservationDim(sc.num_pursuers, sc.num_evaders);
  Small() {
    cfg = DefaultTrainConfig("brnn");
    cfg.net = {16, 8};
    cfg.replay_capacity = 64;
    cfg.batch_size = 16;
    cfg.num_envs = 2;
  }
  std::unique_ptr<Learner> NewLearner() const {
    Rng init(3);
    return MakeLearner(cfg, sc.num_pursuers, sc.num_evaders, init, {11, 12});
  }
  std::string SavePolicy(const std::string& path) const {
    auto learner = NewLearner();
    SavePolicyFile(path, {cfg.algo, sc.name, sc.num_pursuers, sc.num_evaders, D, cfg.net}, learner->actor());
    return path;
  }
  CheckpointMeta Meta() const {
    return {cfg.algo, sc.name, sc.num_pursuers, sc.num_evaders, D, 7, TrainConfigToYaml(cfg)};
  }
};

TEST(PolicyIntegrityTest, EveryByteOfAPolicyFileIsCovered) {
  Small s;
  const std::string dir = TempDir("policy_every");
  const std::string path = s.SavePolicy(dir + "/policy.pt");
  const std::string good = ReadFile(path);
  ASSERT_TRUE(VerifyChecksummedBytes(good, path, "policy file", EndsLikeZipArchive).verified);
  // The check LoadPolicyFile makes on the bytes it read, at every position, two masks each.
  int trials = 0, detected = 0;
  for (size_t i = 0; i < good.size(); ++i) {
    for (unsigned char mask : {0x01, 0xFF}) {
      std::string bad = good;
      bad[i] = static_cast<char>(bad[i] ^ mask);
      ++trials;
      detected += !InputErrorOf([&] { VerifyChecksummedBytes(bad, path, "policy file", EndsLikeZipArchive); }).empty();
    }
  }
  EXPECT_EQ(detected, trials) << good.size() << "-byte policy file";
  fs::remove_all(dir);
}

// The experiment (four random bit flips in a policy file, 12 trials; it loaded 11 of them) and many
// more random multi-byte corruptions, through LoadPolicyFile from disk: all refused, one line naming the file.
TEST(PolicyIntegrityTest, RandomCorruptionsAreAllRefusedByTheLoader) {
  Small s;
  const std::string dir = TempDir("policy_random");
  const std::string good = ReadFile(s.SavePolicy(dir + "/good.pt"));
  const std::string path = dir + "/policy.pt";
  Rng rng(21);
  int refused = 0;
  const int trials = 400;
  for (int t = 0; t < trials; ++t) {
    std::string bad = good;
    if (t < 12) {
      for (int f = 0; f < 4; ++f) {  // four single-bit flips
        const size_t pos = rng.NextU64() % bad.size();
        bad[pos] = static_cast<char>(bad[pos] ^ (1 << (rng.NextU64() % 8)));
      }
    } else {
      bad = Corrupt(good, rng, 16);
    }
    WriteFileAtomic(path, bad);
    const std::string e = InputErrorOf([&] { LoadPolicyFile(path, s.sc); });
    const bool ok = e.rfind(path + ": corrupted policy file (", 0) == 0 && e.find('\n') == std::string::npos;
    EXPECT_TRUE(ok) << "trial " << t << ": " << (e.empty() ? "loaded" : e);
    refused += ok;
  }
  EXPECT_EQ(refused, trials);
  fs::remove_all(dir);
}

TEST(PolicyIntegrityTest, OldPolicyWithoutChecksumLoadsWithOneWarning) {
  Small s;
  const std::string dir = TempDir("policy_old");
  const std::string content = ReadFile(s.SavePolicy(dir + "/new.pt"));
  const std::string old_path = dir + "/old.pt";
  WriteFileAtomic(old_path, content.substr(0, content.size() - kIntegrityFooterSize));  // as written before
  WarningCollector w;
  EXPECT_NO_THROW(LoadPolicyFile(old_path, s.sc));
  ASSERT_EQ(w.lines.size(), 1u);
  EXPECT_EQ(w.lines[0].find(old_path + ": policy file has no checksum"), 0u) << w.lines[0];
  EXPECT_NO_THROW(LoadPolicyFile(dir + "/new.pt", s.sc));
  EXPECT_EQ(w.lines.size(), 1u);
  // Without the footer the zip's own CRC-32s are what is left: an old file with damaged data is refused, not
  // loaded unverified (torch's reader does not check them). Every byte of the archive's first entries' data
  // flipped in turn would take long; a run of bytes in the middle (tensor data) does it.
  EXPECT_EQ(ZipEntriesCrcMismatch(content.substr(0, content.size() - kIntegrityFooterSize)), "");
  std::string damaged = content.substr(0, content.size() - kIntegrityFooterSize);
  for (size_t i = damaged.size() / 2; i < damaged.size() / 2 + 64; ++i) damaged[i] = static_cast<char>(damaged[i] ^ 0x5a);
  WriteFileAtomic(old_path, damaged);
  const std::string e = InputErrorOf([&] { LoadPolicyFile(old_path, s.sc); });
  EXPECT_EQ(e.find(old_path + ": corrupted policy file (no integrity footer, and "), 0u) << e;
  EXPECT_EQ(w.lines.size(), 1u) << "no second warning for the refused file";
  fs::remove_all(dir);
}

TEST(PolicyIntegrityTest, ManifestShaIsChecked) {
  Small s;
  const std::string dir = TempDir("manifest");
  const std::string path = s.SavePolicy(dir + "/policy.pt");
  nlohmann::json m{{"scenario", s.sc.name}, {"files", {{"policy.pt", {{"sha256", Sha256OfFile(path)}}}}}};
  WriteFileAtomic(dir + "/manifest.json", m.dump(2));
  EXPECT_NO_THROW(LoadPolicyFile(path, s.sc));
  // Another valid policy file (its own checksum is right) in place of the shipped one: refused.
  s.cfg.net = {16, 4};
  s.SavePolicy(path);
  const std::string e = InputErrorOf([&] { LoadPolicyFile(path, s.sc); });
  EXPECT_EQ(e.find(path + ": corrupted policy file (its SHA-256 differs from the one"), 0u) << e;
  m["files"]["policy.pt"]["sha256"] = 42;
  WriteFileAtomic(dir + "/manifest.json", m.dump(2));
  EXPECT_NE(InputErrorOf([&] { LoadPolicyFile(path, s.sc); }).find("manifest.json: files.policy.pt.sha256"),
            std::string::npos);
  fs::remove_all(dir);
}

// The shipped models verify against their manifests and carry checksum footers.
TEST(PolicyIntegrityTest, ShippedModelsVerify) {
  WarningCollector w;
  for (const char* sc : {"3v1_fan", "3v1_triangle", "5v2"}) {
    for (const char* algo : {"brnn", "maddpg"}) {
      const std::string dir = std::string(UAVP_SOURCE_DIR) + "/models/" + sc + "/" + algo;
      const nlohmann::json m = ReadJsonFile(dir + "/manifest.json");
      ASSERT_TRUE(m.contains("files")) << dir;
      EXPECT_EQ(m["files"]["policy.pt"]["sha256"].get<std::string>(), Sha256OfFile(dir + "/policy.pt")) << dir;
      EXPECT_TRUE(VerifyChecksummedFile(dir + "/policy.pt", "policy file", EndsLikeZipArchive).verified) << dir;
      EXPECT_NO_THROW(ReadPolicyHeader(dir + "/policy.pt"));
    }
  }
  EXPECT_TRUE(w.lines.empty());
}

// Checkpoints: the replay buffer, the Rngs, the env states, everything in the file is covered.
TEST(CheckpointIntegrityTest, CorruptionsAnywhereAreRefused) {
  Small s;
  const std::string dir = TempDir("ckpt");
  const std::string path = dir + "/checkpoint.pt";
  env::VecEnv venv(&s.sc, &s.cfg.reward, s.cfg.num_envs, 5);
  venv.ResetAll();
  auto learner = s.NewLearner();
  LoopState st;
  st.episodes_done = 1;
  SaveCheckpoint(path, s.Meta(), 1.0, *learner, venv, st, false);
  const std::string good = ReadFile(path);
  {
    auto l2 = s.NewLearner();
    EXPECT_NO_THROW(LoadCheckpoint(path, s.Meta(), false, *l2));
  }
  // Every 7th byte position (and the whole footer), in memory, with the loader's own check.
  int trials = 0, detected = 0;
  for (size_t i = 0; i < good.size(); i += (i + kIntegrityFooterSize >= good.size() ? 1 : 7)) {
    std::string bad = good;
    bad[i] = static_cast<char>(bad[i] ^ 0x10);
    ++trials;
    detected += !InputErrorOf([&] { VerifyChecksummedBytes(bad, path, "checkpoint", EndsLikeZipArchive); }).empty();
  }
  EXPECT_EQ(detected, trials) << good.size() << "-byte checkpoint";
  // Random multi-byte corruptions through LoadCheckpoint from disk.
  Rng rng(2121);
  int refused = 0;
  const int n = 100;
  for (int t = 0; t < n; ++t) {
    WriteFileAtomic(path, Corrupt(good, rng, 8));
    auto l2 = s.NewLearner();
    const std::string e = InputErrorOf([&] { LoadCheckpoint(path, s.Meta(), false, *l2); });
    const bool ok = e.rfind(path + ": corrupted checkpoint (", 0) == 0 && e.find('\n') == std::string::npos;
    EXPECT_TRUE(ok) << "trial " << t << ": " << (e.empty() ? "loaded" : e);
    refused += ok;
  }
  EXPECT_EQ(refused, n);
  // A checkpoint of before checksums (the archive alone) still resumes, with a warning.
  WriteFileAtomic(path, good.substr(0, good.size() - kIntegrityFooterSize));
  WarningCollector w;
  auto l3 = s.NewLearner();
  EXPECT_NO_THROW(LoadCheckpoint(path, s.Meta(), false, *l3));
  ASSERT_EQ(w.lines.size(), 1u);
  EXPECT_NE(w.lines[0].find("checkpoint has no checksum"), std::string::npos);
  // ... but not one whose data was damaged: its zip entries' CRC-32s are checked (the file is read whole).
  std::string damaged = good.substr(0, good.size() - kIntegrityFooterSize);
  for (size_t i = damaged.size() / 2; i < damaged.size() / 2 + 64; ++i) damaged[i] = static_cast<char>(damaged[i] ^ 0x5a);
  WriteFileAtomic(path, damaged);
  auto l4 = s.NewLearner();
  const std::string e = InputErrorOf([&] { LoadCheckpoint(path, s.Meta(), false, *l4); });
  EXPECT_EQ(e.rfind(path + ": corrupted checkpoint (no integrity footer, and ", 0), 0u) << e;
  fs::remove_all(dir);
}

}  // namespace
}  // namespace uavpursuit::rl
