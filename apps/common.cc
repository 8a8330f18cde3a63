#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <memory>
#include <vector>

#include "apps/commands.h"
#include "uavpursuit/common/atomic_file.h"
#include "uavpursuit/common/data_path.h"
#include "uavpursuit/common/error.h"
#include "uavpursuit/common/parallel.h"
#include "uavpursuit/env/learned_evader.h"
#include "uavpursuit/env/scenario.h"

namespace uavpursuit::apps {

namespace {
std::atomic<bool> progress_line_open{false};  // a live progress line not ended by a newline
}  // namespace

bool ProgressLineOpen() { return progress_line_open.load(); }

const CLI::Validator kSeedCheck(
    [](std::string& s) -> std::string {
      if (s.empty() || s.find_first_not_of("0123456789") != std::string::npos) return "must be a whole number >= 0";
      errno = 0;
      (void)std::strtoull(s.c_str(), nullptr, 10);
      if (errno == ERANGE) return "must be at most 18446744073709551615";
      return "";
    },
    "SEED");

void RefuseOutputOverInput(const std::string& out_flag, const std::string& out,
                           const std::vector<std::pair<std::string, std::string>>& inputs) {
  if (out.empty() || !PathExists(out)) return;
  for (const auto& [flag, path] : inputs) {
    std::error_code ec;
    if (!path.empty() && PathExists(path) && std::filesystem::equivalent(out, path, ec) && !ec) {
      throw InputError(out_flag + " " + out + ": the same file as " + flag +
                       " (an input of this command: it would be overwritten); write elsewhere");
    }
  }
}

void RefuseConfigAmongOutputs(const std::string& config, const std::string& out, const std::vector<std::string>& files) {
  for (const std::string& file : files)
    RefuseOutputOverInput("--out", out + "/" + file, {{"--config", config}});
}

void RefuseAnotherCommandsDirectory(const std::string& out, const std::string& command) {
  struct Marker {
    const char* file;
    const char* command;
    const char* what;
  };
  static const Marker kMarkers[] = {{"experiment.resolved.yaml", "experiment", "an experiment"},
                                    {"study.json", "experiment", "an experiment"},
                                    {"robustness.json", "robustness", "a robustness study"},
                                    {"cells", "robustness", "a robustness study"},
                                    {"checkpoint.pt", "train", "a training run"},
                                    {"state.json", "train-evader", "an evader training"},
                                    {"demo.json", "demo", "a demo"},
                                    // a finished run of an experiment: continued by `train`, its done.json
                                    // would no longer describe it
                                    {"done.json", "experiment", "a finished run of an experiment"}};
  if (out.empty()) return;
  for (const Marker& m : kMarkers) {
    if (command == m.command || !PathExists(out + "/" + m.file)) continue;
    throw InputError("--out " + out + ": holds " + m.what + " (" + m.file + "); `" + command +
                     "` would write its own files into that one's: pick another --out");
  }
  // Nor over files of the user's that only share a name with its own: a directory that is not this command's
  // (none of its markers) keeps a report.md, a figures/ folder, ... that the command would replace.
  struct Own {
    const char* command;
    std::vector<const char*> markers, writes;
    const char* report_title;  ///< the first line of its report.md (a directory of a version without markers)
  };
  static const Own kOwn[] = {
      {"experiment", {"experiment.resolved.yaml", "study.json"}, {"report.md", "figures", "runs", "eval"}, nullptr},
      {"robustness", {"robustness.json", "cells"}, {"report.md", "robustness.csv", "figures"}, nullptr},
      {"demo", {"demo.json"}, {"report.md"}, "# uavpursuit demo report"}};
  for (const Own& o : kOwn) {
    if (command != o.command) continue;
    bool ours = false;
    for (const char* m : o.markers) ours |= PathExists(out + "/" + m);
    if (!ours && o.report_title != nullptr && PathExists(out + "/report.md")) {
      const std::string head = ReadFile(out + "/report.md").substr(0, std::strlen(o.report_title));
      ours = head == o.report_title;  // (demo.json is written since the twenty-first session)
    }
    if (ours) return;
    for (const char* w : o.writes) {
      if (!PathExists(out + "/" + w)) continue;
      throw InputError("--out " + out + ": holds " + w + " but no " + o.markers[0] + " (not a directory `" +
                       command + "` wrote): `" + command + "` would replace it; pick another --out (or an empty one)");
    }
  }
}

void PrepareOutputFile(const std::string& flag, const std::string& path, const std::string& kind,
                       const std::function<bool(const std::string& head)>& is_own_kind) {
  if (path.empty()) return;
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);
  if (fs::is_directory(st)) throw InputError(flag + " " + path + ": is a directory (name the file to write)");
  if (fs::exists(st) && !fs::is_regular_file(st)) return;  // a device: the write says what it does
  // Nothing is created yet (the command may still refuse its inputs): the nearest existing ancestor must be
  // a directory this process can write in; the rest is made when the outputs are written.
  const fs::path parent = fs::path(path).parent_path();
  fs::path existing = parent.empty() ? fs::path(".") : parent;
  while (!existing.empty() && !fs::exists(existing, ec)) existing = existing.parent_path();
  if (existing.empty()) existing = ".";
  if (!fs::is_directory(existing, ec))
    throw InputError(flag + " " + path + ": cannot create its directory " + parent.string() + " (" +
                     existing.string() + " is not a directory)");
  if (::access(existing.c_str(), W_OK) != 0)
    throw InputError(flag + " " + path + ": cannot write in " + existing.string() + " (" + std::strerror(errno) + ")");
  if (!fs::exists(st)) return;
  std::string head(64 * 1024, '\0');
  {
    std::FILE* f = std::fopen(path.c_str(), "rb");
    if (f == nullptr) throw InputError(flag + " " + path + ": exists and cannot be read (" + std::strerror(errno) + ")");
    head.resize(std::fread(head.data(), 1, head.size(), f));
    std::fclose(f);
  }
  if (head.empty() || is_own_kind(head)) return;  // an empty file holds nothing to lose
  throw InputError(flag + " " + path + ": exists and is not " + kind +
                   " (another kind of file would be replaced); write elsewhere or delete it first");
}

bool JsonObjectWithKeys(const std::string& head, std::initializer_list<const char*> keys) {
  const size_t i = head.find_first_not_of(" \t\r\n");
  if (i == std::string::npos || head[i] != '{') return false;
  for (const char* k : keys)
    if (head.find('"' + std::string(k) + '"') == std::string::npos) return false;
  return true;
}

void AddNoFiguresFlag(CLI::App* c, bool* figures, const std::string& help) {
  c->add_flag_callback("--no-figures", [figures] { *figures = false; }, help);
}

const CLI::Validator kDataPath(
    [](std::string& s) -> std::string {
      if (!s.empty()) s = FindDataPath(s);
      return "";
    },
    "");

const CLI::Validator kThreadsCheck(
    [](std::string& s) -> std::string {
      const std::string rule = "must be a whole number in [0, " + std::to_string(kMaxThreads) + "] (0 = automatic)";
      if (s.empty() || s.size() > 9 || s.find_first_not_of("0123456789") != std::string::npos) return rule;
      return std::stol(s) > kMaxThreads ? rule : "";
    },
    "THREADS");

const CLI::Validator kNotEmpty(
    [](std::string& s) -> std::string { return s.empty() ? "must not be empty (leave the option out instead)" : ""; },
    "");

void Progress(const std::string& line, bool final) {
  // On a terminal (or with UAVP_PROGRESS set): one line redrawn in place. Otherwise (a log file, CI): the
  // line with a newline at most every 30 s, so long runs under nohup still show where they are.
  static const bool live = ::isatty(2) || (std::getenv("UAVP_PROGRESS") != nullptr);
  if (live) {
    std::fprintf(stderr, "\r%-100s%s", line.c_str(), final ? "\n" : "");
    std::fflush(stderr);
    progress_line_open = !final;
    return;
  }
  using Clock = std::chrono::steady_clock;
  static Clock::time_point last = Clock::now();
  static bool printed = false;  // short commands stay quiet: the final line only follows earlier ones
  if (line.empty()) return;
  const Clock::time_point now = Clock::now();
  if (final ? !printed : now - last < std::chrono::seconds(30)) return;
  last = now;
  printed = true;
  std::fprintf(stderr, "%s\n", line.c_str());
  std::fflush(stderr);
}

const char* const kCommsHelp =
    "Override the pursuers' communication channel, merged key by key over the scenario's comms: section\n"
    "(a YAML flow map, braces optional; keys loss, burst, latency_s, range_m, fallback, max_age_s as in\n"
    "docs/design.md \"Communication\"), or \"perfect\" for the implicit channel of the paper. Example:\n"
    "--comms \"loss: 0.2, latency_s: 0.5\"  or  --comms \"burst: {p_good_bad: 0.05, p_bad_good: 0.25, "
    "loss_good: 0, loss_bad: 0.9}, range_m: 1000\"";

void ApplyCommsFlag(const std::string& text, env::Scenario* sc) {
  if (text.empty()) return;
  sc->comms = env::ParseCommsOverride(text, sc->comms, "--comms");
}

const char* const kEvaderHelp =
    "Fly another evader model than the scenario's: threat_table (the paper's Table 1), gap_seeking, or an\n"
    "evader file written by `uavpursuit train-evader` (DIR/evader.json; models/evaders/*/evader.json), e.g.\n"
    "--evader models/evaders/hard_3v1_fan_vs_pool/evader.json (docs/design.md \"Evader models\")";

void ApplyEvaderFlag(const std::string& value, env::Scenario* sc) {
  if (value.empty()) return;
  sc->evader_net.reset();
  sc->evader_weights_path.clear();
  if (value == "threat_table") {
    sc->evader_model = env::EvaderModelKind::kThreatTable;
  } else if (value == "gap_seeking") {
    sc->evader_model = env::EvaderModelKind::kGapSeeking;
  } else {
    try {
      sc->evader_net = std::make_shared<const env::EvaderNet>(env::LoadEvaderFile(value));
    } catch (const InputError& e) {
      throw InputError("--evader " + value + ": " + e.what() + " (threat_table, gap_seeking or an evader file)");
    }
    sc->evader_model = env::EvaderModelKind::kLearned;
    sc->evader_weights_path = value;
  }
}

std::string DescribeEvader(const env::Scenario& sc) {
  const std::string name = env::ToString(sc.evader_model);
  return sc.evader_model == env::EvaderModelKind::kLearned ? name + " (" + sc.evader_weights_path + ")" : name;
}

std::string Hms(double s) {
  if (!std::isfinite(s) || s < 0) s = 0;
  const long t = static_cast<long>(s + 0.5);
  char buf[32];
  std::snprintf(buf, sizeof buf, "%ld:%02ld:%02ld", t / 3600, (t / 60) % 60, t % 60);
  return buf;
}

}  // namespace uavpursuit::apps
