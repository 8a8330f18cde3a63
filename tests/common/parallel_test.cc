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

TEST(AsyncWorkerTest, RunsJobsInOrderAndRethrows) {
  int init_calls = 0;
  std::vector<int> seen;
  AsyncWorker w([&] { ++init_calls; });
  for (int k = 0; k < 50; ++k) {
    w.Submit([&seen, k] { seen.push_back(k); });
    w.Wait();
  }
  ASSERT_EQ(seen.size(), 50u);
  for (int k = 0; k < 50; ++k) EXPECT_EQ(seen[k], k);
  EXPECT_EQ(init_calls, 1);
  w.Submit([] { throw std::runtime_error("job failed"); });
  EXPECT_THROW(w.Wait(), std::runtime_error);
  w.Wait();  // the error is reported once
  w.Submit([&seen] { seen.push_back(99); });
  w.Wait();
  EXPECT_EQ(seen.back(), 99);
}

}  // namespace
}  // namespace uavpursuit
