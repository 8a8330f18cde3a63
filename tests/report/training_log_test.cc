// metrics.csv (the training log): format, round trip and the reader's errors.
#include "uavpursuit/report/training_log.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "uavpursuit/common/error.h"

namespace uavpursuit::report {
namespace {

void ExpectError(const std::string& text, const std::vector<std::string>& needles) {
  try {
    ParseTrainingLog(text, "m.csv");
    ADD_FAILURE() << "no InputError for: " << text;
  } catch (const InputError& e) {
    for (const std::string& n : needles) EXPECT_NE(std::string(e.what()).find(n), std::string::npos) << e.what();
  }
}

TEST(TrainingLogTest, FormatsRowsAsTrainingWritesThem) {
  EXPECT_STREQ(kTrainingLogHeader, "episode,reward,success,capture_time_s,steps,collisions,env_steps");
  EXPECT_EQ(FormatTrainingLogRow({7, -12.3456789, true, 41.256, 165, 2, 2640}), "7,-12.3457,1,41.26,165,2,2640\n");
  // A failed episode leaves the capture time empty, whatever the stats held; unknown env_steps stay empty.
  EXPECT_EQ(FormatTrainingLogRow({8, 3.5, false, 99.0, 240, 0}), "8,3.5,0,,240,0,\n");
  EXPECT_EQ(FormatTrainingLog({{1, 2, false, 0, 3, 0, 48}}), std::string(kTrainingLogHeader) + "\n1,2,0,,3,0,48\n");
  EXPECT_EQ(FormatTrainingLog({}), std::string(kTrainingLogHeader) + "\n");
}

TEST(TrainingLogTest, ReadsFilesFromBeforeTheEnvStepsColumn) {
  const std::vector<TrainingLogRow> rows =
      ParseTrainingLog(std::string(kTrainingLogHeaderV1) + "\n1,2,1,30.5,122,0\n2,3,0,,480,1\n", "old.csv");
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[0].env_steps, -1);
  EXPECT_EQ(rows[1].collisions, 1);
  // A V1 header with seven columns, or the new header with six, is refused.
  ExpectError(std::string(kTrainingLogHeaderV1) + "\n1,2,1,30.5,122,0,5\n", {"m.csv:2:", "expected 6"});
  ExpectError(std::string(kTrainingLogHeader) + "\n1,2,1,30.5,122,0\n", {"m.csv:2:", "expected 7"});
}

TEST(TrainingLogTest, ParseReadsBackWhatFormatWrote) {
  const std::vector<TrainingLogRow> rows = {{1, -5.25, false, 0, 240, 1, 3840}, {2, 18.125, true, 37.5, 150, 0, 3840}};
  const std::vector<TrainingLogRow> back = ParseTrainingLog(FormatTrainingLog(rows), "m.csv");
  ASSERT_EQ(back.size(), 2u);
  EXPECT_EQ(back[0].episode, 1);
  EXPECT_EQ(back[0].reward, -5.25);
  EXPECT_FALSE(back[0].success);
  EXPECT_TRUE(std::isnan(back[0].capture_time_s));
  EXPECT_EQ(back[0].steps, 240);
  EXPECT_EQ(back[0].collisions, 1);
  EXPECT_TRUE(back[1].success);
  EXPECT_EQ(back[1].capture_time_s, 37.5);
  EXPECT_EQ(back[1].env_steps, 3840);
  // Formatting what was read gives the same text (checkpoints hold the rows as text).
  EXPECT_EQ(FormatTrainingLog(back), FormatTrainingLog(rows));
  // CRLF line ends, blank lines and "nan" capture cells are accepted; zero rows is an empty log.
  EXPECT_EQ(ParseTrainingLog(std::string(kTrainingLogHeader) + "\r\n\r\n0,1,0,nan,3,0,\r\n", "m.csv").size(), 1u);
  EXPECT_TRUE(ParseTrainingLog(std::string(kTrainingLogHeader) + "\n", "m.csv").empty());
}

TEST(TrainingLogTest, BadFilesAreInputErrorsNamingTheLine) {
  const std::string h = std::string(kTrainingLogHeader) + "\n";
  ExpectError("", {"m.csv:1:", "empty file"});
  ExpectError("episode,reward,success\n1,2,1\n", {"m.csv:1:", "header must be exactly"});
  ExpectError(h + "1,2,1,3,4,0\n", {"m.csv:2:", "expected 7"});
  ExpectError(h + "1,x,1,3,4,0,\n", {"m.csv:2:", "reward"});
  ExpectError(h + "1,2,2,3,4,0,\n", {"m.csv:2:", "success must be 0 or 1"});
  ExpectError(h + "1,2,1,-3,4,0,\n", {"m.csv:2:", "capture_time_s"});
  ExpectError(h + "1,2,0,,-4,0,\n", {"m.csv:2:", "steps"});
  ExpectError(h + "1,2,0,,4,0,\n1,2,0,,4,0,\n", {"m.csv:3:", "increase", "1 after 1"});
  ExpectError(h + "99999999999,2,0,,4,0,\n", {"m.csv:2:", "episode"});
  ExpectError(h + "1,2,0,,4,0,-3\n", {"m.csv:2:", "env_steps"});
  ExpectError(h + "1,2,0,,4,0,96\n2,2,0,,4,0,48\n", {"m.csv:3:", "env_steps must not decrease"});
  EXPECT_THROW(ReadTrainingLog("/nonexistent/metrics.csv"), InputError);
}

}  // namespace
}  // namespace uavpursuit::report
