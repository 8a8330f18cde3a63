#include "uavpursuit/common/csv.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>

#include "uavpursuit/common/error.h"

namespace uavpursuit::csv {

std::vector<std::string> SplitLines(const std::string& text) {
  std::vector<std::string> lines;
  size_t pos = 0;
  while (pos <= text.size()) {
    size_t nl = text.find('\n', pos);
    if (nl == std::string::npos) nl = text.size();
    std::string line = text.substr(pos, nl - pos);
    if (!line.empty() && line.back() == '\r') line.pop_back();
    lines.push_back(std::move(line));
    pos = nl + 1;
  }
  // A trailing newline yields one empty final element; drop it.
  if (!lines.empty() && lines.back().empty()) lines.pop_back();
  return lines;
}

std::vector<std::string> SplitCommas(const std::string& line) {
  std::vector<std::string> out;
  size_t pos = 0;
  while (true) {
    const size_t c = line.find(',', pos);
    if (c == std::string::npos) {
      out.push_back(line.substr(pos));
      break;
    }
    out.push_back(line.substr(pos, c - pos));
    pos = c + 1;
  }
  return out;
}

std::string Where(const std::string& label, size_t line_no) { return label + ":" + std::to_string(line_no) + ": "; }

double ParseFinite(const std::string& s, const std::string& label, size_t line_no, const char* column) {
  const char* b = s.c_str();
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(b, &end);
  if (s.empty() || end != b + s.size() || errno == ERANGE || !std::isfinite(v)) {
    throw InputError(Where(label, line_no) + "column " + column + " must be a finite number, got '" + s + "'");
  }
  return v;
}

long long ParseInt(const std::string& s, const std::string& label, size_t line_no, const char* column,
                   long long min_value) {
  const char* b = s.c_str();
  char* end = nullptr;
  errno = 0;
  const long long v = std::strtoll(b, &end, 10);
  if (s.empty() || end != b + s.size() || errno == ERANGE || v < min_value) {
    throw InputError(Where(label, line_no) + "column " + column + " must be an integer >= " +
                     std::to_string(min_value) + ", got '" + s + "'");
  }
  return v;
}

}  // namespace uavpursuit::csv
