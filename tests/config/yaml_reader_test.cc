// Strict YAML reader: unknown keys, ranges, enums, integers, and messages that name file, key path and rule.
#include "uavpursuit/config/yaml_reader.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <string>
#include <vector>

#include "uavpursuit/common/error.h"

namespace uavpursuit::config {
namespace {

// Runs `fn` and returns the InputError message (fails the test if nothing or something else is thrown).
template <typename Fn>
std::string ErrorOf(Fn fn) {
  try {
    fn();
  } catch (const InputError& e) {
    return e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "wrong exception type: " << e.what();
    return "";
  }
  ADD_FAILURE() << "no InputError thrown";
  return "";
}

#define EXPECT_CONTAINS(haystack, needle) \
  EXPECT_NE(std::string(haystack).find(needle), std::string::npos) << "'" << (needle) << "' not in: " << (haystack)

TEST(YamlReaderTest, UnknownKeyDetectedAfterReads) {
  const MapReader m = ParseYaml("alpha: 1\nbeta: 2\ngamma: 3\n", "t.yaml");
  EXPECT_EQ(m.Double("alpha"), 1.0);
  EXPECT_EQ(m.Int("beta"), 2);
  const std::string msg = ErrorOf([&] { m.CheckNoUnknownKeys(); });
  EXPECT_CONTAINS(msg, "t.yaml: gamma");
  EXPECT_CONTAINS(msg, "unknown key");
  // Optional reads of absent keys and of present keys both count as read.
  EXPECT_EQ(m.Double("delta", 4.0), 4.0);
  EXPECT_EQ(m.Double("gamma", 9.0), 3.0);
  EXPECT_NO_THROW(m.CheckNoUnknownKeys());
}

TEST(YamlReaderTest, NestedUnknownKeyNamesFullPath) {
  const MapReader root = ParseYaml("outer:\n  inner:\n    a: 1\n    zz: 2\n", "n.yaml");
  const MapReader outer = root.Map("outer");
  const MapReader inner = outer.Map("inner");
  EXPECT_EQ(inner.Double("a"), 1.0);
  EXPECT_EQ(inner.KeyPath("a"), "outer.inner.a");
  EXPECT_CONTAINS(ErrorOf([&] { inner.CheckNoUnknownKeys(); }), "n.yaml: outer.inner.zz: unknown key");
  // A list of maps names the index.
  const MapReader l = ParseYaml("items:\n  - {x: 1}\n  - {x: 2, y: 3}\n", "l.yaml");
  const auto items = l.MapList("items");
  ASSERT_EQ(items.size(), 2u);
  EXPECT_EQ(items[1].Double("x"), 2.0);
  EXPECT_CONTAINS(ErrorOf([&] { items[1].CheckNoUnknownKeys(); }), "l.yaml: items[1].y: unknown key");
}

TEST(YamlReaderTest, MissingAndNullKeys) {
  const MapReader m = ParseYaml("a: 1\nb:\n", "m.yaml");
  EXPECT_CONTAINS(ErrorOf([&] { m.Double("zzz"); }), "m.yaml: zzz: required key is missing");
  EXPECT_CONTAINS(ErrorOf([&] { m.Double("b"); }), "m.yaml: b = null: must have a value");
}

TEST(YamlReaderTest, AMissingKeyNamesAMisspeltOneOnlyWhenClose) {
  // Swapped neighbours are one edit; a short key takes one edit at most ("time" is two from "name": missing).
  EXPECT_CONTAINS(ErrorOf([] { ParseYaml("nmae: x\n", "s.yaml").String("name"); }),
                  "s.yaml: nmae: unknown key (did you mean 'name'?)");
  EXPECT_CONTAINS(ErrorOf([] { ParseYaml("time: 1\n", "s.yaml").String("name"); }), "s.yaml: name: required key is missing");
  EXPECT_CONTAINS(ErrorOf([] { ParseYaml("dt_sx: 1\n", "s.yaml").Double("dt_s"); }),
                  "dt_sx: unknown key (did you mean 'dt_s'?)");
  EXPECT_CONTAINS(ErrorOf([] { ParseYaml("capture_radus_m: 1\n", "s.yaml").Double("capture_radius_m"); }),
                  "capture_radus_m: unknown key (did you mean 'capture_radius_m'?)");
}

TEST(YamlReaderTest, RangeValidation) {
  const MapReader m = ParseYaml("ok: [1, 2]\nfixed: 5\nbad: [3, 1]\nthree: [1, 2, 3]\ninf: [1, .inf]\n"
                                "word: [1, x]\nmap: {min: 1, max: 2}\ntext: soon\n",
                                "r.yaml");
  EXPECT_EQ(m.Range("ok"), std::make_pair(1.0, 2.0));
  EXPECT_EQ(m.Range("fixed"), std::make_pair(5.0, 5.0));
  const std::string bad = ErrorOf([&] { m.Range("bad"); });
  EXPECT_CONTAINS(bad, "r.yaml: bad");
  EXPECT_CONTAINS(bad, "[3, 1]");
  EXPECT_CONTAINS(bad, "min must be <= max");
  EXPECT_CONTAINS(ErrorOf([&] { m.Range("three"); }), "r.yaml: three = <a list>: must be a number or a [min, max] list");
  EXPECT_CONTAINS(ErrorOf([&] { m.Range("map"); }), "r.yaml: map = <a map>: must be a number or a [min, max] list");
  EXPECT_CONTAINS(ErrorOf([&] { m.Range("text"); }), "r.yaml: text = soon: must be a number or a [min, max] list");
  EXPECT_CONTAINS(ErrorOf([&] { m.Range("inf"); }), "must be finite");
  EXPECT_CONTAINS(ErrorOf([&] { m.Range("word"); }), "r.yaml: word[1] = x: must be a number");
}

TEST(YamlReaderTest, EnumMessageListsChoices) {
  const MapReader m = ParseYaml("mode: fast\nother: sideways\n", "e.yaml");
  EXPECT_EQ(m.Enum("mode", {"slow", "fast"}), "fast");
  const std::string msg = ErrorOf([&] { m.Enum("other", {"keep", "flee", "break"}); });
  EXPECT_CONTAINS(msg, "e.yaml: other = sideways");
  EXPECT_CONTAINS(msg, "must be one of {keep, flee, break}");
  EXPECT_EQ(m.Enum("absent", {"a", "b"}, "b"), "b");
}

TEST(YamlReaderTest, IntegerCheck) {
  const MapReader m = ParseYaml("i: 7\nneg: -3\nfrac: 2.5\nword: abc\nbig: 1e12\nsci: 1e3\n", "i.yaml");
  EXPECT_EQ(m.Int("i"), 7);
  EXPECT_EQ(m.Int("neg"), -3);
  EXPECT_EQ(m.Int("sci"), 1000);
  EXPECT_CONTAINS(ErrorOf([&] { m.Int("frac"); }), "i.yaml: frac = 2.5: must be an integer");
  EXPECT_CONTAINS(ErrorOf([&] { m.Int("word"); }), "i.yaml: word = abc: must be an integer");
  EXPECT_CONTAINS(ErrorOf([&] { m.Int("big"); }), "must be an integer");
  EXPECT_EQ(m.Int("absent", 11), 11);
}

TEST(YamlReaderTest, NumbersBoolsStringsAndChecks) {
  const MapReader m = ParseYaml(
      "x: 1.5\ninf: .inf\nnan: .nan\nword: abc\nflag: yes\nnotflag: 2\ns: hello\nlist: [a, b]\n"
      "neg: -1\nhigh: 11\n",
      "v.yaml");
  EXPECT_EQ(m.Double("x"), 1.5);
  EXPECT_TRUE(std::isinf(m.Double("inf")));
  EXPECT_CONTAINS(ErrorOf([&] { m.Double("nan"); }), "must be a number");
  EXPECT_CONTAINS(ErrorOf([&] { m.Double("word"); }), "v.yaml: word = abc: must be a number");
  EXPECT_TRUE(m.Bool("flag"));
  EXPECT_CONTAINS(ErrorOf([&] { m.Bool("notflag"); }), "must be true or false");
  EXPECT_EQ(m.String("s"), "hello");
  EXPECT_EQ(m.Strings("list"), (std::vector<std::string>{"a", "b"}));
  EXPECT_EQ(m.Strings("s"), (std::vector<std::string>{"hello"}));
  EXPECT_CONTAINS(ErrorOf([&] { m.Positive("neg"); }), "v.yaml: neg = -1: must be a finite number > 0");
  EXPECT_CONTAINS(ErrorOf([&] { m.Positive("inf"); }), "must be a finite number > 0");
  EXPECT_CONTAINS(ErrorOf([&] { m.InRange("high", 0, 10); }), "v.yaml: high = 11: must be in [0, 10]");
  EXPECT_EQ(m.InRange("x", 0, 10), 1.5);
  EXPECT_CONTAINS(ErrorOf([&] { m.Map("x"); }), "v.yaml: x = 1.5: must be a map");
}

TEST(YamlReaderTest, ParseAndLoadErrors) {
  EXPECT_CONTAINS(ErrorOf([] { ParseYaml("a: [1, 2\n", "p.yaml"); }), "p.yaml:");
  EXPECT_CONTAINS(ErrorOf([] { ParseYaml("a: [1, 2\n", "p.yaml"); }), "malformed YAML");
  EXPECT_CONTAINS(ErrorOf([] { ParseYaml("", "p.yaml"); }), "p.yaml: empty file");
  EXPECT_CONTAINS(ErrorOf([] { ParseYaml("- 1\n- 2\n", "p.yaml"); }), "p.yaml: <root>: must be a map");
  EXPECT_CONTAINS(ErrorOf([] { LoadYamlFile("/nonexistent/dir/x.yaml"); }),
                  "/nonexistent/dir/x.yaml: cannot open");
  EXPECT_EQ(Fmt(0.25), "0.25");
  EXPECT_EQ(Fmt(100), "100");
}

// yaml-cpp keeps both entries of a repeated key and loads only a file's first document; the readers would take
// the first value and ignore the rest silently. A kilobyte of nested aliases expands to billions of values.
TEST(YamlReaderTest, RepeatedKeysSecondDocumentsAndAliasBombsAreErrors) {
  EXPECT_CONTAINS(ErrorOf([] { ParseYaml("a: 1\nb: 2\na: 3\n", "p.yaml"); }), "p.yaml:3: key 'a' given twice");
  EXPECT_CONTAINS(ErrorOf([] { ParseYaml("t: {x: 1, x: 2}\n", "p.yaml"); }), "key 'x' given twice");
  EXPECT_CONTAINS(ErrorOf([] { ParseYaml("l:\n  - {x: 1}\n  - {y: 1, y: 2}\n", "p.yaml"); }), "p.yaml:3: key 'y'");
  EXPECT_CONTAINS(ErrorOf([] { ParseYaml("a: 1\n---\nb: 2\n", "p.yaml"); }), "p.yaml: more than one YAML document");
  // A stray ',' is endless empty documents to yaml-cpp's LoadAll (it took all memory): an empty file here.
  EXPECT_CONTAINS(ErrorOf([] { ParseYaml(",", "p.yaml"); }), "p.yaml: the first YAML document is empty");
  EXPECT_CONTAINS(ErrorOf([] { ParseYaml("# only a comment\n", "p.yaml"); }), "p.yaml: empty file");
  EXPECT_CONTAINS(ErrorOf([] { ParseYaml(", episodes: 2000}\n", "p.yaml"); }), "p.yaml");
  std::string bomb = "a0: &a0 [x, x, x, x, x, x, x, x, x, x]\n";
  for (int i = 1; i < 10; ++i) {
    const std::string p = "*a" + std::to_string(i - 1);
    bomb += "a" + std::to_string(i) + ": &a" + std::to_string(i) + " [" + p + ", " + p + ", " + p + ", " + p + ", " +
            p + ", " + p + ", " + p + ", " + p + ", " + p + ", " + p + "]\n";
  }
  EXPECT_CONTAINS(ErrorOf([&] { ParseYaml(bomb, "p.yaml"); }), "p.yaml: too large");
  // The same keys in different maps, and a modest alias, are fine.
  const MapReader r = ParseYaml("a: {x: 1}\nb: {x: 2}\nc: &c [1, 2]\nd: *c\n", "p.yaml");
  EXPECT_EQ(r.Map("b").Int("x"), 2);
}

// Reading a device or a FIFO as a file would never end (/dev/zero) or wait for a writer.
TEST(YamlReaderTest, DevicesAreNotFiles) {
  EXPECT_CONTAINS(ErrorOf([] { LoadYamlFile("/dev/zero"); }), "/dev/zero: not a regular file");
  EXPECT_CONTAINS(ErrorOf([] { LoadYamlFile("/tmp"); }), "/tmp: not a regular file (a directory)");
}

}  // namespace
}  // namespace uavpursuit::config

namespace uavpursuit::config {
namespace {

// What is written to be read again reads back as the same double, in the shortest text that does.
TEST(YamlReaderTest, FmtExactRoundTrips) {
  for (const double v : {0.2, 0.2499996, 0.2000004, 1.0 / 3, 1e-300, 123456789.0, 0.1 + 0.2})
    EXPECT_EQ(std::strtod(FmtExact(v).c_str(), nullptr), v) << FmtExact(v);
  EXPECT_EQ(FmtExact(0.2), "0.2");
  EXPECT_EQ(FmtExact(-0.0), "0");
  EXPECT_EQ(FmtExact(0.2499996), "0.2499996");
}

// The canonical text: one spelling per number (-0 is 0, .INF and +.inf are inf), names kept as text.
TEST(YamlReaderTest, CanonicalYamlKeepsNamesAsText) {
  const auto canon = [](const std::string& text) { return CanonicalYaml(ParseYaml(text, "t.yaml").node()); };
  EXPECT_EQ(canon("a: 0\n"), canon("a: -0.0\n"));
  EXPECT_EQ(canon("a: .inf\n"), canon("a: .INF\n"));
  EXPECT_EQ(canon("a: .inf\n"), canon("a: +.inf\n"));
  EXPECT_EQ(canon("a: 1000\n"), canon("a: 1e3\n"));
  EXPECT_NE(canon("name: 1000\n"), canon("name: 1e3\n"));
  EXPECT_NE(canon("l: [{name: yes}]\n"), canon("l: [{name: 'true'}]\n"));
  EXPECT_NE(canon("description: inf\n"), canon("description: .inf\n"));
  EXPECT_EQ(canon("b: yes\n"), canon("b: True\n"));
}

}  // namespace
}  // namespace uavpursuit::config
