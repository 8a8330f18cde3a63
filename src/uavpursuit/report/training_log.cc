#include "uavpursuit/report/training_log.h"

#include <climits>
#include <cmath>
#include <cstdio>
#include <limits>

#include "uavpursuit/common/atomic_file.h"
#include "uavpursuit/common/csv.h"
#include "uavpursuit/common/error.h"

namespace uavpursuit::report {
namespace {

// An int cell >= min_value (csv::ParseInt's message) that also fits an int.
int ParseIntCell(const std::string& s, const std::string& label, size_t line_no, const char* column,
                 long long min_value) {
  const long long v = csv::ParseInt(s, label, line_no, column, min_value);
  if (v > INT_MAX) {
    throw InputError(csv::Where(label, line_no) + "column " + column + " must be at most " + std::to_string(INT_MAX) +
                     ", got '" + s + "'");
  }
  return static_cast<int>(v);
}

}  // namespace

std::string FormatTrainingLogRow(const TrainingLogRow& r) {
  char buf[200];
  char cap[32] = "";
  if (r.success) std::snprintf(cap, sizeof cap, "%.2f", r.capture_time_s);
  char steps[32] = "";
  if (r.env_steps >= 0) std::snprintf(steps, sizeof steps, "%lld", static_cast<long long>(r.env_steps));
  std::snprintf(buf, sizeof buf, "%d,%.6g,%d,%s,%d,%d,%s\n", r.episode, r.reward, r.success ? 1 : 0, cap, r.steps,
                r.collisions, steps);
  return buf;
}

std::string FormatTrainingLog(const std::vector<TrainingLogRow>& rows) {
  std::string s = std::string(kTrainingLogHeader) + "\n";
  for (const TrainingLogRow& r : rows) s += FormatTrainingLogRow(r);
  return s;
}

std::vector<TrainingLogRow> ParseTrainingLog(const std::string& text, const std::string& label) {
  const std::vector<std::string> lines = csv::SplitLines(text);
  if (lines.empty()) {
    throw InputError(csv::Where(label, 1) + "empty file, expected header '" + kTrainingLogHeader + "'");
  }
  const bool v1 = lines[0] == kTrainingLogHeaderV1;
  if (lines[0] != kTrainingLogHeader && !v1) {
    throw InputError(csv::Where(label, 1) + "header must be exactly '" + kTrainingLogHeader + "' (or, written before " +
                     "the env_steps column, '" + kTrainingLogHeaderV1 + "')");
  }
  const size_t columns = v1 ? 6 : 7;
  std::vector<TrainingLogRow> rows;
  for (size_t i = 1; i < lines.size(); ++i) {
    const size_t ln = i + 1;
    if (lines[i].empty()) continue;
    const std::vector<std::string> f = csv::SplitCommas(lines[i]);
    if (f.size() != columns) {
      throw InputError(csv::Where(label, ln) + "expected " + std::to_string(columns) +
                       " comma-separated columns, got " + std::to_string(f.size()));
    }
    TrainingLogRow r;
    r.episode = ParseIntCell(f[0], label, ln, "episode", 0);
    if (!rows.empty() && r.episode <= rows.back().episode) {
      throw InputError(csv::Where(label, ln) + "episode numbers must increase (" + std::to_string(r.episode) +
                       " after " + std::to_string(rows.back().episode) + ")");
    }
    r.reward = csv::ParseFinite(f[1], label, ln, "reward");
    if (f[2] != "0" && f[2] != "1") {
      throw InputError(csv::Where(label, ln) + "column success must be 0 or 1, got '" + f[2] + "'");
    }
    r.success = f[2] == "1";
    r.capture_time_s = std::numeric_limits<double>::quiet_NaN();
    if (!f[3].empty() && f[3] != "nan" && f[3] != "NaN") {
      r.capture_time_s = csv::ParseFinite(f[3], label, ln, "capture_time_s");
      if (r.capture_time_s < 0) {
        throw InputError(csv::Where(label, ln) + "column capture_time_s must be >= 0, empty or nan");
      }
    }
    r.steps = ParseIntCell(f[4], label, ln, "steps", 0);
    r.collisions = ParseIntCell(f[5], label, ln, "collisions", 0);
    if (!v1 && !f[6].empty()) {
      r.env_steps = csv::ParseInt(f[6], label, ln, "env_steps", 0);
      if (!rows.empty() && rows.back().env_steps > r.env_steps) {
        throw InputError(csv::Where(label, ln) + "env_steps must not decrease (" + f[6] + " after " +
                         std::to_string(rows.back().env_steps) + ")");
      }
    }
    rows.push_back(r);
  }
  return rows;
}

std::vector<TrainingLogRow> ReadTrainingLog(const std::string& path) { return ParseTrainingLog(ReadFile(path), path); }

std::vector<ValidationLogRow> ParseValidationLog(const std::string& text, const std::string& label) {
  const std::vector<std::string> lines = csv::SplitLines(text);
  if (lines.empty() || lines[0] != kValidationLogHeader)
    throw InputError(csv::Where(label, 1) + "header must be exactly '" + kValidationLogHeader + "'");
  std::vector<ValidationLogRow> rows;
  for (size_t i = 1; i < lines.size(); ++i) {
    const size_t ln = i + 1;
    if (lines[i].empty()) continue;
    const std::vector<std::string> f = csv::SplitCommas(lines[i]);
    if (f.size() != 5)
      throw InputError(csv::Where(label, ln) + "expected 5 comma-separated columns, got " + std::to_string(f.size()));
    ValidationLogRow r;
    r.episode = ParseIntCell(f[0], label, ln, "episode", 0);
    r.successes = ParseIntCell(f[1], label, ln, "successes", 0);
    r.episodes = ParseIntCell(f[2], label, ln, "episodes", 1);
    if (r.successes > r.episodes)
      throw InputError(csv::Where(label, ln) + "successes must not exceed episodes (" + f[1] + " > " + f[2] + ")");
    r.capture_s = csv::ParseFinite(f[3], label, ln, "mean_capture_time_s");
    if (r.capture_s < 0) throw InputError(csv::Where(label, ln) + "column mean_capture_time_s must be >= 0");
    if (f[4] != "0" && f[4] != "1")
      throw InputError(csv::Where(label, ln) + "column best must be 0 or 1, got '" + f[4] + "'");
    r.best = f[4] == "1";
    if (!rows.empty() && r.episode <= rows.back().episode)
      throw InputError(csv::Where(label, ln) + "episode numbers must increase");
    rows.push_back(r);
  }
  return rows;
}

std::vector<ValidationLogRow> ReadValidationLog(const std::string& path) {
  return ParseValidationLog(ReadFile(path), path);
}

}  // namespace uavpursuit::report
