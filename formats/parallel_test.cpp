// The one parallel loop: every item runs once, results do not depend on the thread count,
// and the error rethrown is the first in input order.
#include "formats/parallel.h"

#include <gtest/gtest.h>

#include <atomic>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

namespace bingrasp {
namespace {

TEST(ParallelFor, RunsEveryItemOnceOnAnyThreadCount) {
  for (int threads : {0, 1, 2, 7}) {
    std::vector<std::atomic<int>> runs(1000);
    ParallelFor(1000, threads, [&](int i) { ++runs[i]; });
    for (int i = 0; i < 1000; ++i) ASSERT_EQ(runs[i].load(), 1) << "item " << i;
  }
  ParallelFor(0, 4, [](int) { FAIL() << "no item of an empty range runs"; });
}

TEST(ParallelFor, RethrowsTheFirstErrorInInputOrder) {
  // Items 300 and 700 throw; 700 is made to throw first in time (300 waits until it has).
  for (int threads : {1, 2, 4}) {
    std::atomic<bool> late_thrown{threads == 1};
    try {
      ParallelFor(1000, threads, [&](int i) {
        if (i == 700) {
          late_thrown = true;
          throw std::runtime_error("700");
        }
        if (i == 300) {
          while (!late_thrown) std::this_thread::yield();
          throw std::runtime_error("300");
        }
      });
      FAIL() << "no exception";
    } catch (const std::runtime_error& e) {
      EXPECT_EQ(std::string(e.what()), "300") << threads << " threads";
    }
  }
}

TEST(ParallelRows, CoversEveryRowInChunks) {
  std::vector<std::atomic<int>> rows(103);
  ParallelRows(103, 3, [&](int begin, int end) {
    EXPECT_LE(end - begin, 4);
    for (int r = begin; r < end; ++r) ++rows[r];
  });
  for (int r = 0; r < 103; ++r) ASSERT_EQ(rows[r].load(), 1) << "row " << r;
}

TEST(ResolveThreads, ZeroMeansAllCores) {
  EXPECT_EQ(ResolveThreads(3), 3);
  EXPECT_EQ(ResolveThreads(0), static_cast<int>(std::max(1u, std::thread::hardware_concurrency())));
  EXPECT_EQ(ResolveThreads(-1), ResolveThreads(0));
}

}  // namespace
}  // namespace bingrasp
