#include "openplace/util/memory.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <vector>

#include "openplace/util/error.h"

namespace openplace {
namespace {

TEST(Memory, ByteSizesParseWithTheirUnitsAndNonsenseIsRefused) {
  EXPECT_EQ(ParseByteSize("8G"), 8'000'000'000u);
  EXPECT_EQ(ParseByteSize("512M"), 512'000'000u);
  EXPECT_EQ(ParseByteSize("2.5g"), 2'500'000'000u);
  EXPECT_EQ(ParseByteSize("1500000"), 1'500'000u);
  for (const char* bad : {"", "G", "8X", "8GB", "-1G", "0", "nanG", "1k", "1e20"}) {
    EXPECT_THROW(ParseByteSize(bad), Error) << bad;
  }
}

TEST(Memory, TheBudgetRefusesWhatExceedsItAndNamesTheWork) {
  EXPECT_GT(MemoryBudgetBytes(), uint64_t{100} << 20);  // half of any machine this runs on
  SetMemoryBudgetBytes(50'000'000);
  EXPECT_EQ(MemoryBudgetBytes(), 50'000'000u);
  EXPECT_NO_THROW(CheckMemoryBudget(50'000'000, "exactly the budget"));
  try {
    CheckMemoryBudget(60'000'000, "reading 5000000 points");
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("reading 5000000 points would need 0.06 GB"), std::string::npos) << m;
    EXPECT_NE(m.find("memory budget of 0.05 GB (set by SetMemoryBudgetBytes)"), std::string::npos) << m;
  }
  // A front end names its own setting.
  SetMemoryBudgetSettingName("--budget");
  try {
    CheckMemoryBudget(60'000'000, "a grid");
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("(set by --budget)"), std::string::npos) << e.what();
  }
  SetMemoryBudgetSettingName("SetMemoryBudgetBytes");
  SetMemoryBudgetBytes(0);  // back to the default
  EXPECT_GT(MemoryBudgetBytes(), 50'000'000u);
}

TEST(Memory, PrefaultingKeepsWhatTheMemoryHolds) {
  // 40 MB: above the size where the threads start.
  std::vector<uint32_t> data(10u << 20);
  for (size_t i = 0; i < data.size(); i += 997) data[i] = static_cast<uint32_t>(i);
  PrefaultInParallel(data.data(), data.size() * sizeof(uint32_t));
  for (size_t i = 0; i < data.size(); i += 997) ASSERT_EQ(data[i], i);
  std::vector<float> filled;
  ResizeForBulkFill(filled, 12u << 20);
  ASSERT_EQ(filled.size(), 12u << 20);
  EXPECT_EQ(std::count(filled.begin(), filled.end(), 0.0f), static_cast<std::ptrdiff_t>(filled.size()));
}

}  // namespace
}  // namespace openplace
