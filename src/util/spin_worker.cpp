#include "util/spin_worker.hpp"

#include <chrono>
#include <utility>

namespace transgesture {

namespace {

using Clock = std::chrono::steady_clock;

inline void cpu_pause() {
#if defined(__x86_64__) || defined(__i386__)
  __builtin_ia32_pause();
#elif defined(__aarch64__)
  asm volatile("yield");
#endif
}

// Spins until ready() (checking the clock every 64 pauses), for at most `spin`; then yields
// until `yield` has passed. Returns ready() at the end.
template <class F>
bool spin_until(F ready, Clock::duration spin, Clock::duration yield) {
  const auto t0 = Clock::now();
  for (;;) {
    for (int i = 0; i < 64; ++i) {
      if (ready()) return true;
      cpu_pause();
    }
    const auto dt = Clock::now() - t0;
    if (dt > yield) return ready();
    if (dt > spin) std::this_thread::yield();
  }
}

constexpr auto kSpin = std::chrono::microseconds(100);
constexpr auto kYield = std::chrono::milliseconds(1);

}  // namespace

SpinWorker::SpinWorker() : thread_([this] { loop(); }) {}

SpinWorker::~SpinWorker() {
  try {
    wait();  // a job still posted finishes first
  } catch (...) {
  }
  fn_ = nullptr;  // the job that stops the loop (a change of posted_: no wake-up is lost)
  posted_.fetch_add(1, std::memory_order_seq_cst);
  posted_.notify_one();
  thread_.join();  // the worker claims it: nobody else will
}

void SpinWorker::post(void (*fn)(void*), void* arg) {
  fn_ = fn, arg_ = arg;
  posted_.fetch_add(1, std::memory_order_seq_cst);  // publishes fn_, arg_
  // Dekker with the worker's sleeping_ store then posted_ load: one of us sees the other.
  if (sleeping_.load(std::memory_order_seq_cst)) posted_.notify_one();
}

void SpinWorker::wait() {
  const uint32_t want = posted_.load(std::memory_order_relaxed);
  uint32_t unclaimed = want - 1;
  if (claimed_.compare_exchange_strong(unclaimed, want, std::memory_order_acq_rel)) {
    done_.store(want, std::memory_order_relaxed);  // not started yet (worker preempted): run it here
    ++taken_back_;
    if (fn_) fn_(arg_);
    return;
  }
  auto ready = [&] { return done_.load(std::memory_order_acquire) == want; };
  spin_until(ready, kSpin, Clock::duration::max());  // the job is short: never sleeps
  if (error_) std::rethrow_exception(std::exchange(error_, nullptr));
}

void SpinWorker::loop() {
  uint32_t seen = 0;
  for (;;) {
    auto posted = [&] { return posted_.load(std::memory_order_acquire) != seen; };
    if (!spin_until(posted, kSpin, kYield)) {
      sleeping_.store(true, std::memory_order_seq_cst);
      while (posted_.load(std::memory_order_seq_cst) == seen) posted_.wait(seen, std::memory_order_seq_cst);
      sleeping_.store(false, std::memory_order_relaxed);
    }
    uint32_t unclaimed = seen++;
    if (!claimed_.compare_exchange_strong(unclaimed, seen, std::memory_order_acq_rel)) continue;  // the caller took it
    if (!fn_) return;
    try {
      fn_(arg_);
    } catch (...) {
      error_ = std::current_exception();
    }
    done_.store(seen, std::memory_order_release);  // publishes the job's writes and error_
  }
}

}  // namespace transgesture
