#include "openplace/util/logging.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

namespace openplace {
namespace {

TEST(Logging, SinkReceivesFormattedMessagesAndCanBeRemoved) {
  std::vector<std::pair<LogLevel, std::string>> got;
  SetLogSink([&](LogLevel level, std::string_view m) { got.emplace_back(level, std::string(m)); });
  Log(LogLevel::kWarning, "dropped ", 3, " points of ", 2.5);
  SetLogSink(nullptr);
  Log(LogLevel::kInfo, "not seen");
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0].first, LogLevel::kWarning);
  EXPECT_EQ(got[0].second, "dropped 3 points of 2.5");
}

}  // namespace
}  // namespace openplace
