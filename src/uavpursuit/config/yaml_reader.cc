#include "uavpursuit/config/yaml_reader.h"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cmath>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <vector>

#include <yaml-cpp/eventhandler.h>

#include "uavpursuit/common/atomic_file.h"
#include "uavpursuit/common/error.h"

namespace uavpursuit::config {

std::string Fmt(double v) {
  std::ostringstream os;
  os.precision(6);
  os << v;
  return os.str();
}

std::string FmtExact(double v) {
  if (v == 0) return "0";  // -0 too
  char buf[40];
  for (int p = 6; p <= 17; ++p) {
    std::snprintf(buf, sizeof buf, "%.*g", p, v);
    if (std::strtod(buf, nullptr) == v) break;
  }
  return buf;
}

namespace {
// Optimal-string-alignment distance: insertions, deletions, substitutions and swaps of two neighbours, one
// edit each ("nmae" is one edit from "name", as a typist sees it).
size_t EditDistance(const std::string& a, const std::string& b) {
  std::vector<std::vector<size_t>> d(a.size() + 1, std::vector<size_t>(b.size() + 1));
  for (size_t i = 0; i <= a.size(); ++i) d[i][0] = i;
  for (size_t j = 0; j <= b.size(); ++j) d[0][j] = j;
  for (size_t i = 1; i <= a.size(); ++i) {
    for (size_t j = 1; j <= b.size(); ++j) {
      d[i][j] = std::min({d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + (a[i - 1] != b[j - 1])});
      if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1]) d[i][j] = std::min(d[i][j], d[i - 2][j - 2] + 1);
    }
  }
  return d[a.size()][b.size()];
}
}  // namespace

MapReader::MapReader(YAML::Node node, std::string file, std::string path, std::shared_ptr<const Origins> origins)
    : node_(std::move(node)), file_(std::move(file)), path_(std::move(path)), origins_(std::move(origins)) {
  if (!node_.IsMap()) {
    throw InputError(file_ + ": " + (path_.empty() ? std::string("<root>") : path_) + ": must be a map of key: value");
  }
}

std::string MapReader::KeyPath(const std::string& key) const { return path_.empty() ? key : path_ + "." + key; }

std::string MapReader::FileFor(const std::string& key) const {
  if (!origins_) return file_;
  // The deepest recorded prefix of the key path: "a.b[2].c", then "a.b[2]", "a.b", "a".
  for (std::string p = KeyPath(key); !p.empty();) {
    if (auto it = origins_->find(p); it != origins_->end()) return it->second;
    const size_t cut = p.find_last_of(".[");
    if (cut == std::string::npos || cut == 0) break;
    p.resize(cut);
    if (p.size() < path_.size()) break;  // above this map: its own file_ already says where it came from
  }
  return file_;
}


void MapReader::Fail(const std::string& key, const std::string& value, const std::string& rule) const {
  std::string msg = FileFor(key) + ": " + KeyPath(key);
  if (!value.empty()) msg += " = " + value;
  throw InputError(msg + ": " + rule);  // one line: InputError escapes what the file held
}
void MapReader::Fail(const std::string& key, double value, const std::string& rule) const {
  Fail(key, Fmt(value), rule);
}

bool MapReader::Has(const std::string& key) const { return static_cast<bool>(node_[key]); }

YAML::Node MapReader::Get(const std::string& key) const {
  read_.insert(key);
  YAML::Node n = node_[key];
  if (!n) {
    // A misspelt key is the usual cause: name it rather than the missing one.
    for (const auto& kv : node_) {
      const std::string k = kv.first.as<std::string>();
      // Two edits turn most four-letter keys into others ("time" into "name"): one for short keys.
      const size_t near = std::min(k.size(), key.size()) <= 4 ? 1 : 2;
      if (!read_.count(k) && EditDistance(k, key) <= near)
        Fail(k, "", "unknown key (did you mean '" + key + "'?)");
    }
    Fail(key, "", "required key is missing");
  }
  if (n.IsNull()) Fail(key, "null", "must have a value");
  return n;
}

namespace {
// A node as an error message shows it: a scalar's text, else what it is.
std::string Scalar(const YAML::Node& n) {
  if (n.IsScalar()) return n.Scalar();
  if (n.IsMap()) return "<a map>";
  if (n.IsSequence()) return "<a list>";
  return "<nothing>";
}

bool ParseDouble(const YAML::Node& n, double* out) {
  if (!n.IsScalar()) return false;
  const std::string& s = n.Scalar();
  // YAML's [-+]?(.inf|.Inf|.INF), and what strtod reads (inf, Inf, infinity, 1e999).
  if (s == ".inf" || s == ".Inf" || s == ".INF" || s == "+.inf" || s == "+.Inf" || s == "+.INF") {
    *out = INFINITY;
    return true;
  }
  if (s == "-.inf" || s == "-.Inf" || s == "-.INF") {
    *out = -INFINITY;
    return true;
  }
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(s.c_str(), &end);
  if (s.empty() || end != s.c_str() + s.size() || std::isnan(v)) return false;
  *out = v;
  return true;
}
// The boolean spellings the readers take (and CanonicalYaml writes as one).
bool ParseBool(const std::string& s, bool* out) {
  if (s == "true" || s == "True" || s == "yes") return *out = true, true;
  if (s == "false" || s == "False" || s == "no") return *out = false, true;
  return false;
}
}  // namespace

double MapReader::Double(const std::string& key) const {
  const YAML::Node n = Get(key);
  double v;
  if (!ParseDouble(n, &v)) Fail(key, Scalar(n), "must be a number");
  return v;
}
double MapReader::Double(const std::string& key, double def) const {
  read_.insert(key);
  return Has(key) ? Double(key) : def;
}

int MapReader::Int(const std::string& key) const {
  const YAML::Node n = Get(key);
  double v;
  if (!ParseDouble(n, &v) || v != std::floor(v) || std::fabs(v) > 2e9) Fail(key, Scalar(n), "must be an integer");
  return static_cast<int>(v);
}
int MapReader::Int(const std::string& key, int def) const {
  read_.insert(key);
  return Has(key) ? Int(key) : def;
}

bool MapReader::Bool(const std::string& key) const {
  const YAML::Node n = Get(key);
  const std::string s = Scalar(n);
  bool v = false;
  if (!ParseBool(s, &v)) Fail(key, s, "must be true or false");
  return v;
}
bool MapReader::Bool(const std::string& key, bool def) const {
  read_.insert(key);
  return Has(key) ? Bool(key) : def;
}

std::string MapReader::String(const std::string& key) const {
  const YAML::Node n = Get(key);
  if (!n.IsScalar()) Fail(key, Scalar(n), "must be a string");
  return n.Scalar();
}
std::string MapReader::String(const std::string& key, const std::string& def) const {
  read_.insert(key);
  return Has(key) ? String(key) : def;
}

std::string MapReader::Enum(const std::string& key, const std::vector<std::string>& choices) const {
  const std::string s = String(key);
  for (const auto& c : choices)
    if (c == s) return s;
  std::string list;
  for (const auto& c : choices) list += (list.empty() ? "" : ", ") + c;
  Fail(key, s, "must be one of {" + list + "}");
}
std::string MapReader::Enum(const std::string& key, const std::vector<std::string>& choices,
                            const std::string& def) const {
  read_.insert(key);
  return Has(key) ? Enum(key, choices) : def;
}

std::vector<double> MapReader::Doubles(const std::string& key, int n) const {
  const YAML::Node node = Get(key);
  if (!node.IsSequence()) Fail(key, Scalar(node), "must be a list of numbers");
  if (n >= 0 && static_cast<int>(node.size()) != n) Fail(key, "", "must be a list of exactly " + std::to_string(n) + " numbers");
  if (node.size() == 0) Fail(key, "[]", "must not be empty");
  std::vector<double> out;
  for (size_t i = 0; i < node.size(); ++i) {
    double v;
    if (!ParseDouble(node[i], &v)) Fail(key + "[" + std::to_string(i) + "]", Scalar(node[i]), "must be a number");
    out.push_back(v);
  }
  return out;
}

std::vector<std::string> MapReader::Strings(const std::string& key) const {
  const YAML::Node node = Get(key);
  if (node.IsScalar()) return {node.Scalar()};
  if (!node.IsSequence() || node.size() == 0) Fail(key, "", "must be a string or a non-empty list of strings");
  std::vector<std::string> out;
  for (size_t i = 0; i < node.size(); ++i) {
    if (!node[i].IsScalar()) Fail(key + "[" + std::to_string(i) + "]", "", "must be a string");
    out.push_back(node[i].Scalar());
  }
  return out;
}

std::pair<double, double> MapReader::Range(const std::string& key) const {
  const YAML::Node node = Get(key);
  double lo, hi;
  if (node.IsScalar() && ParseDouble(node, &lo)) return {lo, lo};  // a single number means a fixed value
  if (!node.IsSequence() || node.size() != 2) Fail(key, Scalar(node), "must be a number or a [min, max] list");
  const auto v = Doubles(key, 2);
  lo = v[0];
  hi = v[1];
  if (!(std::isfinite(lo) && std::isfinite(hi))) Fail(key, "", "range bounds must be finite");
  if (lo > hi) Fail(key, "[" + Fmt(lo) + ", " + Fmt(hi) + "]", "min must be <= max");
  return {lo, hi};
}

MapReader MapReader::Map(const std::string& key) const {
  const YAML::Node n = Get(key);
  if (!n.IsMap()) Fail(key, Scalar(n), "must be a map of key: value");
  return MapReader(n, FileFor(key), KeyPath(key), origins_);
}

std::vector<MapReader> MapReader::MapList(const std::string& key) const {
  const YAML::Node n = Get(key);
  if (!n.IsSequence() || n.size() == 0) Fail(key, "", "must be a non-empty list of maps");
  std::vector<MapReader> out;
  for (size_t i = 0; i < n.size(); ++i) {
    const std::string k = KeyPath(key) + "[" + std::to_string(i) + "]";
    const std::string file = FileFor(key + "[" + std::to_string(i) + "]");
    if (!n[i].IsMap()) throw InputError(file + ": " + k + ": must be a map of key: value");
    out.emplace_back(n[i], file, k, origins_);
  }
  return out;
}

double MapReader::Positive(const std::string& key) const {
  const double v = Double(key);
  if (!(v > 0) || !std::isfinite(v)) Fail(key, v, "must be a finite number > 0");
  return v;
}

double MapReader::InRange(const std::string& key, double lo, double hi) const {
  const double v = Double(key);
  if (!(v >= lo && v <= hi)) Fail(key, v, "must be in [" + Fmt(lo) + ", " + Fmt(hi) + "]");
  return v;
}

double MapReader::InRange(const std::string& key, double lo, double hi, double def) const {
  read_.insert(key);
  return Has(key) ? InRange(key, lo, hi) : def;
}

void MapReader::CheckNoUnknownKeys() const {
  for (const auto& kv : node_) {
    const std::string k = kv.first.as<std::string>();
    if (read_.count(k)) continue;
    // The nearest key this map reads, when the unknown one is a likely misspelling of it (as in Get).
    std::string best;
    size_t best_d = 0;
    for (const std::string& known : read_) {
      const size_t near = std::min(k.size(), known.size()) <= 4 ? 1 : 2;
      const size_t d = EditDistance(k, known);
      if (d <= near && (best.empty() || d < best_d)) best = known, best_d = d;
    }
    if (!best.empty()) Fail(k, "", "unknown key (did you mean '" + best + "'?)");
    Fail(k, "", "unknown key (check spelling; see docs/design.md)");
  }
}

MapReader LoadYamlFile(const std::string& path) {
  CheckRegularFile(path);
  std::ifstream in(path);
  if (!in) throw InputError(path + ": cannot open (missing or unreadable)");
  std::stringstream ss;
  ss << in.rdbuf();
  return ParseYaml(ss.str(), path);
}

namespace {
// Every map key of the document is a plain scalar given once, the nesting is bounded, and so is the document
// with its aliases expanded: the readers take keys as names (a YAML complex key, "? [a, b]: 1" or
// "{a: 1}: 2", made yaml-cpp throw a bad conversion that escaped as an internal error; found by
// fuzz/fuzz_scenario.cc), yaml-cpp keeps both entries of a repeated key and the readers would take the first
// silently, and a kilobyte of nested aliases (a "billion laughs" file) expands to more nodes than any reader
// could visit.
constexpr long kMaxYamlNodes = 1000000;

void CheckPlainKeys(const YAML::Node& n, const std::string& label, int depth, long* budget) {
  if (depth > 64) throw InputError(label + ":" + std::to_string(n.Mark().line + 1) + ": nested too deeply (> 64 levels)");
  if (--*budget < 0)
    throw InputError(label + ": too large (more than " + std::to_string(kMaxYamlNodes) +
                     " values with its aliases expanded)");
  if (n.IsMap()) {
    std::set<std::string> keys;
    for (const auto& kv : n) {
      if (!kv.first.IsScalar())
        throw InputError(label + ":" + std::to_string(kv.first.Mark().line + 1) +
                                 ": a map key must be a plain name, not a list or a map");
      if (!keys.insert(kv.first.Scalar()).second)
        throw InputError(label + ":" + std::to_string(kv.first.Mark().line + 1) + ": key '" + kv.first.Scalar() +
                         "' given twice in one map");
      CheckPlainKeys(kv.second, label, depth + 1, budget);
    }
  } else if (n.IsSequence()) {
    for (const auto& e : n) CheckPlainKeys(e, label, depth + 1, budget);
  }
}

// Parses documents and drops them: ParseYaml counts with it, at most two documents. Not YAML::LoadAll, which
// never ends on a stray ',' (yaml-cpp 0.7 reads it as one empty document after another; found by
// fuzz/fuzz_experiment_config.cc: a 1-byte file took all of the machine's memory).
class DocumentCounter : public YAML::EventHandler {
 public:
  void OnDocumentStart(const YAML::Mark&) override {}
  void OnDocumentEnd() override {}
  void OnNull(const YAML::Mark&, YAML::anchor_t) override {}
  void OnAlias(const YAML::Mark&, YAML::anchor_t) override {}
  void OnScalar(const YAML::Mark&, const std::string&, YAML::anchor_t, const std::string&) override {}
  void OnSequenceStart(const YAML::Mark&, const std::string&, YAML::anchor_t, YAML::EmitterStyle::value) override {}
  void OnSequenceEnd() override {}
  void OnMapStart(const YAML::Mark&, const std::string&, YAML::anchor_t, YAML::EmitterStyle::value) override {}
  void OnMapEnd() override {}
};

}  // namespace

namespace {
// Keys whose values the readers take as text whatever they look like ("name: 1e3" is not "name: 1000").
bool TextKey(const std::string& key) { return key == "name" || key == "description" || key == "weights"; }

void AppendCanonical(const YAML::Node& n, std::string* out, bool text = false) {
  if (n.IsMap()) {
    std::map<std::string, YAML::Node> sorted;
    for (const auto& kv : n) sorted.emplace(kv.first.Scalar(), kv.second);
    *out += '{';
    for (const auto& [k, v] : sorted) {
      *out += std::to_string(k.size()) + ':' + k + '=';
      AppendCanonical(v, out, TextKey(k));
      *out += ';';
    }
    *out += '}';
  } else if (n.IsSequence()) {
    *out += '[';
    for (const auto& e : n) {
      AppendCanonical(e, out);
      *out += ';';
    }
    *out += ']';
  } else if (n.IsScalar()) {
    // A value as the readers take it: a number (60, 60.0, 6e1, 0x3C, .Inf; -0 is 0) or a boolean (true, True,
    // yes) in one spelling, any other scalar (and a name, a description, a path) as its text.
    const std::string& t = n.Scalar();
    double v = 0;
    if (text) {
      *out += 's' + std::to_string(t.size()) + ':' + t;
    } else if (ParseDouble(n, &v)) {
      *out += 'n' + FmtExact(v);
    } else if (bool b = false; ParseBool(t, &b)) {
      *out += b ? "b1" : "b0";
    } else {
      *out += 's' + std::to_string(t.size()) + ':' + t;
    }
  } else {
    *out += '~';
  }
}
}  // namespace

std::string CanonicalYaml(const YAML::Node& node) {
  std::string out;
  AppendCanonical(node, &out);
  return out;
}

MapReader ParseYaml(const std::string& text, const std::string& label) {
  YAML::Node root;
  try {
    std::istringstream in(text);
    YAML::Parser parser(in);
    DocumentCounter counter;
    int docs = 0;
    while (docs < 2 && parser.HandleNextDocument(counter)) ++docs;
    root = YAML::Load(text);  // the first document
    if (docs > 1 && root && !root.IsNull())
      throw InputError(label + ": more than one YAML document ('---'); a file holds one");
    if (docs > 1)
      throw InputError(label + ": the first YAML document is empty (a stray ',' or '---' before the content?)");
  } catch (const YAML::Exception& e) {
    // yaml-cpp quotes the offending character, which may be a newline (found by fuzz/fuzz_scenario.cc).
    throw InputError(label + ":" + std::to_string(e.mark.line + 1) + ": malformed YAML: " + e.msg);
  }
  if (!root || root.IsNull()) throw InputError(label + ": empty file");
  long budget = kMaxYamlNodes;
  CheckPlainKeys(root, label, 0, &budget);
  return MapReader(root, label, "");
}

}  // namespace uavpursuit::config
