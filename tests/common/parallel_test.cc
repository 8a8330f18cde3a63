#include "uavpursuit/common/parallel.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <ctime>
#include <stdexcept>
#include <thread>
#include <vector>

namespace uavpursuit {
namespace {

double ProcessCpuSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

// With the spin budget (the default), without it, and with a long one: the same tasks, once each.
class ThreadPoolSpinTest : public ::testing::TestWithParam<int> {};

TEST_P(ThreadPoolSpinTest, EveryTaskRunsExactlyOnceOverManyRuns) {
  ThreadPool pool(2, GetParam());
  EXPECT_EQ(pool.size(), 2);
  for (int rep = 0; rep < 2000; ++rep) {
    std::vector<int> hits(rep % 7 + 2, 0);
    pool.Run(static_cast<int>(hits.size()), [&](int i, int tid) {
      ASSERT_GE(tid, 0);
      ASSERT_LT(tid, 2);
      hits[i] += 1;
    });
    for (int h : hits) ASSERT_EQ(h, 1) << "rep " << rep;
    if (rep % 500 == 0) std::this_thread::sleep_for(std::chrono::microseconds(300));  // workers asleep
  }
}

TEST_P(ThreadPoolSpinTest, AsyncWorkerRunsJobsInOrder) {
  AsyncWorker w({}, GetParam());
  std::vector<int> seen;
  for (int k = 0; k < 2000; ++k) {
    w.Submit([&seen, k] { seen.push_back(k); });
    if (k % 500 == 0) std::this_thread::sleep_for(std::chrono::microseconds(300));
    w.Wait();
    ASSERT_EQ(seen.size(), static_cast<size_t>(k + 1));
  }
  for (int k = 0; k < 2000; ++k) ASSERT_EQ(seen[k], k);
}

INSTANTIATE_TEST_SUITE_P(SpinBudgets, ThreadPoolSpinTest, ::testing::Values(0, ThreadPool::kDefaultSpinUs, 2000));

// An idle pool stops spinning once its budget is spent: 100 ms after the last loop the workers have used
// well under those 100 ms of CPU (an unbounded spin would use all of them).
TEST(ThreadPoolTest, AnIdlePoolSleeps) {
  ThreadPool pool(2, 1000);
  AsyncWorker w({}, 1000);
  std::vector<int> v(4, 0);
  pool.Run(4, [&](int i, int) { v[i] = 1; });
  w.Submit([] {});
  w.Wait();
  const double cpu0 = ProcessCpuSeconds();
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  EXPECT_LT(ProcessCpuSeconds() - cpu0, 0.03);
}

// The spin accounting (train's "useful work"): an idle pool's workers spin out their budget once each and
// count it; a pool without a budget counts nothing; the counted time is CPU the process did burn.
TEST(ThreadPoolTest, SpinningIsCountedAsSpinNotAsWork) {
  {
    const int64_t spin0 = SpinNanoseconds().load();
    ThreadPool pool(2, 0);
    std::vector<int> v(4, 0);
    for (int rep = 0; rep < 50; ++rep) pool.Run(4, [&](int i, int) { v[i] += 1; });
    EXPECT_EQ(SpinNanoseconds().load(), spin0);
  }
  const double cpu0 = ProcessCpuSeconds();
  const int64_t spin0 = SpinNanoseconds().load();
  {
    ThreadPool pool(2, 20000);  // the worker spins 20 ms for work that never comes, then sleeps
    std::vector<int> v(4, 0);
    pool.Run(4, [&](int i, int) { v[i] = 1; });
    std::this_thread::sleep_for(std::chrono::milliseconds(60));
  }
  const double spun = 1e-9 * static_cast<double>(SpinNanoseconds().load() - spin0);
  const double cpu = ProcessCpuSeconds() - cpu0;
  // The caller sleeps, so the process's CPU in that window is the worker's spin (plus starting the pool): the
  // counted spin is most of it, and never more (it is CPU time, however loaded the machine is). A budget of
  // wall time, not counted beyond it: the pool slept after spinning.
  EXPECT_GT(spun, 0.001);
  EXPECT_GE(spun, 0.5 * cpu);
  EXPECT_LE(spun, cpu + 1e-3);
  EXPECT_LT(spun, 0.045);
}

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

// RunOwned: task i on thread i when stealing is off (what VecEnv's construction relies on: each chunk's envs
// allocated by the thread that steps them), and with it every task still runs exactly once, whether the
// other thread is spinning, asleep or slow to start.
TEST_P(ThreadPoolSpinTest, RunOwnedRunsTaskIOnThreadIOrOnceElsewhere) {
  ThreadPool pool(3, GetParam());
  // Three threads on two cores: with the long spin budget a strict Run often waits for its descheduled owner.
  const int reps = GetParam() > 1000 ? 100 : 1000;
  for (int rep = 0; rep < reps; ++rep) {
    const int n = rep % 3 + 1;
    std::vector<int> hits(n, 0), on(n, -1);
    pool.RunOwned(n, [&](int i, int tid) {
      hits[i] += 1;
      on[i] = tid;
    }, -1);
    for (int i = 0; i < n; ++i) {
      ASSERT_EQ(hits[i], 1) << "rep " << rep;
      ASSERT_EQ(on[i], i) << "rep " << rep;
    }
    std::vector<int> hits2(n, 0);
    pool.RunOwned(n, [&](int i, int) { hits2[i] += 1; }, rep % 2 == 0 ? 0 : ThreadPool::kDefaultStealAfterUs);
    for (int h : hits2) ASSERT_EQ(h, 1) << "rep " << rep;
    if (rep % 250 == 0) std::this_thread::sleep_for(std::chrono::microseconds(300));  // workers asleep
  }
  EXPECT_THROW(pool.RunOwned(2, [](int i, int) { if (i == 1) throw std::runtime_error("task 1"); }), std::runtime_error);
  int sum = 0;
  pool.RunOwned(1, [&](int i, int) { sum += i + 1; });
  EXPECT_EQ(sum, 1);
}

// A helper that waits in HelpUntil takes tasks of the Runs posted meanwhile; every task runs exactly once,
// whoever runs it, and a task's exception reaches the poster.
TEST(SharedTasksTest, PosterAndHelperRunEveryTaskOnce) {
  SharedTasks tasks;
  std::atomic<bool> stop{false};
  std::atomic<int> helped{0};
  std::thread helper([&] {
    tasks.HelpUntil([&] { return stop.load(); });
  });
  for (int rep = 0; rep < 500; ++rep) {
    std::vector<int> hits(rep % 5 + 1, 0);
    const std::thread::id poster = std::this_thread::get_id();
    tasks.Run(static_cast<int>(hits.size()), [&](int i) {
      ++hits[static_cast<size_t>(i)];
      if (std::this_thread::get_id() != poster) helped.fetch_add(1);
      std::this_thread::sleep_for(std::chrono::microseconds(20));
    });
    for (int h : hits) ASSERT_EQ(h, 1) << "rep " << rep;
  }
  EXPECT_THROW(tasks.Run(4, [](int i) { if (i == 2) throw std::runtime_error("task 2"); }), std::runtime_error);
  int sum = 0;
  tasks.Run(3, [&](int i) { sum += i; });  // usable afterwards (the helper may run some: each adds once)
  stop.store(true);
  helper.join();
  EXPECT_EQ(sum, 3);
  EXPECT_GT(helped.load(), 0);  // 1500 tasks of 20 us: the spinning helper took some
  // Without a helper the poster runs them all.
  SharedTasks alone;
  std::vector<int> hits(7, 0);
  alone.Run(7, [&](int i) { ++hits[static_cast<size_t>(i)]; });
  for (int h : hits) EXPECT_EQ(h, 1);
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
