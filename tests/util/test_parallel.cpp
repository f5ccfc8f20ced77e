#include "util/parallel.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <mutex>
#include <set>
#include <stdexcept>
#include <thread>
#include <vector>

#include "transgesture/error.hpp"

using namespace transgesture;

TEST(Parallel, EveryIndexRunsOnceOnAtMostTheThreadsAsked) {
  for (int threads : {1, 2, 3, 8}) {
    std::vector<std::atomic<int>> hits(1000);
    std::mutex mu;
    std::set<std::thread::id> ids;
    parallel_for(hits.size(), threads, [&](size_t i) {
      hits[i]++;
      std::lock_guard<std::mutex> lock(mu);
      ids.insert(std::this_thread::get_id());
    });
    for (size_t i = 0; i < hits.size(); ++i) ASSERT_EQ(hits[i], 1) << i;
    EXPECT_LE(int(ids.size()), threads);
  }
}

// An exception from any call, on any thread (the caller's or another), reaches the caller,
// stops the handing out of work, and nothing hangs.
TEST(Parallel, AnExceptionFromAnyWorkerReachesTheCaller) {
  for (size_t bad : {size_t(0), size_t(1), size_t(5), size_t(63)}) {
    std::atomic<int> calls{0};
    try {
      parallel_for(64, 4, [&](size_t i) {
        ++calls;
        if (i == bad) throw Error("job " + std::to_string(i) + " failed");
        std::this_thread::sleep_for(std::chrono::milliseconds(2));
      });
      FAIL() << "no exception for bad index " << bad;
    } catch (const Error& e) {
      EXPECT_EQ(std::string(e.what()), "job " + std::to_string(bad) + " failed");
    }
    if (bad < 8) {
      EXPECT_LT(calls, 64) << "work went on after the exception at " << bad;
    }
  }
}

TEST(Parallel, ForeignExceptionsArriveAsThemselves) {
  EXPECT_THROW(parallel_for(10, 3, [](size_t i) { if (i == 7) throw std::out_of_range("x"); }),
               std::out_of_range);
}

TEST(Parallel, ThreadCountRule) {
  EXPECT_EQ(default_threads(3), 3);
  EXPECT_GE(default_threads(0), 1);
  EXPECT_EQ(default_threads(0), default_threads());
  EXPECT_THROW(default_threads(-1), Error);
  EXPECT_THROW(parallel_for(4, -2, [](size_t) {}), Error);
  int n = 0;
  parallel_for(0, 4, [&](size_t) { ++n; });  // nothing to do is fine
  EXPECT_EQ(n, 0);
}
