// SpinWorker: every posted job runs once, in order, its writes visible after wait(); an
// exception reaches the caller and the worker goes on; a sleeping worker wakes; the
// destructor runs a job still posted and joins.
#include "util/spin_worker.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <set>
#include <stdexcept>
#include <thread>
#include <vector>

using namespace transgesture;

namespace {

struct Job {
  std::vector<long> data;  // plain memory: wait() must publish it
  long next = 0;
  std::thread::id ran_on;
};

void append(void* p) {
  auto& j = *static_cast<Job*>(p);
  j.data.push_back(j.next);
  j.ran_on = std::this_thread::get_id();
}

void throw_runtime(void*) { throw std::runtime_error("encoder failed"); }

}  // namespace

// (A job the worker has not started when wait() is called runs on the caller instead.)
TEST(SpinWorker, JobsRunOnceInOrderOnOnePersistentWorkerOrTheCaller) {
  SpinWorker w;
  Job j;
  j.data.reserve(3000);
  std::set<std::thread::id> workers;
  for (long k = 0; k < 3000; ++k) {
    j.next = k;
    w.post(append, &j);
    if (k % 2) std::this_thread::sleep_for(std::chrono::microseconds(50));  // let the worker start it
    w.wait();
    ASSERT_EQ(j.data.size(), size_t(k + 1));
    ASSERT_EQ(j.data.back(), k);
    if (j.ran_on != std::this_thread::get_id()) workers.insert(j.ran_on);
  }
  EXPECT_EQ(workers.size(), 1u);  // one thread, created once
}

TEST(SpinWorker, AnExceptionReachesTheCallerAndTheWorkerGoesOn) {
  SpinWorker w;
  for (int round = 0; round < 3; ++round) {
    w.post(throw_runtime, nullptr);
    try {
      w.wait();
      ADD_FAILURE() << "no exception";
    } catch (const std::runtime_error& e) {
      EXPECT_STREQ(e.what(), "encoder failed");
    }
    Job j;
    w.post(append, &j);
    EXPECT_NO_THROW(w.wait());  // the error was taken once
    EXPECT_EQ(j.data.size(), 1u);
  }
}

TEST(SpinWorker, ASleepingWorkerWakesForTheNextJob) {
  SpinWorker w;
  Job j;
  for (long k = 0; k < 4; ++k) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));  // past the spin: asleep
    j.next = k;
    w.post(append, &j);
    w.wait();
  }
  EXPECT_EQ(j.data, (std::vector<long>{0, 1, 2, 3}));
}

TEST(SpinWorker, DestructionJoinsIdleSleepingAndBusyWorkers) {
  for (int i = 0; i < 50; ++i) SpinWorker w;  // never used
  {
    SpinWorker w;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  Job j;
  {
    SpinWorker w;
    w.post(append, &j);  // not waited for: the destructor lets it finish
  }
  EXPECT_EQ(j.data.size(), 1u);
  {
    SpinWorker w;
    w.post(throw_runtime, nullptr);  // an error nobody waits for is dropped, not a crash
  }
}
