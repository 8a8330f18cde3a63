// Decentralized vs single-pass BRNN-RL actor inference (one compute thread): pursuer decisions per second,
// latency per forward and the slowdown against the single pass, 3v1 and 5v2, batch 1/64/256. Decentralized
// rows (rl/bench.h BrnnInferenceMode): every held message the sender's current one (a lossless channel), every
// teammate's one decision late (a fixed latency: one picture shared by the receivers), 20 % i.i.d. link loss
// (the receivers' pictures differ), one to three decisions late per link (a jittered latency), or every copy
// older and different per receiver (the worst case).
// Each decentralized row also acts through an nn::SentMessageCache, as policy files do (the last two columns:
// a late copy takes the projections computed when its sender sent it). The decisions cycle through 16, each
// late copy what its sender sent that many decisions before.
// On a shared machine each row is the best of three interleaved measurements (seconds/3 each).
// Usage: comm_bench [seconds per row, default 1] [scenario (3v1_fan, 5v2; default both)] [batch (default 1, 64, 256;
//                   16 is what training acts at: configs' num_envs)]
//                   [mode: current, late, loss, jitter, stale (default all; the single pass is always measured)].
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "uavpursuit/common/allocator.h"
#include "uavpursuit/common/data_path.h"
#include "uavpursuit/env/scenario.h"
#include "uavpursuit/nn/threads.h"
#include "uavpursuit/rl/bench.h"

int main(int argc, char** argv) {
  using namespace uavpursuit;
  using Mode = rl::BrnnInferenceMode;
  TuneAllocator();  // as the CLI runs: the worst case is 3.4x slower with glibc's defaults
  const double seconds = argc > 1 ? std::atof(argv[1]) : 1.0;
  nn::SetComputeThreadsHere(1);
  std::printf("%-48s %14s %12s %9s %14s %9s\n", "brnn actor inference (1 thread)", "decisions/s", "latency us",
              "slowdown", "cached dec/s", "slowdown");
  constexpr int kModes = 6;
  const Mode modes[kModes] = {Mode::kSinglePass, Mode::kDecentralizedCurrent, Mode::kDecentralizedLate,
                              Mode::kDecentralizedLossy, Mode::kDecentralizedJitter, Mode::kDecentralizedStale};
  const std::string only = argc > 2 ? argv[2] : "";
  const int only_batch = argc > 3 ? std::atoi(argv[3]) : 0;
  const std::string only_mode = argc > 4 ? argv[4] : "";
  const auto measured = [&](int m) {  // the single pass (the reference) and the mode asked for
    return m == 0 || only_mode.empty() || std::string(rl::BrnnInferenceModeName(modes[m])).find(only_mode) == 0 ||
           (only_mode == "loss" && modes[m] == Mode::kDecentralizedLossy);
  };
  for (const char* name : {"3v1_fan", "5v2"}) {
    if (!only.empty() && only != name) continue;
    const env::Scenario sc = env::LoadScenario(FindDataPath(std::string("scenarios/") + name + ".yaml"));
    const std::vector<int> batches = only_batch > 0 ? std::vector<int>{only_batch} : std::vector<int>{1, 64, 256};
    for (const int batch : batches) {
      rl::InferenceBench best[kModes], best_cached[kModes];
      for (int rep = 0; rep < 3; ++rep) {
        for (int m = 0; m < kModes; ++m) {
          if (!measured(m)) continue;
          const rl::InferenceBench r = rl::MeasureBrnnInference(sc, batch, modes[m], seconds / 3);
          if (r.pursuer_decisions_per_s > best[m].pursuer_decisions_per_s) best[m] = r;
          if (m == 0) continue;
          const rl::InferenceBench c = rl::MeasureBrnnInference(sc, batch, modes[m], seconds / 3, /*cached=*/true);
          if (c.pursuer_decisions_per_s > best_cached[m].pursuer_decisions_per_s) best_cached[m] = c;
        }
      }
      for (int m = 0; m < kModes; ++m) {
        if (!measured(m)) continue;
        char row[128];
        if (m == 0) {
          std::snprintf(row, sizeof row, "single pass, %s, batch %d", name, batch);
        } else {
          std::snprintf(row, sizeof row, "decentralized (%s), %s, batch %d", rl::BrnnInferenceModeName(modes[m]),
                        name, batch);
        }
        std::printf("%-48s %14.3e %12.1f", row, best[m].pursuer_decisions_per_s, best[m].latency_us);
        if (m > 0) {
          const double ref = best[0].pursuer_decisions_per_s;
          std::printf(" %9.2f %14.3e %9.2f", ref / best[m].pursuer_decisions_per_s,
                      best_cached[m].pursuer_decisions_per_s, ref / best_cached[m].pursuer_decisions_per_s);
        }
        std::printf("\n");
      }
    }
  }
  return 0;
}
