// Experiment directories (study/layout.h, study/study_report.h WriteStudyReport): `experiment --report-only`
// style reads of DIR. The input is split at lines "----" into study.json, an episodes CSV placed at every
// evaluation the index names (at most 16), and a done.json placed in every learned run's directory.
#include <filesystem>

#include "fuzz/fuzz_util.h"
#include "uavpursuit/study/layout.h"
#include "uavpursuit/study/study_report.h"

using namespace uavpursuit;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string in(reinterpret_cast<const char*>(data), size);
  std::string part[3];
  for (size_t i = 0, pos = 0; i < 3; ++i) {
    const size_t cut = i < 2 ? in.find("\n----\n", pos) : std::string::npos;
    part[i] = in.substr(std::min(pos, in.size()), cut == std::string::npos ? std::string::npos : cut - pos);
    if (cut == std::string::npos) break;
    pos = cut + 6;
  }
  const std::string dir = fuzz::WorkDir() + "/study";
  std::filesystem::remove_all(dir);
  MakeDirs(dir);
  fuzz::PutFile("study/study.json", part[0]);
  fuzz::ExpectInputErrorOrSuccess([&] {
    const study::StudyIndex index = study::ReadStudyIndex(dir);
    int placed = 0;
    for (const std::string& sc : index.scenarios)
      for (const study::StudyMethod& m : index.methods)
        for (int seed : m.seeds) {
          if (++placed > 16) break;
          const std::string csv = study::EvalPath(dir, sc, m.name, seed, ".episodes.csv");
          const std::string run = study::RunDir(dir, sc, m.name, seed);
          // Names from the fuzzed index may leave the directory ("../x") or be invalid: only plain ones.
          if (csv.find("..") != std::string::npos || csv.find('\0') != std::string::npos) continue;
          MakeDirs(std::filesystem::path(csv).parent_path().string());
          WriteFileAtomic(csv, part[1]);
          if (m.learned) {
            MakeDirs(run);
            WriteFileAtomic(run + "/done.json", part[2]);
          }
        }
    study::WriteStudyReport(dir, /*figures=*/false);
  });
  return 0;
}
