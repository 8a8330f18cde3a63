// Regression tests for what the fuzzers found (fuzz/, docs/integrity.md "Fuzzing"): every input saved in
// fuzz/regressions/<target>/ is replayed through that target's parser and must end in success or a one-line
// InputError, nothing else.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "uavpursuit/common/atomic_file.h"
#include "uavpursuit/common/error.h"
#include "uavpursuit/common/json_file.h"
#include "uavpursuit/env/scenario.h"
#include "uavpursuit/eval/episodes_csv.h"

namespace uavpursuit {
namespace {

namespace fs = std::filesystem;

// Runs `parse` on every file of fuzz/regressions/<target>/; returns how many there were.
int Replay(const std::string& target, const std::function<void(const std::string& path)>& parse) {
  const fs::path dir = fs::path(UAVP_SOURCE_DIR) / "fuzz" / "regressions" / target;
  int n = 0;
  if (!fs::exists(dir)) return 0;
  for (const auto& e : fs::directory_iterator(dir)) {
    ++n;
    try {
      parse(e.path().string());
    } catch (const InputError& err) {
      const std::string m = err.what();
      EXPECT_EQ(m.find('\n'), std::string::npos) << e.path() << ": " << m;
    }
  }
  return n;
}

TEST(FuzzRegressionTest, ScenarioInputs) {
  // yaml_error_quotes_newline.yaml: yaml-cpp's parse error quoted a newline (a two-line message);
  // multiline_scalar_in_error.yaml: a multi-line scalar quoted in "teams.pursuers = ...: must be an integer".
  EXPECT_GE(Replay("fuzz_scenario", [](const std::string& p) { env::ParseScenario(ReadFile(p), p); }), 2);
}

TEST(FuzzRegressionTest, EpisodesCsvInputs) {
  // success_with_nan_capture.csv: a successful episode with capture time "nan" was read and reached the study
  // report's Mann-Whitney test, which threw std::invalid_argument (fuzz_study_dir,
  // fuzz/regressions/fuzz_study_dir/nan_capture_time.txt); now refused by the reader.
  EXPECT_GE(Replay("fuzz_episodes_csv", [](const std::string& p) { eval::ReadEpisodesCsv(p); }), 1);
  try {
    eval::ReadEpisodesCsv(std::string(UAVP_SOURCE_DIR) + "/fuzz/regressions/fuzz_episodes_csv/success_with_nan_capture.csv");
    ADD_FAILURE() << "a NaN capture time was accepted";
  } catch (const InputError& e) {
    // Row 3 claims a numerical failure that succeeded: refused at the outcome now, before its capture time.
    EXPECT_NE(std::string(e.what()).find(":3: outcome = numerical_failure, success = 1: disagree"), std::string::npos)
        << e.what();
  }
}

// fuzz_study_dir (float_too_big_for_int.txt): a done.json with "episodes": 3.04444e+39 reached nlohmann's
// get<int>() (undefined behaviour, reported by UBSan); integers read back go through JsonInt now.
TEST(FuzzRegressionTest, JsonIntegersMustBeIntegersInRange) {
  EXPECT_EQ(JsonInt(nlohmann::json(5), "x"), 5);
  EXPECT_EQ(JsonInt(nlohmann::json(-3), "x"), -3);
  for (const nlohmann::json& bad : {nlohmann::json(3.04444e39), nlohmann::json(2.5), nlohmann::json("7"),
                                    nlohmann::json(uint64_t{1} << 40), nlohmann::json(-(int64_t{1} << 40))}) {
    try {
      JsonInt(bad, "done.json: episodes");
      ADD_FAILURE() << bad.dump();
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("done.json: episodes: must be an integer"), std::string::npos) << e.what();
    }
  }
  EXPECT_EQ(JsonInt(nlohmann::json::object(), "episodes", 9, "f"), 9);
}

// An InputError is one line whatever its thrower quotes into it (fuzz_experiment_config finding of
// 2026-12-22): control characters become escapes; printable text, escapes already there and UTF-8 stay.
TEST(FuzzRegressionTest, InputErrorsEscapeControlCharacters) {
  const InputError e(std::string("a.yaml: extends = com\x03\nication\t\x7f \xc3\xa9 \\n") + '\0' + "end");
  EXPECT_EQ(std::string(e.what()), "a.yaml: extends = com\\x03\\nication\\x09\\x7f \xc3\xa9 \\n\\x00end");
  EXPECT_EQ(OneLine(OneLine("x\ny")), OneLine("x\ny"));  // idempotent
  // Bytes that are not UTF-8 (a binary file read as YAML) are escaped too: a lone continuation byte, a
  // truncated sequence, an overlong form, a surrogate; 4-byte characters stay.
  EXPECT_EQ(OneLine("a\x80" "b\xc3 \xc0\xaf \xed\xa0\x80 \xf0\x9f\x98\x80\xff"),
            "a\\x80" "b\\xc3 \\xc0\\xaf \\xed\\xa0\\x80 \xf0\x9f\x98\x80\\xff");
  EXPECT_EQ(OneLine(OneLine("\xfe\x01")), OneLine("\xfe\x01"));
  // NEL, the line separator and a bidi override: escaped (a terminal or Python's splitlines breaks on them).
  EXPECT_EQ(OneLine("a\xc2\x85" "b\xe2\x80\xa8" "c\xe2\x80\xae" "d"), "a\\u{0085}b\\u{2028}c\\u{202E}d");
}

TEST(FuzzRegressionTest, PathsTooLongForTheFileSystemAreNotThere) {
  EXPECT_FALSE(PathExists(std::string(5000, 'x')));
  EXPECT_FALSE(PathExists("/etc/hostname/child"));
  EXPECT_TRUE(PathExists(UAVP_SOURCE_DIR));
}

}  // namespace
}  // namespace uavpursuit
