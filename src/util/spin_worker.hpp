// A persistent helper thread for one caller, handed one job at a time through atomics: while
// jobs follow each other closely there is no system call, lock or allocation per job (both
// sides spin with a CPU pause). An idle worker spins ~100 µs, then yields until ~1 ms, then
// sleeps on a futex (std::atomic::wait); only the post after such a sleep makes a system call.
// A job the worker has not started by the time the caller waits for it (the worker was
// preempted on a busy machine, or is still waking) is taken back and run by the caller, so a
// second thread costs little where there is no second core.
#pragma once
#include <atomic>
#include <cstdint>
#include <exception>
#include <thread>

namespace transgesture {

class SpinWorker {
 public:
  SpinWorker();   // starts the thread
  ~SpinWorker();  // runs a job still posted, then joins (its exception, if any, is dropped)
  SpinWorker(const SpinWorker&) = delete;
  SpinWorker& operator=(const SpinWorker&) = delete;

  // Runs fn(arg) (fn not null) on the worker. The previous job must have been waited for.
  void post(void (*fn)(void*), void* arg);
  // Returns once the posted job has finished (its writes are then visible to the caller);
  // rethrows what it threw. Runs it here if the worker has not started it, else spins (then
  // yields, if the worker was preempted mid-job) until it is done.
  void wait();
  // Jobs the caller ran itself (the worker had not started them), since construction. A bench
  // diagnostic only (bench_stream's worker share); the library does not read it.
  uint64_t taken_back() const { return taken_back_; }

 private:
  void loop();
  // The job counters on their own cache lines: each is written by one side only.
  alignas(64) std::atomic<uint32_t> posted_{0};
  alignas(64) std::atomic<uint32_t> claimed_{0};  // jobs started (by either side)
  alignas(64) std::atomic<uint32_t> done_{0};
  alignas(64) std::atomic<bool> sleeping_{false};
  void (*fn_)(void*) = nullptr;  // nullptr: stop
  void* arg_ = nullptr;
  std::exception_ptr error_;
  uint64_t taken_back_ = 0;  // the caller's own
  std::thread thread_;  // last: started once everything above exists
};

}  // namespace transgesture
