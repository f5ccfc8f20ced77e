// Compute threads: each owns a set of sessions and, whenever one of them has new input (or
// every 100 ms), takes their audio, advances them all with batched Generator::Step calls and
// queues the frames. It never touches a socket; the I/O side never waits for it.
#include "server/compute.hpp"

#include <algorithm>

#include "transgesture/error.hpp"

namespace transgesture::server {

using Clock = std::chrono::steady_clock;

namespace {
constexpr int kStepsPerRound = 16;     // then the others get their turn (fast uploaders)
constexpr int64_t kMaxPendingSteps = 32;  // feature frames a session may have waiting
// Under load a round waits for input to gather, so that each step batches many sessions
// (a batch of 100 costs a fraction per session of a batch of 2): this long per session the
// thread owns, at most a third of a frame. A lone session is stepped at once.
constexpr auto kPacePerSession = std::chrono::microseconds(25);
constexpr auto kMaxPace = std::chrono::milliseconds(10);
}  // namespace

void SessionCore::Push(OutMsg m) {
  bool kick = false;
  {
    std::lock_guard<std::mutex> lock(mu);
    outbox.push_back(std::move(m));
    kick = !writer_active;
    writer_active = true;
  }
  if (kick) KickWriter();
}

void SessionCore::Fail(uint16_t code, const std::string& reason) {
  bool kick = false;
  {
    std::lock_guard<std::mutex> lock(mu);
    dead = true;
    outbox.clear();
    OutMsg m;
    m.close_code = code;
    m.close_reason = reason;
    outbox.push_back(std::move(m));
    kick = !writer_active;
    writer_active = true;
  }
  if (kick) KickWriter();
}

struct ComputePool::Worker {
  Worker(const Generator& gen, int batch) : batch(gen, batch), frame(size_t(gen.NumChannels())) {}
  std::thread thread;
  std::mutex mu;
  std::condition_variable cv;
  bool wake = false, stop = false;
  std::vector<std::shared_ptr<SessionCore>> incoming;
  std::atomic<int> load{0};
  StepBatch batch;
  std::vector<Stream*> ptrs;
  std::vector<SessionCore*> stepping;
  std::vector<double> frame;
  std::string text;
};

ComputePool::ComputePool(const Generator& gen, const ServerOptions& o, Stats& stats)
    : gen_(gen), opt_(o), stats_(stats), fmt_(gen) {
  const int n = std::max(1, o.threads);
  for (int i = 0; i < n; ++i) workers_.push_back(std::make_unique<Worker>(gen, o.batch));
  for (auto& w : workers_) w->thread = std::thread([this, p = w.get()] { run(*p); });
}

ComputePool::~ComputePool() { Stop(); }

void ComputePool::Stop() {
  for (auto& w : workers_) {
    {
      std::lock_guard<std::mutex> lock(w->mu);
      w->stop = true;
    }
    w->cv.notify_one();
  }
  for (auto& w : workers_)
    if (w->thread.joinable()) w->thread.join();
}

void ComputePool::Add(std::shared_ptr<SessionCore> s) {
  size_t best = 0;
  for (size_t i = 1; i < workers_.size(); ++i)
    if (workers_[i]->load < workers_[best]->load) best = i;
  Worker& w = *workers_[best];
  ++w.load;
  s->worker = int(best);
  {
    std::lock_guard<std::mutex> lock(w.mu);
    w.incoming.push_back(std::move(s));
    w.wake = true;
  }
  w.cv.notify_one();
}

void ComputePool::Wake(SessionCore* s) {
  const int i = s->worker;
  if (i < 0) return;
  Worker& w = *workers_[size_t(i)];
  {
    std::lock_guard<std::mutex> lock(w.mu);
    if (w.wake) return;
    w.wake = true;
  }
  w.cv.notify_one();
}

void ComputePool::Drain() {
  draining_ = true;
  for (auto& w : workers_) {
    {
      std::lock_guard<std::mutex> lock(w->mu);
      w->wake = true;
    }
    w->cv.notify_one();
  }
}

void ComputePool::run(Worker& w) {
  std::vector<std::shared_ptr<SessionCore>> sessions;
  for (;;) {
    {
      std::unique_lock<std::mutex> lock(w.mu);
      w.cv.wait_for(lock, std::chrono::milliseconds(100), [&] { return w.wake || w.stop; });
      if (w.stop) return;
      w.wake = false;
      for (auto& s : w.incoming) sessions.push_back(std::move(s));
      w.incoming.clear();
    }
    const auto start = Clock::now();
    if (round(w, sessions)) {
      std::lock_guard<std::mutex> lock(w.mu);
      w.wake = true;
    }
    std::this_thread::sleep_until(start + std::min<Clock::duration>(kMaxPace, kPacePerSession * sessions.size()));
  }
}

// One pass over the thread's sessions; true when some still have steps waiting.
bool ComputePool::round(Worker& w, std::vector<std::shared_ptr<SessionCore>>& sessions) {
  const auto now = Clock::now();
  const bool draining = draining_;
  w.ptrs.clear();
  w.stepping.clear();
  for (auto& sp : sessions) {
    SessionCore& s = *sp;
    bool resume = false, full = false, take = s.stream.PendingSteps() < kMaxPendingSteps;
    {
      std::lock_guard<std::mutex> lock(s.mu);
      if (s.dead) continue;
      if (draining) s.input_end = true;
      full = s.outbox.size() >= size_t(opt_.max_buffered_frames);
      if (take && !full) {
        s.work.swap(s.inbox);
        resume = s.read_paused;
        s.read_paused = false;
      }
    }
    if (resume) s.ResumeRead();
    if (full) {
      if (!s.blocked) s.blocked = true, s.blocked_since = now;
      if (std::chrono::duration<double>(now - s.blocked_since).count() > opt_.slow_timeout) {
        ++stats_.slow_closes_total;
        s.Fail(4000, "client too slow: frames not read");
      }
      continue;
    }
    s.blocked = false;
    try {
      if (!s.work.empty()) s.stream.AcceptWaveform(s.rate, s.work.data(), s.work.size());
      s.work.clear();
      bool end = false;
      {
        std::lock_guard<std::mutex> lock(s.mu);
        end = s.input_end && s.inbox.empty();
      }
      if (end && !s.finished_input) s.stream.InputFinished(), s.finished_input = true;
    } catch (const std::exception& e) {
      s.Fail(1011, std::string("audio: ") + e.what());
      continue;
    }
    w.ptrs.push_back(&s.stream);
    w.stepping.push_back(&s);
  }
  int iterations = 0;
  while (iterations < kStepsPerRound) {
    const int n = gen_.Step(w.ptrs, w.batch);
    if (n == 0) break;
    ++iterations;
    ++stats_.steps_total;
    stats_.stream_steps_total += n;
  }
  bool more = iterations == kStepsPerRound;
  for (SessionCore* s : w.stepping) {
    emit(w, *s);
    if (s->stream.PendingSteps() > 0) more = true;
  }
  // Drop sessions that are over (their I/O side holds its own reference until it closes).
  const auto over = [&](const std::shared_ptr<SessionCore>& s) {
    std::lock_guard<std::mutex> lock(s->mu);
    return s->dead;
  };
  const auto before = sessions.size();
  sessions.erase(std::remove_if(sessions.begin(), sessions.end(), over), sessions.end());
  w.load -= int(before - sessions.size());
  return more;
}

// The frame to the session's VMC target: a UDP send that never waits (a full socket buffer
// drops the bundle, as UDP may), so compute never waits on the network.
void ComputePool::send_vmc(SessionCore& s, int64_t k, const double* frame) {
  bool sent = false;
  try {
    sent = s.vmc->Send(frame, double(k) / gen_.FrameRate());
  } catch (const std::exception&) {  // the pose cannot be read: no more VMC for this session
    s.vmc.reset();
  }
  ++(sent ? stats_.vmc_bundles_total : stats_.vmc_dropped_total);
}

// Queues the session's ready frames (and done, at the end).
void ComputePool::emit(Worker& w, SessionCore& s) {
  while (s.stream.GetFrames(1, w.frame.data())) {
    OutMsg m;
    m.frame = true;
    m.binary = s.f32;
    const int64_t k = s.stream.NextFrame() - 1;
    if (s.f32) fmt_.F32(k, w.frame.data(), m.data);
    else fmt_.Json(k, w.frame.data(), m.data);
    ++stats_.frames_generated_total;
    s.Push(std::move(m));
    if (s.vmc) send_vmc(s, k, w.frame.data());
  }
  if (!s.stream.Done()) return;
  OutMsg done;
  done.data = "{\"type\":\"done\",\"frames\":" + std::to_string(s.stream.NextFrame()) + "}";
  done.close_code = draining_ ? 1001 : 1000;
  done.close_reason = draining_ ? "server shutting down" : "done";
  {
    std::lock_guard<std::mutex> lock(s.mu);
    s.dead = true;  // for compute: nothing more to do
  }
  s.Push(std::move(done));
}

}  // namespace transgesture::server
