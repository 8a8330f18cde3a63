#include "uavpursuit/common/parallel.h"

#include <gtest/gtest.h>

#include <stdexcept>
#include <vector>

namespace uavpursuit {
namespace {

TEST(ThreadPoolTest, EveryTaskRunsExactlyOnceOverManyRuns) {
  ThreadPool pool(2);
  EXPECT_EQ(pool.size(), 2);
  for (int rep = 0; rep < 500; ++rep) {
    std::vector<int> hits(37, 0);
    pool.Run(37, [&](int i, int tid) {
      ASSERT_GE(tid, 0);
      ASSERT_LT(tid, 2);
      hits[i] += 1;
    });
    for (int h : hits) ASSERT_EQ(h, 1) << "rep " << rep;
  }
}

TEST(ThreadPoolTest, RethrowsTheTaskException) {
  ThreadPool pool(2);
  EXPECT_THROW(pool.Run(10, [](int i, int) { if (i == 3) throw std::runtime_error("task 3"); }), std::runtime_error);
  // The pool stays usable afterwards.
  int sum = 0;
  pool.Run(1, [&](int i, int) { sum += i + 1; });
  EXPECT_EQ(sum, 1);
}

TEST(ParallelForTest, CoversTheRange) {
  std::vector<int> v(100, 0);
  ParallelFor(100, 2, [&](int i, int) { v[i] = i; });
  for (int i = 0; i < 100; ++i) EXPECT_EQ(v[i], i);
}

}  // namespace
}  // namespace uavpursuit
