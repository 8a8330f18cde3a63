#include "uavpursuit/study/layout.h"

#include <filesystem>
#include <nlohmann/json.hpp>

#include "uavpursuit/common/atomic_file.h"
#include "uavpursuit/common/error.h"
#include "uavpursuit/common/json_file.h"
#include "uavpursuit/common/names.h"
#include "uavpursuit/policy/registry.h"

namespace uavpursuit::study {
namespace fs = std::filesystem;

std::string EvalPath(const std::string& dir, const std::string& scenario, const std::string& method, int seed,
                     const std::string& suffix) {
  return dir + "/eval/" + scenario + "/" + method + "/seed" + std::to_string(seed) + suffix;
}

std::string TransferKey(const std::string& scenario, const std::string& target) {
  return scenario + "/transfer/" + target;
}

bool IsFolderName(const std::string& name) { return NameProblem(name, /*spaces=*/false).empty(); }


std::string RunDir(const std::string& dir, const std::string& scenario, const std::string& method, int seed) {
  return dir + "/runs/" + scenario + "/" + method + "/seed" + std::to_string(seed);
}

void WriteStudyIndex(const std::string& dir, const StudyIndex& index) {
  nlohmann::json j;
  j["title"] = index.title;
  j["scenarios"] = index.scenarios;
  j["reference"] = index.reference;
  j["eval_episodes"] = index.eval_episodes;
  j["eval_seed"] = index.eval_seed;
  j["command"] = index.command;
  if (!index.transfer.empty()) j["transfer"] = index.transfer;  // absent before transfer: existed
  for (const auto& m : index.methods) {
    j["methods"].push_back(
        {{"name", m.name}, {"algo", m.algo}, {"kind", m.learned ? "learned" : "rule"}, {"seeds", m.seeds}});
  }
  WriteChecksummedJsonFile(dir + "/study.json", j);
}

StudyIndex ReadStudyIndex(const std::string& dir) {
  const std::string path = dir + "/study.json";
  if (!PathExists(path))
    throw InputError(dir + ": not an experiment directory (no study.json; run `uavpursuit experiment` first)");
  const nlohmann::json j = ReadJsonFile(path, /*warn_if_unchecked=*/true);  // verified if it has a checksum
  try {
    StudyIndex s;
    s.title = j.value("title", "");
    s.scenarios = j.at("scenarios").get<std::vector<std::string>>();
    s.reference = j.value("reference", "");
    s.eval_episodes = JsonInt(j, "eval_episodes", 0, path);
    s.eval_seed = j.value("eval_seed", 0ULL);
    s.command = j.value("command", "");
    if (j.contains("transfer")) s.transfer = j.at("transfer").get<std::map<std::string, std::vector<std::string>>>();
    for (const auto& m : j.at("methods")) {
      std::vector<int> seeds;
      for (const auto& sd : m.at("seeds")) seeds.push_back(JsonInt(sd, path + ": methods[].seeds"));
      StudyMethod sm{m.at("name").get<std::string>(), m.at("algo").get<std::string>(), seeds};
      if (m.contains("kind")) {
        sm.learned = m.at("kind").get<std::string>() != "rule";
      } else {
        const policy::MethodInfo* reg = policy::MethodRegistry::Global().Find(sm.algo);
        sm.learned = reg == nullptr || reg->kind == policy::MethodKind::kLearned;
      }
      s.methods.push_back(sm);
    }
    return s;
  } catch (const nlohmann::json::exception& e) {
    throw InputError(path + ": corrupt study index (" + std::string(e.what()) + ")");
  }
}

}  // namespace uavpursuit::study
