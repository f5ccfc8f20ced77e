// The load client of transgesture-serve-bench: N WebSocket sessions on one thread and one epoll.
#pragma once
#include <algorithm>
#include <chrono>
#include <cstdint>
#include <queue>
#include <sys/socket.h>
#include <string>
#include <utility>
#include <vector>

#include "ws_wire.hpp"

namespace serve_bench {

using Clock = std::chrono::steady_clock;

struct Config {
  std::string host = "127.0.0.1", wav, token;
  int port = 8080, sessions = 100, lookahead = 0, chunk_ms = 20;
  double seconds = 10, fps = 30, ramp = 2;
  int feature_lookahead = 200;  // samples past a frame's centre its features need (16 kHz)
};

// The messages every session sends, masked once: chunk j starts at sample j * per of the looped
// WAV, so full chunks repeat with a period; the last chunk is sent together with the end message.
struct Messages {
  size_t per = 0, total = 0, chunks = 0, period = 0;
  std::vector<std::string> full;  // [period]
  std::string last;               // the last chunk's frame + {"type":"end"}

  Messages(const Config& c, const std::vector<int16_t>& pcm);
  const std::string& chunk(size_t j) const { return j + 1 == chunks ? last : full[j % period]; }
  // When chunk j is due, from the session's start: when its last sample is due in real time.
  Clock::duration due(size_t j) const {
    return std::chrono::microseconds(int64_t(1e6 * double(std::min(total, (j + 1) * per)) / 16000));
  }
};

struct Session {
  enum State { kConnecting, kUpgrading, kStreaming, kClosing } state = kConnecting;
  int fd = -1;
  uint32_t events = 0;  // what epoll watches
  double offset = 0;    // start after the upgrade, seconds
  Clock::time_point t0;
  size_t next = 0;                          // next chunk to send
  std::vector<Clock::time_point> sent_at;   // per chunk sent
  std::string out;                          // bytes the socket has not taken yet
  std::vector<uint8_t> pend;                // an incomplete frame (or response head), for the next read
  uint8_t msg_op = 0, head[4] = {};         // the message being received: its first 4 bytes
  size_t head_n = 0;
  std::string text;
  long frames = 0, done_frames = -1;
  bool ended = false, stalled = false;
};

class Client {
 public:
  Client(const Config& c, const Messages& m) : c_(c), m_(m), ss_(size_t(c.sessions)), buf_(256 * 1024) {}
  void Run();
  std::vector<double> delays_ms;
  long received = 0, failed = 0, lost = 0, no_done = 0, out_of_order = 0;

 private:
  using Due = std::pair<Clock::time_point, int>;
  void connect_one(int i, const sockaddr_storage& addr, socklen_t len);
  void on_writable(int i);
  void on_readable(int i, Clock::time_point now);
  size_t parse_frames(int i, const uint8_t* p, size_t n, Clock::time_point now);
  void on_control(int i, const ws::Header& h, const uint8_t* p);
  void on_message(int i, Clock::time_point now);
  void on_frame(Session& s, uint32_t k, Clock::time_point now);
  void send_due();
  bool transmit(int i, const char* p, size_t n);
  void watch(int i, uint32_t events);
  void end(int i, const std::string& error);

  const Config& c_;
  const Messages& m_;
  std::vector<Session> ss_;
  std::vector<uint8_t> buf_;
  std::priority_queue<Due, std::vector<Due>, std::greater<Due>> due_;
  int ep_ = -1, open_ = 0;
  bool noted_ = false;
};

}  // namespace serve_bench
