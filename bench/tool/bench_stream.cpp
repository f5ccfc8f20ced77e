// `transgesture-bench stream [--json] [--quant fp32|fp16|int16|int8]`: per-frame compute of one
// stream on one and on two threads (network + smoothing + Euler, MFCC separately), generate on a 60 s clip end to end
// (read WAV, write BVH) and the number of concurrent real-time streams with batched steps on
// `--threads` threads. Compare with tests/reference/bench_torch_stream.py.
#include <time.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "infer/impl.hpp"
#include "motion/genea.hpp"
#include "motion/skeleton.hpp"
#include "nn/nn.hpp"
#include "registry.hpp"
#include "transgesture/error.hpp"
#include "transgesture/transgesture.hpp"
#include "util/cpu.hpp"
#include "util/parallel.hpp"
#include "util/spin_worker.hpp"

namespace {

using namespace transgesture;
using Clock = std::chrono::steady_clock;
namespace fs = std::filesystem;

struct Options {
  bool json = false;
  std::string quant = "fp32";
  int hidden = 256, threads = 2, frames = 1000, max_streams = 4000;
  bool skip_streams = false;
};

double cpu_us(clockid_t clock) {
  timespec ts;
  clock_gettime(clock, &ts);
  return 1e6 * double(ts.tv_sec) + 1e-3 * double(ts.tv_nsec);
}

double secs(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

ModelBundle random_model(int hidden) {
  ModelConfig c;
  c.hidden = hidden;
  return untrained_model(c, 1);
}

// Speech-like signal: harmonics of a wandering pitch under a syllable envelope, plus noise.
Audio speech(double seconds) {
  Audio a;
  a.sample_rate = 16000;
  std::mt19937 rng(1);
  std::normal_distribution<float> nd(0.f, 0.01f);
  double phase = 0;
  for (size_t i = 0; i < size_t(seconds * 16000); ++i) {
    const double t = i / 16000.0, f0 = 130 + 30 * std::sin(2 * M_PI * 0.3 * t);
    phase += 2 * M_PI * f0 / 16000;
    double v = 0;
    for (int h = 1; h <= 6; ++h) v += std::sin(h * phase) / h;
    a.samples.push_back(float(0.25 * std::max(0.0, std::sin(2 * M_PI * 2.5 * t)) * v) + nd(rng));
  }
  return a;
}

double pct(std::vector<double> v, double p) {
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, size_t(p * v.size()))];
}

// The fp32 floor: plain OpenBLAS products (m = 1) over matrices of the model's shapes.
double blas_floor_us(int hidden, int frames) {
  nn::set_blas_threads(1);
  const int H = hidden;
  std::vector<std::pair<int, int>> shapes{{H, 13}, {H, 54}, {54, H}, {H, H}, {H, H}};
  for (int k = 0; k < 8; ++k) shapes.push_back({3 * H, H});
  std::vector<std::vector<float>> w;
  for (auto [o, i] : shapes) w.emplace_back(size_t(o) * i, 0.01f);
  std::vector<float> x(3 * H, 0.5f), y(3 * H);
  std::vector<double> us;
  for (int f = 0; f < frames; ++f) {
    const auto t0 = Clock::now();
    for (size_t k = 0; k < shapes.size(); ++k)
      nn::gemm<float>(false, true, 1, shapes[k].first, shapes[k].second, 1.f, x.data(), shapes[k].second,
                      w[k].data(), shapes[k].second, 0.f, y.data(), shapes[k].first);
    us.push_back(1e6 * secs(t0));
  }
  std::sort(us.begin(), us.end());
  return us[us.size() / 2];
}

// The machine's floor for one frame: one plain matrix-vector product (our kernel, no gates,
// no LayerNorm, no dependencies between layers) over as many weight bytes as the model's,
// in its precision, on `threads` threads (1 or 2; two take half the rows each, handed off
// as the two-thread stream does: SpinWorker, no system call per frame). Median µs/product.
double matvec_floor_us(const Generator& gen, Precision p, int threads, int frames) {
  const int in = 256;
  const int bytes_per = p == Precision::fp32 ? 4 : p == Precision::int8 ? 1 : 2;
  const int rows = int(gen.WeightBytes() / size_t(in * bytes_per)) / 16 * 16;
  std::vector<float> w(size_t(rows) * in), bias(rows, 0.f), x(in, 0.5f), y(rows);
  for (size_t i = 0; i < w.size(); ++i) w[i] = float(int(i % 61) - 30) / 300.f;
  const int half = rows / 2;
  struct Part {
    detail::PackedLinear l;
    const float* x;
    float* y;
    std::vector<float> scratch;
    void apply() { l.apply(1, x, l.in, y, l.out, scratch.data()); }
  };
  std::vector<Part> parts;
  if (threads == 1) parts.push_back({{w.data(), bias.data(), rows, in, p}, x.data(), y.data(), std::vector<float>(4 * in)});
  else
    for (int h = 0; h < 2; ++h)
      parts.push_back({{w.data() + size_t(h) * half * in, bias.data(), half, in, p}, x.data(), y.data() + h * half,
                       std::vector<float>(4 * in)});
  std::unique_ptr<SpinWorker> helper;
  if (threads == 2) helper = std::make_unique<SpinWorker>();
  std::vector<double> us;
  for (int f = 0; f < frames; ++f) {
    const auto t0 = Clock::now();
    if (helper) helper->post([](void* q) { static_cast<Part*>(q)->apply(); }, &parts[1]);
    parts[0].apply();
    if (helper) helper->wait();
    us.push_back(1e6 * secs(t0));
  }
  return pct(us, 0.5);
}

struct FrameTimes {
  double median, p99, thread_cpu, process_cpu;  // µs per frame (CPU: medians)
  double worker_share;  // 2 threads: fraction of encoder steps the worker ran (else 0)
};

// One stream stepped frame by frame through its own path (Stream::Decode's: on 1 or 2
// threads), each step timed: wall, the caller's thread CPU, the process CPU (with a worker).
// rows: one thread plus a RowSplit (every product shared by rows with a worker: the alternative to
// the encoder thread, slower for one stream).
FrameTimes time_frames(const Options& o, const Generator& gen, const Audio& a, int threads, double* mfcc_us,
                       bool rows = false) {
  Stream s = gen.CreateStream(StreamOptions{-1, threads});
  const size_t n = std::min(a.samples.size(), size_t((o.frames + 20) / 30.0 * 16000));
  auto t0 = Clock::now();
  s.AcceptWaveform(16000, a.samples.data(), n);
  if (mfcc_us) *mfcc_us = 1e6 * secs(t0) / double(s.PendingSteps());
  const detail::GeneratorImpl& impl = detail::Access::impl(gen);
  detail::BatchBuffers& solo = detail::Access::solo(s);
  std::unique_ptr<detail::RowSplit> split;
  if (rows) solo.rows = (split = std::make_unique<detail::RowSplit>(impl.packed, 1)).get();
  Stream* p = &s;
  std::vector<double> us, cpu, pcpu, frame(gen.NumChannels());
  for (int k = 0; k < 20; ++k) detail::Access::step(impl, {&p, 1}, solo);  // warm-up
  while (s.GetFrames(1, frame.data())) {
  }
  while (s.PendingSteps() > 0 && int(us.size()) < o.frames) {
    t0 = Clock::now();
    const double c0 = cpu_us(CLOCK_THREAD_CPUTIME_ID), p0 = cpu_us(CLOCK_PROCESS_CPUTIME_ID);
    detail::Access::step(impl, {&p, 1}, solo);
    cpu.push_back(cpu_us(CLOCK_THREAD_CPUTIME_ID) - c0);
    pcpu.push_back(cpu_us(CLOCK_PROCESS_CPUTIME_ID) - p0);
    us.push_back(1e6 * secs(t0));
    while (s.GetFrames(1, frame.data())) {
    }
  }
  const double back = solo.enc_thread ? double(solo.enc_thread->worker.taken_back()) : 0;
  const double share = solo.enc_thread ? 1.0 - back / double(us.size() + 20) : 0;
  return {pct(us, 0.5), pct(us, 0.99), pct(cpu, 0.5), pct(pcpu, 0.5), share};
}

void per_frame(const Options& o, const Generator& gen, const Audio& a) {
  double mfcc_us = 0;
  const FrameTimes t1 = time_frames(o, gen, a, 1, &mfcc_us), t2 = time_frames(o, gen, a, 2, nullptr);
  const FrameTimes tr = time_frames(o, gen, a, 1, nullptr, true);
  const double floor = blas_floor_us(o.hidden, 300);
  const Precision prec = parse_precision(o.quant);
  const double mv1 = matvec_floor_us(gen, prec, 1, 1000), mv2 = matvec_floor_us(gen, prec, 2, 1000);
  if (o.json) {
    std::printf("{\"bench\": \"blas_floor\", \"us_per_frame_median\": %.2f}\n", floor);
    std::printf("{\"bench\": \"matvec_floor\", \"quant\": \"%s\", \"us_1_thread\": %.2f, \"us_2_threads\": %.2f}\n",
                o.quant.c_str(), mv1, mv2);
    int threads = 1;
    for (const FrameTimes& t : {t1, t2})
      std::printf("{\"bench\": \"stream\", \"quant\": \"%s\", \"threads\": %d, \"us_per_frame_median\": %.2f, "
                  "\"us_per_frame_p99\": %.2f, \"cpu_us_per_frame_median\": %.2f, \"process_cpu_us_per_frame_median\": %.2f, "
                  "\"worker_share\": %.3f, \"mfcc_us_per_frame\": %.2f, \"weight_bytes\": %zu}\n",
                  o.quant.c_str(), threads++, t.median, t.p99, t.thread_cpu, t.process_cpu, t.worker_share, mfcc_us,
                  gen.WeightBytes());
    std::printf("{\"bench\": \"stream_rows\", \"quant\": \"%s\", \"threads\": 2, \"us_per_frame_median\": %.2f, "
                "\"cpu_us_per_frame_median\": %.2f, \"process_cpu_us_per_frame_median\": %.2f}\n",
                o.quant.c_str(), tr.median, tr.thread_cpu, tr.process_cpu);
  } else {
    std::printf("blas_floor: %.1f us/frame (plain OpenBLAS fp32 products over the same weights)\n", floor);
    std::printf("matvec_floor (%s): %.1f us on 1 thread, %.1f on 2 (one matrix-vector product over the same weight bytes)\n",
                o.quant.c_str(), mv1, mv2);
    int threads = 1;
    for (const FrameTimes& t : {t1, t2})
      std::printf("stream (%s, %d thread%s): %.1f us/frame median, %.1f p99 (network + smoothing + Euler, one stream); "
                  "CPU time per frame %.1f us this thread, %.1f us the process; worker ran %.0f%% of encoder steps\n",
                  o.quant.c_str(), threads, threads > 1 ? "s" : "", t.median, t.p99, t.thread_cpu, t.process_cpu,
                  100 * t.worker_share), ++threads;
    std::printf("stream (%s, 2 threads) / matvec_floor on 2 threads: %.2fx\n", o.quant.c_str(), t2.median / mv2);
    std::printf("stream (%s, 2 threads, every product shared by rows): %.1f us/frame median; CPU %.1f us this thread, "
                "%.1f us the process\n", o.quant.c_str(), tr.median, tr.thread_cpu, tr.process_cpu);
    std::printf("MFCC %.1f us/frame; weights %.2f MB\n", mfcc_us, gen.WeightBytes() / 1e6);
  }
  std::fflush(stdout);
}

void generate_60s(const Options& o, const Generator& gen, const Audio& a) {
  const fs::path d = fs::temp_directory_path() / ("tg_bench_stream_" + std::to_string(::getpid()));
  fs::create_directories(d);
  write_wav(d / "in.wav", a);
  generate_file(gen, d / "in.wav", d / "out.bvh");  // warm the page cache
  const auto t0 = Clock::now();
  const int frames = generate_file(gen, d / "in.wav", d / "out.bvh");
  const double s = secs(t0);
  fs::remove_all(d);
  // In memory: generate (encoder batched over the clip) against the same clip stepped frame
  // by frame through a Stream (the live path).
  auto t1 = Clock::now();
  const Generated g = generate(gen, a);
  const double batched = secs(t1);
  t1 = Clock::now();
  const Generated g2 = generate(gen, a, "bench", StreamOptions{-1, 2});  // the encoder a batch ahead on a worker
  const double two = secs(t1);
  t1 = Clock::now();
  Stream st = gen.CreateStream();
  st.AcceptWaveform(16000, a.samples.data(), a.samples.size());
  st.InputFinished();
  st.Decode();
  const double stepped = secs(t1);
  if (o.json)
    std::printf("{\"bench\": \"generate_60s\", \"quant\": \"%s\", \"seconds\": %.4f, \"frames\": %d, "
                "\"in_memory_seconds\": %.4f, \"two_threads_seconds\": %.4f, \"stepped_seconds\": %.4f}\n",
                o.quant.c_str(), s, frames, batched, two, stepped);
  else
    std::printf("generate_60s (%s): %.3f s for %d frames (read WAV, MFCC, network, smoothing, write BVH); real-time factor %.4f\n"
                "  in memory: %.3f s batched encoder (%.3f s on two threads), %.3f s stepped frame by frame "
                "(%.2fx, %.2fx)\n",
                o.quant.c_str(), s, frames, s / 60.0, batched, two, stepped, stepped / batched, stepped / two);
  if (g.raw != g2.raw) fail("generate_60s", "two threads gave other frames than one");
  std::fflush(stdout);
}

// Seconds of wall time to run `ticks` frames of audio through n streams on o.threads threads.
double run_streams(const Options& o, const Generator& gen, const Audio& a, int n, int ticks) {
  const int T = std::min(o.threads, n);
  double wall = 0;
  std::vector<double> walls(T, 0);
  // T long jobs on T threads: each thread takes one, so they run side by side.
  parallel_for(size_t(T), T, [&](size_t ti) {
    const int t = int(ti);
    const int mine = n / T + (t < n % T);
    std::vector<Stream> ss;
    for (int i = 0; i < mine; ++i) ss.push_back(gen.CreateStream());
    std::vector<Stream*> ptrs;
    for (auto& s : ss) ptrs.push_back(&s);
    StepBatch ws(gen, std::max(1, mine));
    std::vector<double> frame(gen.NumChannels());
    const size_t hop = 16000 / 30;
    auto tick = [&](int k) {
      const size_t off = (size_t(k) * hop) % (a.samples.size() - hop);
      for (auto& s : ss) s.AcceptWaveform(16000, a.samples.data() + off, hop);
      gen.Step(ptrs, ws);
      for (auto& s : ss)
        while (s.GetFrames(1, frame.data())) {
        }
    };
    for (int k = 0; k < 15; ++k) tick(k);  // warm-up: past the first smoothing window
    const auto s0 = Clock::now();
    for (int k = 15; k < 15 + ticks; ++k) tick(k);
    walls[t] = secs(s0);
  });
  for (double w : walls) wall = std::max(wall, w);
  return wall;
}

void max_streams(const Options& o, const Generator& gen, const Audio& a) {
  const int ticks = 30;  // one second of audio
  auto realtime = [&](int n) { return run_streams(o, gen, a, n, ticks) <= ticks / 30.0; };
  int lo = 0, hi = 16;
  while (hi <= o.max_streams && realtime(hi)) lo = hi, hi *= 2;
  hi = std::min(hi, o.max_streams + 1);
  while (hi - lo > std::max(4, lo / 50)) {
    const int mid = (lo + hi) / 2;
    (realtime(mid) ? lo : hi) = mid;
  }
  if (o.json)
    std::printf("{\"bench\": \"streams\", \"quant\": \"%s\", \"max_realtime\": %d, \"threads\": %d}\n", o.quant.c_str(), lo, o.threads);
  else
    std::printf("streams (%s): %d concurrent real-time streams on %d threads (batched steps, MFCC included)\n",
                o.quant.c_str(), lo, o.threads);
  std::fflush(stdout);
}

transgesture::bench::Register reg([](CLI::App& app) {
  auto* c = app.add_subcommand("stream", "Streaming: per-frame compute, generate 60 s, concurrent real-time streams");
  auto o = std::make_shared<Options>();
  c->add_flag("--json", o->json, "One JSON line per figure");
  c->add_option("--quant", o->quant, "Weight storage: fp32 | fp16 | int16 | int8");
  c->add_option("--hidden", o->hidden, "Hidden size of the random model");
  c->add_option("--threads", o->threads, "Threads for the concurrent-streams figure");
  c->add_option("--frames", o->frames, "Frames timed for the per-frame figure");
  c->add_option("--max-streams", o->max_streams, "Upper bound of the stream search");
  c->add_flag("--skip-streams", o->skip_streams, "Skip the concurrent-streams search");
  c->callback([o] {
    GeneratorOptions go;
    go.precision = parse_precision(o->quant);
    const Generator gen = detail::Access::make(random_model(o->hidden), go);
    if (o->json)
      std::printf("{\"bench\": \"machine\", \"cpu\": \"%s\", \"simd\": \"%s\"}\n", cpu_model().c_str(),
                  simd_target().c_str());
    else
      std::printf("CPU %s, SIMD target %s\n", cpu_model().c_str(), simd_target().c_str());
    const Audio a = speech(60.0);
    per_frame(*o, gen, a);
    generate_60s(*o, gen, a);
    if (!o->skip_streams) max_streams(*o, gen, a);
  });
});

}  // namespace
