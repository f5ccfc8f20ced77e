// The compute side: sessions' shared state (SessionCore, what I/O and compute exchange under
// its mutex) and the fixed pool of compute threads that advance them in batched steps.
#pragma once
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "retarget/vmc.hpp"
#include "server/frame_format.hpp"
#include "server/server.hpp"
#include "transgesture/transgesture.hpp"

namespace transgesture::server {

struct Stats {
  std::atomic<int64_t> sessions_active{0}, sessions_total{0}, sessions_rejected_total{0};
  std::atomic<int64_t> frames_sent_total{0}, frames_generated_total{0}, bytes_sent_total{0};
  std::atomic<int64_t> slow_closes_total{0}, protocol_errors_total{0}, generate_requests_total{0};
  std::atomic<int64_t> http_requests_total{0}, steps_total{0}, stream_steps_total{0};
  std::atomic<int64_t> vmc_sessions_total{0}, vmc_refused_total{0}, vmc_bundles_total{0}, vmc_dropped_total{0};
};

// One outgoing WebSocket message; close_code != 0: close with it after this message (or
// instead of one, when data is empty and !frame).
struct OutMsg {
  std::string data;
  bool binary = false, frame = false;
  uint16_t close_code = 0;
  std::string close_reason;
};

// A session as compute sees it. The I/O side (ws_session.cpp) implements the two kicks.
struct SessionCore {
  SessionCore(const Generator& gen, const StreamOptions& so, int rate, bool f32)
      : stream(gen.CreateStream(so)), rate(rate), f32(f32) {}
  virtual ~SessionCore() = default;
  virtual void KickWriter() = 0;  // the outbox has something: write it (posts to the strand)
  virtual void ResumeRead() = 0;  // the inbox drained: read the socket again

  // Guarded by mu (held briefly by both sides).
  std::mutex mu;
  std::vector<float> inbox;      // samples at `rate`
  bool input_end = false;        // {"type":"end"} (or the server drains)
  bool dead = false;             // the socket is gone or closing: compute drops the session
  bool read_paused = false;      // I/O stopped reading until compute takes the inbox
  bool writer_active = false;    // a write chain is running on the strand
  std::deque<OutMsg> outbox;
  std::atomic<int> worker{-1};   // the compute thread that owns it (set by Add)

  // Compute thread only.
  Stream stream;
  const int rate;
  const bool f32;
  bool finished_input = false, blocked = false;
  std::chrono::steady_clock::time_point blocked_since{};
  std::vector<float> work;
  std::unique_ptr<VmcSender> vmc;  // non-blocking; each frame also goes there (or null)

  // Queues `m` (under mu) and kicks the writer when no write chain runs.
  void Push(OutMsg m);
  // Replaces whatever waits with a close (the session is over for compute).
  void Fail(uint16_t code, const std::string& reason);
};

class ComputePool {
 public:
  ComputePool(const Generator& gen, const ServerOptions& o, Stats& stats);
  ~ComputePool();
  void Add(std::shared_ptr<SessionCore> s);  // to the least loaded thread
  void Wake(SessionCore* s);                 // new input for s (any thread may call)
  void Drain();                              // every session: input ends now
  void Stop();                               // threads exit (after Drain, once idle)

 private:
  struct Worker;
  void run(Worker& w);
  bool round(Worker& w, std::vector<std::shared_ptr<SessionCore>>& sessions);
  void emit(Worker& w, SessionCore& s);
  void send_vmc(SessionCore& s, int64_t k, const double* frame);
  const Generator& gen_;
  ServerOptions opt_;
  Stats& stats_;
  FrameFormatter fmt_;
  std::vector<std::unique_ptr<Worker>> workers_;
  std::atomic<bool> draining_{false};
};

}  // namespace transgesture::server
