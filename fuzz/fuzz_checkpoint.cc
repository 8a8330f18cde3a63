// Training checkpoints (DIR/checkpoint.pt; rl/checkpoint.h LoadCheckpoint): `train --resume`. The expected run
// is the one fuzz/make_corpus.sh trained the seed checkpoint with (3v1_fan, brnn, seed 1, fuzz/train_tiny.yaml),
// so a mutated file gets past the run check and into the learner's and the envs' state.
#include <c10/util/Logging.h>

#include "fuzz/fuzz_util.h"
#include "uavpursuit/env/scenario.h"
#include "uavpursuit/env/vec_env.h"
#include "uavpursuit/rl/checkpoint.h"
#include "uavpursuit/rl/learner.h"
#include "uavpursuit/rl/train_config.h"

using namespace uavpursuit;

// LibTorch formats a symbolized backtrace into every c10::Error it throws (dladdr per frame: 12 % of
// fuzz_checkpoint's time); a target only asks whether the error becomes a one-line InputError.
extern "C" int LLVMFuzzerInitialize(int*, char***) {
  c10::SetStackTraceFetcher([] { return std::string(); });
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const env::Scenario sc = env::LoadScenario(std::string(UAVP_SOURCE_DIR) + "/scenarios/3v1_fan.yaml");
  static const rl::TrainConfig cfg =
      rl::LoadTrainConfig(std::string(UAVP_SOURCE_DIR) + "/fuzz/train_tiny.yaml", "brnn");
  const int D = env::ObservationDim(sc.num_pursuers, sc.num_evaders);
  const rl::CheckpointMeta expect{cfg.algo, sc.name, sc.num_pursuers, sc.num_evaders, D, 1, rl::TrainConfigToYaml(cfg)};
  const std::string path = fuzz::PutFile("checkpoint.pt", fuzz::AsBinaryFile(data, size));
  fuzz::ExpectInputErrorOrSuccess([&] {
    Rng init(1);
    auto learner = rl::MakeLearner(cfg, sc.num_pursuers, sc.num_evaders, init, {2, 3});
    const rl::LoadedCheckpoint ck = rl::LoadCheckpoint(path, expect, cfg.validation.every_episodes > 0, *learner);
    env::VecEnv venv(&sc, &cfg.reward, cfg.num_envs, 1);
    venv.ResetAll();
    rl::RestoreEnvs(ck.envs, venv, path);
  });
  return 0;
}
