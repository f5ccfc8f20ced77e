// transgesture-serve-bench: N concurrent WebSocket sessions against a running `serve`, each
// sending speech at real-time pace (20 ms messages unless --chunk-ms) for D seconds, then
// end. Per frame it measures the delay from the moment the audio the frame needs was sent (its
// MFCC window and smoothing look-ahead included) to the frame's arrival, i.e. what the server
// adds; prints one JSON line: sessions, frames expected/received/lost, delay p50/p99/max in ms.
//
// It shares the machine with the server, so it is built to cost little CPU per frame: one
// thread, one level-triggered epoll over non-blocking sockets, one pacing queue for all
// sessions (no timer per session), the masked audio frames made once (every session sends the
// same audio), one recv of up to 256 KiB per readable socket parsing every complete frame.
// A pass runs every 1 ms, so an arrival is timed up to ~1 ms late (counted in its delay).
// bench/serve/awkward_server.py checks the WebSocket side against an awkward server.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <sys/resource.h>
#include <vector>

#include <CLI/CLI.hpp>

#include "load_client.hpp"
#include "transgesture/audio.hpp"

using namespace serve_bench;

namespace {

double pct(std::vector<double>& v, double p) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, size_t(p * double(v.size())))];
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app("N real-time WebSocket sessions against `transgesture serve`; prints one JSON line");
  Config c;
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
  rlimit fds{};
  getrlimit(RLIMIT_NOFILE, &fds);
  fds.rlim_cur = fds.rlim_max;  // one socket per session
  setrlimit(RLIMIT_NOFILE, &fds);
  std::vector<int16_t> pcm;
  std::unique_ptr<Messages> m;
  try {
    const transgesture::Audio a = transgesture::read_audio(c.wav);
    if (a.sample_rate != 16000) throw std::runtime_error("--wav must be 16 kHz");
    if (a.samples.empty()) throw std::runtime_error("--wav has no samples");
    for (float x : a.samples) pcm.push_back(int16_t(std::clamp(std::lround(x * 32768.0), -32768L, 32767L)));
    m = std::make_unique<Messages>(c, pcm);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "serve-bench: %s\n", e.what());
    return 1;
  }
  const auto t0 = Clock::now();
  auto cl = std::make_unique<Client>(c, *m);
  try {
    cl->Run();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "serve-bench: %s\n", e.what());
    return 1;
  }
  const double wall = std::chrono::duration<double>(Clock::now() - t0).count();
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);  // this client's own share of the machine
  const double cpu = double(ru.ru_utime.tv_sec + ru.ru_stime.tv_sec) + 1e-6 * double(ru.ru_utime.tv_usec + ru.ru_stime.tv_usec);
  auto& d = cl->delays_ms;
  // Lost: frames the done message counts that never arrived, plus sessions without done.
  std::printf(
      "{\"sessions\": %d, \"failed_sessions\": %ld, \"sessions_without_done\": %ld, \"frames_received\": %ld, "
      "\"frames_lost\": %ld, \"out_of_order\": %ld, \"delay_ms_p50\": %.2f, \"delay_ms_p99\": %.2f, "
      "\"delay_ms_max\": %.2f, \"wall_seconds\": %.1f, \"client_cpu_seconds\": %.2f}\n",
      c.sessions, cl->failed, cl->no_done, cl->received, cl->lost, cl->out_of_order, pct(d, 0.5), pct(d, 0.99),
      d.empty() ? 0.0 : *std::max_element(d.begin(), d.end()), wall, cpu);
  return cl->failed || cl->no_done || cl->lost || cl->out_of_order ? 3 : 0;
}
