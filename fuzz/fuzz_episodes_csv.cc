// Recorded episode CSVs (eval/<sc>/<method>/seed<s>.episodes.csv; eval/episodes_csv.h ReadEpisodesCsv), read
// back by the experiment report.
#include "fuzz/fuzz_util.h"
#include "uavpursuit/eval/episodes_csv.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path =
      uavpursuit::fuzz::PutFile("seed1.episodes.csv", std::string(reinterpret_cast<const char*>(data), size));
  uavpursuit::fuzz::ExpectInputErrorOrSuccess([&] { uavpursuit::eval::ReadEpisodesCsv(path); });
  return 0;
}
