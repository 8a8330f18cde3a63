// Strict YAML reading: every lookup names its key path, every map is checked for unknown keys, every value
// for type and range. Errors are InputError("<file>: <key.path> = <value>: <rule>").
#pragma once

#include <yaml-cpp/yaml.h>

#include <limits>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <vector>

namespace uavpursuit::config {

/// A view of one YAML map node that remembers which keys were read (for unknown-key detection).
class MapReader {
 public:
  /// Which source each key path came from when a node was merged from several (a file extending another,
  /// a command-line --set): key path as KeyPath spells it ("eval.episodes", "methods[1].overrides") -> the
  /// label messages name. A key without an entry takes its nearest recorded ancestor's label, else `file`.
  using Origins = std::map<std::string, std::string>;

  /// `file` is the source path used in messages; `path` the dotted key path of this map ("" for root).
  MapReader(YAML::Node node, std::string file, std::string path,
            std::shared_ptr<const Origins> origins = nullptr);

  bool Has(const std::string& key) const;
  /// Required or optional scalars; optional ones return `def` when absent.
  double Double(const std::string& key) const;
  double Double(const std::string& key, double def) const;
  int Int(const std::string& key) const;
  int Int(const std::string& key, int def) const;
  bool Bool(const std::string& key) const;
  bool Bool(const std::string& key, bool def) const;
  std::string String(const std::string& key) const;
  std::string String(const std::string& key, const std::string& def) const;
  /// A string that must be one of `choices`.
  std::string Enum(const std::string& key, const std::vector<std::string>& choices) const;
  std::string Enum(const std::string& key, const std::vector<std::string>& choices, const std::string& def) const;
  /// A sequence of exactly `n` numbers (n < 0: any length >= 1).
  std::vector<double> Doubles(const std::string& key, int n) const;
  std::vector<std::string> Strings(const std::string& key) const;
  /// A [lo, hi] pair with lo <= hi.
  std::pair<double, double> Range(const std::string& key) const;
  MapReader Map(const std::string& key) const;
  std::vector<MapReader> MapList(const std::string& key) const;

  /// Range checks that throw with the full message.
  double Positive(const std::string& key) const;
  double InRange(const std::string& key, double lo, double hi) const;  // inclusive
  double InRange(const std::string& key, double lo, double hi, double def) const;  // optional

  /// Throws if the map holds a key that was never read.
  void CheckNoUnknownKeys() const;

  [[noreturn]] void Fail(const std::string& key, const std::string& value, const std::string& rule) const;
  [[noreturn]] void Fail(const std::string& key, double value, const std::string& rule) const;
  std::string KeyPath(const std::string& key) const;
  /// The label messages name for `key` of this map: its origin if one is recorded, else file().
  std::string FileFor(const std::string& key) const;
  const std::string& file() const { return file_; }
  const YAML::Node& node() const { return node_; }

 private:
  YAML::Node Get(const std::string& key) const;
  YAML::Node node_;
  std::string file_;
  std::string path_;
  std::shared_ptr<const Origins> origins_;
  mutable std::set<std::string> read_;
};

/// Loads a YAML file whose root must be a map. Missing file or syntax errors -> InputError with line info.
MapReader LoadYamlFile(const std::string& path);
/// Parses YAML text (for tests and embedded configs); `label` stands in for the file name in messages.
MapReader ParseYaml(const std::string& text, const std::string& label);

/// The document's values in one canonical text: map keys sorted, numbers and booleans in one spelling (60,
/// 60.0, 6e1 and 0x3C are one number as the readers take them; True, true and yes one boolean), other scalars
/// and the values of `name`, `description` and `weights` (text whatever they look like) length-prefixed; comments, spacing, quoting and key order gone. Two files with the same content give the
/// same text (a digest of it tells an edited file from a reformatted one: env::Scenario::content_digest). A key
/// given with its default value is still a change (the text does not know the schema).
std::string CanonicalYaml(const YAML::Node& node);

/// Formats a double the way messages print it (shortest round-trip-ish, 6 significant digits).
std::string Fmt(double v);
/// The shortest "%g" text (6 to 17 significant digits) that reads back as exactly `v` ("0" for -0): for what is
/// written to be read again (a channel in channel.yaml or a checkpoint).
std::string FmtExact(double v);

}  // namespace uavpursuit::config
