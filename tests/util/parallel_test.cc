// ParallelFor (core/util/parallel.h): every index once, any thread count, the serial loop's
// exception.
#include "core/util/parallel.h"

#include <gtest/gtest.h>

#include <atomic>
#include <stdexcept>
#include <string>
#include <vector>

namespace sv {
namespace {

TEST(ParallelFor, RunsEveryIndexOnceWhateverTheThreadCount) {
  for (int threads : {0, 1, 2, 3, 16}) {
    SCOPED_TRACE(threads);
    std::vector<int> hits(1000, 0);
    ParallelFor(
        int(hits.size()), [&](int i) { ++hits[i]; }, threads);
    for (int h : hits)
      ASSERT_EQ(h, 1);
  }
  ParallelFor(0, [](int) { FAIL(); });
}

TEST(ParallelFor, RethrowsTheLowestFailingIndexAsASerialLoopWould) {
  for (int threads : {1, 2, 4}) {
    SCOPED_TRACE(threads);
    std::atomic<int> ran{0};
    try {
      ParallelFor(
          200,
          [&](int i) {
            ++ran;
            if (i == 37 || i == 150) throw std::runtime_error("index " + std::to_string(i));
          },
          threads);
      FAIL() << "no exception";
    } catch (const std::runtime_error& e) {
      EXPECT_STREQ(e.what(), "index 37");
    }
    EXPECT_GE(ran.load(), 38);
  }
}

}  // namespace
}  // namespace sv
