// Recorded episode CSVs (eval/<sc>/<method>/seed<s>.episodes.csv; eval/episodes_csv.h ReadEpisodesCsv), read
// back by the experiment report and by `compare` (eval/paired.h: here the file against a copy with every
// other episode's outcome flipped, so both kinds of discordant episode occur).
#include "fuzz/fuzz_util.h"
#include "uavpursuit/eval/episodes_csv.h"
#include "uavpursuit/eval/paired.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path =
      uavpursuit::fuzz::PutFile("seed1.episodes.csv", std::string(reinterpret_cast<const char*>(data), size));
  uavpursuit::fuzz::ExpectInputErrorOrSuccess([&] {
    const auto a = uavpursuit::eval::ReadEpisodesCsv(path);
    auto b = a;
    for (size_t i = 0; i < b.size(); i += 2) {
      b[i].stats.outcome = b[i].stats.success() ? uavpursuit::env::Outcome::kTimeout : uavpursuit::env::Outcome::kSuccess;
    }
    uavpursuit::eval::ComparePaired(a, b, path, path);
  });
  return 0;
}
