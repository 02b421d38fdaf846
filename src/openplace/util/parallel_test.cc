#include "openplace/util/parallel.h"

#include <gtest/gtest.h>

#include <mutex>
#include <stdexcept>
#include <vector>

namespace openplace {
namespace {

TEST(ParallelFor, VisitsEveryIndexOnce) {
  std::vector<int> hits(1000, 0);
  ParallelFor(hits.size(), 4, [&](size_t i) { hits[i] += 1; });
  for (int h : hits) EXPECT_EQ(h, 1);
}

TEST(ParallelFor, RethrowsWorkerException) {
  EXPECT_THROW(ParallelFor(100, 2,
                           [](size_t i) {
                             if (i == 37) throw std::runtime_error("boom");
                           }),
               std::runtime_error);
}

TEST(WorkerTeam, ManyRegionsEachSlotOnceAndSplitCoversTheRange) {
  WorkerTeam team(3);
  ASSERT_EQ(team.size(), 3);
  std::vector<int> per_slot(3, 0);
  for (int region = 0; region < 300; ++region) team.Run([&](int slot) { per_slot[size_t(slot)] += 1; });
  EXPECT_EQ(per_slot, (std::vector<int>{300, 300, 300}));
  std::vector<int> hits(1001, 0);
  team.Split(hits.size(), [&](size_t begin, size_t end) {
    for (size_t i = begin; i < end; ++i) hits[i] += 1;
  });
  for (int h : hits) EXPECT_EQ(h, 1);
  // Fewer items than threads: the empty parts are skipped.
  std::vector<int> two(2, 0);
  team.Split(two.size(), [&](size_t begin, size_t end) {
    for (size_t i = begin; i < end; ++i) two[i] += 1;
  });
  EXPECT_EQ(two, (std::vector<int>{1, 1}));
}

TEST(WorkerTeam, RethrowsAndStaysUsable) {
  WorkerTeam team(2);
  EXPECT_THROW(team.Run([](int slot) {
    if (slot == 1) throw std::runtime_error("worker");
  }),
               std::runtime_error);
  EXPECT_THROW(team.Run([](int slot) {
    if (slot == 0) throw std::runtime_error("caller");
  }),
               std::runtime_error);
  int total = 0;
  std::mutex mutex;
  team.Run([&](int slot) {
    std::lock_guard<std::mutex> lock(mutex);
    total += slot + 1;
  });
  EXPECT_EQ(total, 3);
}

}  // namespace
}  // namespace openplace
