// transgesture-serve-bench: N concurrent WebSocket sessions against a running `serve`, each
// sending speech at real-time pace (20 ms messages unless --chunk-ms) for D seconds, then
// end. Per frame it measures the delay from the moment the audio the frame needs was sent (its
// MFCC window and smoothing look-ahead included) to the frame's arrival, i.e. what the server
// adds; prints one JSON line: sessions, frames expected/received/lost, delay p50/p99/max in ms.
#include <algorithm>
#include <utility>
#include <boost/asio.hpp>
#include <boost/beast.hpp>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <sys/resource.h>
#include <string>
#include <thread>
#include <vector>

#include <CLI/CLI.hpp>

#include "transgesture/audio.hpp"

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace websocket = beast::websocket;
using tcp = asio::ip::tcp;
using Clock = std::chrono::steady_clock;

namespace {

struct Config {
  std::string host = "127.0.0.1", wav, token;
  int port = 8080, sessions = 100, lookahead = 0, chunk_ms = 20;
  double seconds = 10, fps = 30, ramp = 2;
  int feature_lookahead = 200;  // samples past a frame's centre its features need (16 kHz)
};

struct Shared {
  Config cfg;
  std::vector<int16_t> pcm;  // 16 kHz
  std::vector<double> delays_ms;
  long expected = 0, received = 0, failed = 0, done = 0, lost = 0, no_done = 0, out_of_order = 0;
};

class Session : public std::enable_shared_from_this<Session> {
 public:
  Session(asio::io_context& ioc, Shared& sh, double start_offset)
      : sh_(sh), ws_(ioc), timer_(ws_.get_executor()), offset_(start_offset) {}  // one thread: no strand

  void Start() {
    auto& sock = beast::get_lowest_layer(ws_);
    sock.async_connect(tcp::endpoint(asio::ip::make_address(sh_.cfg.host), uint16_t(sh_.cfg.port)),
                       [self = shared_from_this()](beast::error_code ec) {
                         if (ec) return self->fail();
                         beast::get_lowest_layer(self->ws_).expires_never();
                         beast::get_lowest_layer(self->ws_).socket().set_option(tcp::no_delay(true));
                         std::string t = "/v1/stream?rate=16000&format=f32&lookahead=" + std::to_string(self->sh_.cfg.lookahead);
                         if (!self->sh_.cfg.token.empty()) t += "&token=" + self->sh_.cfg.token;
                         self->ws_.async_handshake(self->sh_.cfg.host, t, [self](beast::error_code e) {
                           if (e) return self->fail();
                           self->ws_.binary(true);
                           self->t0_ = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                                         std::chrono::duration<double>(self->offset_));
                           self->read();
                           self->tick();
                         });
                       });
  }

 private:
  void tick() {
    const size_t per = size_t(16 * sh_.cfg.chunk_ms);
    const size_t total = size_t(sh_.cfg.seconds * 16000);
    if (sent_ >= total) {
      ended_ = true;
      ws_.text(true);
      return ws_.async_write(asio::buffer(std::string_view(R"({"type":"end"})")),
                             [self = shared_from_this()](beast::error_code, size_t) {});
    }
    const size_t n = std::min(per, total - sent_);
    chunk_.resize(n);
    for (size_t i = 0; i < n; ++i) chunk_[i] = sh_.pcm[(sent_ + i) % sh_.pcm.size()];
    timer_.expires_at(t0_ + std::chrono::microseconds(int64_t(1e6 * double(sent_ + n) / 16000)));
    timer_.async_wait([self = shared_from_this(), n](beast::error_code ec) {
      if (ec) return;
      self->send_times_.push_back(Clock::now());
      self->ws_.binary(true);
      self->ws_.async_write(asio::buffer(self->chunk_.data(), n * 2), [self, n](beast::error_code e, size_t) {
        if (e) return self->fail();
        self->sent_ += n;
        self->tick();
      });
    });
  }

  void read() {
    ws_.async_read(buf_, [self = shared_from_this()](beast::error_code ec, size_t) {
      if (ec) return self->finish();
      if (self->ws_.got_binary() && self->buf_.size() >= 4) {
        uint32_t k;
        std::memcpy(&k, self->buf_.data().data(), 4);
        self->on_frame(k);
      } else if (!self->ws_.got_binary()) {
        const std::string t = beast::buffers_to_string(self->buf_.data());
        long n = -1;
        if (std::sscanf(t.c_str(), "{\"type\":\"done\",\"frames\":%ld}", &n) == 1) self->done_frames_ = n;
      }
      self->buf_.consume(self->buf_.size());
      self->read();
    });
  }

  // Frame k needs samples up to centre(k + K) + feature look-ahead; when was that one sent?
  void on_frame(uint32_t k) {
    if (long(k) != frames_) ++sh_.out_of_order;
    ++frames_;
    const auto& c = sh_.cfg;
    const long need = std::lround((k + c.lookahead) * 16000.0 / c.fps) + c.feature_lookahead;
    const size_t per = size_t(16 * c.chunk_ms);
    const size_t chunk = size_t(std::max(0L, need)) / per;
    if (chunk < send_times_.size() && !ended_before(chunk))
      sh_.delays_ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - send_times_[chunk]).count());
  }
  bool ended_before(size_t chunk) const { return chunk + 1 >= send_times_.size() && ended_; }

  void finish() {
    sh_.received += frames_;
    if (done_frames_ < 0) ++sh_.no_done;
    else sh_.lost += done_frames_ - frames_;
    ++sh_.done;
  }
  void fail() {
    ++sh_.failed;
    ++sh_.done;
  }

  Shared& sh_;
  websocket::stream<beast::tcp_stream> ws_;
  asio::steady_timer timer_;
  double offset_;
  Clock::time_point t0_;
  beast::flat_buffer buf_;
  std::vector<int16_t> chunk_;
  std::vector<Clock::time_point> send_times_;
  size_t sent_ = 0;
  long frames_ = 0, done_frames_ = -1;
  bool ended_ = false;
};

double pct(std::vector<double>& v, double p) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, size_t(p * double(v.size())))];
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app("N real-time WebSocket sessions against `transgesture serve`; prints one JSON line");
  Shared sh;
  auto& c = sh.cfg;
  app.add_option("--host", c.host);
  app.add_option("--port,-p", c.port)->required();
  app.add_option("--sessions,-n", c.sessions)->check(CLI::Range(1, 100000));
  app.add_option("--seconds", c.seconds, "Audio per session")->check(CLI::PositiveNumber);
  app.add_option("--lookahead", c.lookahead, "The sessions' smoothing look-ahead (frames)");
  app.add_option("--chunk-ms", c.chunk_ms, "Audio per message (ms)")->check(CLI::Range(1, 1000));
  app.add_option("--ramp", c.ramp, "Sessions start spread over this many seconds");
  app.add_option("--wav", c.wav, "Speech to send (16 kHz mono; looped)")->required();
  app.add_option("--token", c.token);
  CLI11_PARSE(app, argc, argv);
  try {
    const transgesture::Audio a = transgesture::read_audio(c.wav);
    if (a.sample_rate != 16000) throw std::runtime_error("--wav must be 16 kHz");
    for (float x : a.samples) sh.pcm.push_back(int16_t(std::clamp(std::lround(x * 32768.0), -32768L, 32767L)));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "serve-bench: %s\n", e.what());
    return 1;
  }
  asio::io_context ioc(1);  // run by this thread only
  std::vector<std::shared_ptr<Session>> all;
  for (int i = 0; i < c.sessions; ++i) {
    all.push_back(std::make_shared<Session>(ioc, sh, c.ramp * i / c.sessions + 0.5));
    all.back()->Start();
  }
  const auto t0 = Clock::now();
  ioc.run();
  const double wall = std::chrono::duration<double>(Clock::now() - t0).count();
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);  // this client's own share of the machine
  const double cpu = double(ru.ru_utime.tv_sec + ru.ru_stime.tv_sec) + 1e-6 * double(ru.ru_utime.tv_usec + ru.ru_stime.tv_usec);
  // Lost: frames the done message counts that never arrived, plus sessions without done.
  std::printf(
      "{\"sessions\": %d, \"failed_sessions\": %ld, \"sessions_without_done\": %ld, \"frames_received\": %ld, "
      "\"frames_lost\": %ld, \"out_of_order\": %ld, \"delay_ms_p50\": %.2f, \"delay_ms_p99\": %.2f, "
      "\"delay_ms_max\": %.2f, \"wall_seconds\": %.1f, \"client_cpu_seconds\": %.2f}\n",
      c.sessions, sh.failed, sh.no_done, sh.received, sh.lost, sh.out_of_order, pct(sh.delays_ms, 0.5),
      pct(sh.delays_ms, 0.99), sh.delays_ms.empty() ? 0.0 : *std::max_element(sh.delays_ms.begin(), sh.delays_ms.end()),
      wall, cpu);
  return sh.failed || sh.no_done || sh.lost || sh.out_of_order ? 3 : 0;
}
