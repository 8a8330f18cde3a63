// Regression tests for what the LibTorch fuzz targets found (fuzz/fuzz_policy_file.cc, fuzz/fuzz_checkpoint.cc,
// fuzz/fuzz_train_config.cc, fuzz/fuzz_experiment_config.cc; docs/integrity.md "Fuzzing"): every input saved in
// fuzz/regressions/<target>/ goes through that target's loader as the target feeds it and must end in success or
// a one-line InputError (a crash ends the test binary). The core targets' inputs: tests/common/fuzz_regression_test.cc.
#include <gtest/gtest.h>

#include <filesystem>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "uavpursuit/common/atomic_file.h"
#include "uavpursuit/common/error.h"
#include "uavpursuit/common/integrity.h"
#include "uavpursuit/env/pursuit_env.h"
#include "uavpursuit/env/scenario.h"
#include "uavpursuit/env/vec_env.h"
#include "uavpursuit/rl/checkpoint.h"
#include "uavpursuit/rl/learner.h"
#include "uavpursuit/rl/policy_file.h"
#include "uavpursuit/rl/train_config.h"
#include "uavpursuit/study/experiment.h"
#include "../test_util.h"

namespace uavpursuit::rl {
namespace {

namespace fs = std::filesystem;

// Runs `load` on every input of fuzz/regressions/<target>/ (its bytes, as the fuzzer had them); returns how many
// there were. A thrown InputError must be one line.
int Replay(const std::string& target, const std::function<void(const std::string& input)>& load) {
  const fs::path dir = fs::path(UAVP_SOURCE_DIR) / "fuzz" / "regressions" / target;
  int n = 0;
  if (!fs::exists(dir)) return 0;
  SetIntegrityWarningHandler([](const std::string&) {});  // old-file warnings are expected
  for (const auto& e : fs::directory_iterator(dir)) {
    ++n;
    try {
      load(ReadFile(e.path().string()));
    } catch (const InputError& err) {
      const std::string m = err.what();
      EXPECT_EQ(m.find('\n'), std::string::npos) << e.path() << ": " << m;
      EXPECT_FALSE(m.empty()) << e.path();
    }
  }
  SetIntegrityWarningHandler(nullptr);
  return n;
}

// The binary targets' first byte (fuzz/fuzz_util.h AsBinaryFile): odd = the rest with a valid checksum footer.
std::string WriteAsBinaryFile(const std::string& input, const std::string& path) {
  std::string rest = input.empty() ? std::string() : input.substr(1);
  if (!input.empty() && (input[0] & 1)) rest += IntegrityFooter(Sha256Hex(rest), rest.size());
  WriteFileAtomic(path, rest);
  return path;
}

TEST(FuzzRegressionLearnTest, PolicyFileInputs) {
  // torchscript_bad_class_line.pt: a policy file whose actor archive's TorchScript type record has
  // `g_buffers__ = []` for `__buffers__ = []` made LibTorch 1.13's type parser crash (SIGSEGV) under a valid
  // checksum; now refused by CheckArchiveTypes (rl/checkpoint.h).
  // torchscript_dunder_attribute.pt: the outer archive's type record declared `__buffers__ : str` after
  // `__buffers__ = []`: LibTorch 1.13's type parser crashed (SIGSEGV, exit 139); CheckArchiveTypes refuses
  // reserved (dunder) attribute names and any name declared twice.
  // pickle_length_1_6_GB.pt: under a valid checksum, a pickle opcode of the archive declared a 1.6 GB string
  // that LibTorch 1.13's Unpickler reserved before reading (out of memory under the fuzzer's limit); now
  // refused by CheckArchiveTypes' pickle length check before torch reads it.
  const env::Scenario sc = env::LoadScenario(std::string(UAVP_SOURCE_DIR) + "/scenarios/3v1_fan.yaml");
  const std::string path = test::FreshTempDir("fuzz_regression_policy") + "/policy.pt";
  const int n = Replay("fuzz_policy_file", [&](const std::string& input) {
    auto pol = LoadPolicyFile(WriteAsBinaryFile(input, path), sc);
    const int D = env::ObservationDim(sc.num_pursuers, sc.num_evaders);
    std::vector<float> obs(static_cast<size_t>(sc.num_pursuers) * D, 0.25f), act(sc.num_pursuers * 3);
    pol->Act(nullptr, 1, obs.data(), act.data());
  });
  EXPECT_GE(n, 1);
}

TEST(FuzzRegressionLearnTest, PolicyFileWithAHugePickleLengthIsRefusedBeforeTorchReadsIt) {
  const env::Scenario sc = env::LoadScenario(std::string(UAVP_SOURCE_DIR) + "/scenarios/3v1_fan.yaml");
  const std::string input =
      ReadFile(std::string(UAVP_SOURCE_DIR) + "/fuzz/regressions/fuzz_policy_file/pickle_length_1_6_GB.pt");
  const std::string path = WriteAsBinaryFile(input, test::FreshTempDir("fuzz_regression_pickle") + "/policy.pt");
  try {
    LoadPolicyFile(path, sc);
    ADD_FAILURE() << "loaded";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("pickle record"), std::string::npos) << e.what();
  }
}

// The other policy-file findings, each refused by the check that was added for it (not by a later one).
TEST(FuzzRegressionLearnTest, PolicyFileFindingsAreRefusedByTheirChecks) {
  const env::Scenario sc = env::LoadScenario(std::string(UAVP_SOURCE_DIR) + "/scenarios/3v1_fan.yaml");
  const std::string dir = test::FreshTempDir("fuzz_regression_findings");
  // header_gru_hidden_not_the_weights.pt (finding 7): a header's gru_hidden 3 over gru_hidden 4 weights loaded
  // (Module::load takes any shape) and Act threw std::runtime_error from the BiGRU's view.
  // bias_offset_beyond_its_storage.pt (finding 9): a bias record at offset 54 of its 12-float storage loaded
  // and was read out of bounds in Act.
  // newobj_over_a_mark.pt (finding 10): `(` for `)` before the outer archive's NEWOBJ: LibTorch's Unpickler
  // popped a MARK as an object and freed memory it had not allocated (ASan bad-free).
  // storage_larger_than_its_record.pt (finding 13, by review): the first weight's storage declared 216 floats
  // over its 144-float record and the weight sat at offset 72: LibTorch read beyond the record (unseen by
  // ASan: LibTorch's kernels are not instrumented).
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"header_gru_hidden_not_the_weights.pt", "the network needs ["},
      {"bias_offset_beyond_its_storage.pt", "lies beyond its storage"},
      {"newobj_over_a_mark.pt", "popping more than the stack holds above its last MARK"},
      {"storage_larger_than_its_record.pt", "over a record of 576 bytes"},
  };
  for (const auto& [file, want] : cases) {
    const std::string input = ReadFile(std::string(UAVP_SOURCE_DIR) + "/fuzz/regressions/fuzz_policy_file/" + file);
    const std::string path = WriteAsBinaryFile(input, dir + "/policy.pt");
    try {
      LoadPolicyFile(path, sc);
      ADD_FAILURE() << file << ": loaded";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(want), std::string::npos) << file << ": " << e.what();
    }
  }
}

TEST(FuzzRegressionLearnTest, ExperimentConfigInputs) {
  // file_name_too_long.yaml: a scenario path of a component longer than the file system allows made
  // std::filesystem::exists throw (filesystem_error, "File name too long") out of LoadExperimentConfig; every
  // existence test of a user's path is PathExists now (common/atomic_file.h), which says false.
  // extends_path_with_control_bytes.yaml: an `extends:` path holding the bytes 0x03 0x00, which yaml-cpp
  // turned into "\x03\n", was quoted raw into the "no such file" message: a two-line InputError. Every
  // InputError now escapes control characters itself (common/error.h OneLine).
  EXPECT_GE(Replay("fuzz_experiment_config", [&](const std::string& input) {
              const std::string path = test::FreshTempDir("fuzz_regression_experiment") + "/experiment.yaml";
              WriteFileAtomic(path, input);
              (void)study::LoadExperimentConfig(path).Resolved();
            }),
            1);
}

// Loads fuzz/regressions/fuzz_checkpoint/<file> as fuzz_checkpoint does; expects an InputError containing `want`.
void ExpectCheckpointRefused(const std::string& file, const std::string& want) {
  const env::Scenario sc = env::LoadScenario(std::string(UAVP_SOURCE_DIR) + "/scenarios/3v1_fan.yaml");
  const TrainConfig cfg = LoadTrainConfig(std::string(UAVP_SOURCE_DIR) + "/fuzz/train_tiny.yaml", "brnn");
  const int D = env::ObservationDim(sc.num_pursuers, sc.num_evaders);
  const CheckpointMeta expect{cfg.algo, sc.name, sc.num_pursuers, sc.num_evaders, D, 1, TrainConfigToYaml(cfg)};
  const std::string input = ReadFile(std::string(UAVP_SOURCE_DIR) + "/fuzz/regressions/fuzz_checkpoint/" + file);
  const std::string path = WriteAsBinaryFile(input, test::FreshTempDir("fuzz_regression_ck") + "/checkpoint.pt");
  Rng init(1);
  auto learner = MakeLearner(cfg, sc.num_pursuers, sc.num_evaders, init, {2, 3});
  try {
    LoadCheckpoint(path, expect, false, *learner);
    ADD_FAILURE() << file << ": loaded";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(want), std::string::npos) << file << ": " << e.what();
  }
}

TEST(FuzzRegressionLearnTest, CheckpointWithAHugeMemoIndexIsRefusedBeforeTorchReadsIt) {
  // memo_index_26_GB.pt: under a valid checksum, a LONG_BINPUT of the checkpoint's data.pkl named memo entry
  // ~1.6e9, for which LibTorch 1.13's Unpickler grew its memo table (26 GB, out of memory under the fuzzer).
  ExpectCheckpointRefused("memo_index_26_GB.pt", "memo index");
}

TEST(FuzzRegressionLearnTest, CheckpointWithARecordLargerThanItsArchiveIsRefusedBeforeTorchReadsIt) {
  // record_size_3_GB.pt: one changed byte of the zip directory declared a 3 GB data.pkl in a 124 kB checkpoint;
  // LibTorch 1.13's reader allocated the declared size before reading (out of memory under the fuzzer).
  ExpectCheckpointRefused("record_size_3_GB.pt", "bytes in an archive of");
}

TEST(FuzzRegressionLearnTest, CheckpointStorageIdsAreCheckedBeforeTorchReadsThem) {
  // storage_type_a_module_index.pt (finding 12): a BINGET of the memo entry of a module class's GLOBAL (pushed
  // by LibTorch as its index in the globals table) in place of torch.FloatStorage; LibTorch 1.13's Unpickler
  // took the index as a dtype, of element size 0, and divided by it (SIGFPE in at::native::set_).
  ExpectCheckpointRefused("storage_type_a_module_index.pt", "a storage id that is not ('storage', a storage type");
  // storage_larger_than_its_record.pt (finding 13, by review): storage data/0 declared 216 floats over its
  // 144-float record, the weight at offset 72 of it: read beyond the record.
  ExpectCheckpointRefused("storage_larger_than_its_record.pt",
                          "storage data/0 of 216 elements of 4 bytes over a record of 576");
}

TEST(FuzzRegressionLearnTest, CheckpointInputs) {
  const env::Scenario sc = env::LoadScenario(std::string(UAVP_SOURCE_DIR) + "/scenarios/3v1_fan.yaml");
  const TrainConfig cfg = LoadTrainConfig(std::string(UAVP_SOURCE_DIR) + "/fuzz/train_tiny.yaml", "brnn");
  const int D = env::ObservationDim(sc.num_pursuers, sc.num_evaders);
  const CheckpointMeta expect{cfg.algo, sc.name, sc.num_pursuers, sc.num_evaders, D, 1, TrainConfigToYaml(cfg)};
  const std::string path = test::FreshTempDir("fuzz_regression_checkpoint") + "/checkpoint.pt";
  // memo_index_26_GB.pt, record_size_3_GB.pt, storage_type_a_module_index.pt, storage_larger_than_its_record.pt:
  // above.
  const int n = Replay("fuzz_checkpoint", [&](const std::string& input) {
    Rng init(1);
    auto learner = MakeLearner(cfg, sc.num_pursuers, sc.num_evaders, init, {2, 3});
    const LoadedCheckpoint ck =
        LoadCheckpoint(WriteAsBinaryFile(input, path), expect, cfg.validation.every_episodes > 0, *learner);
    env::VecEnv venv(&sc, &cfg.reward, cfg.num_envs, 1);
    venv.ResetAll();
    RestoreEnvs(ck.envs, venv, path);
  });
  EXPECT_GE(n, 1);
}

}  // namespace
}  // namespace uavpursuit::rl
