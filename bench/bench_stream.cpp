// Streaming step micro-benchmarks: one network step (+ smoothing and Euler) for a batch of
// streams, per weight precision. Counter frames_per_s = stream-frames per second of CPU; a
// stream needs 30 of them per second of audio. BM_Layer: one 768x256 product (a GRU layer's
// wih) on a batch of streams, counter gmac_per_s (multiply-adds per second of CPU).
#include <benchmark/benchmark.h>

#include <cmath>
#include <vector>

#include "infer/impl.hpp"
#include "motion/genea.hpp"
#include "motion/skeleton.hpp"
#include "transgesture/transgesture.hpp"

namespace {
using namespace transgesture;

const Generator& generator(Precision p) {
  static std::vector<std::unique_ptr<Generator>> gens(4);
  auto& g = gens[int(p)];
  if (!g) {
    ModelBundle m = untrained_model(ModelConfig{}, 1);
    GeneratorOptions o;
    o.precision = p;
    g = std::make_unique<Generator>(detail::Access::make(std::move(m), o));
  }
  return *g;
}

// Streams preloaded with 60 s of audio features; each iteration steps all of them once.
void BM_Step(benchmark::State& state) {
  const Generator& gen = generator(Precision(state.range(0)));
  const int n = int(state.range(1));
  std::vector<float> audio(16000 * 60);
  for (size_t i = 0; i < audio.size(); ++i) audio[i] = 0.3f * std::sin(0.05f * float(i)) * std::sin(1e-3f * float(i));
  std::vector<Stream> streams;
  std::vector<Stream*> ptrs;
  for (int i = 0; i < n; ++i) streams.push_back(gen.CreateStream());
  for (auto& s : streams) ptrs.push_back(&s), s.AcceptWaveform(16000, audio.data(), audio.size());
  StepBatch ws(gen, n);
  std::vector<double> frame(gen.NumChannels());
  for (auto _ : state) {
    if (streams[0].PendingSteps() == 0) {
      state.PauseTiming();
      for (auto& s : streams) s.Reset(), s.AcceptWaveform(16000, audio.data(), audio.size());
      state.ResumeTiming();
    }
    gen.Step(ptrs, ws);
    for (auto& s : streams)
      while (s.GetFrames(1, frame.data())) {
      }
  }
  state.counters["frames_per_s"] = benchmark::Counter(double(n) * double(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_Step)
    ->ArgNames({"precision", "streams"})
    ->ArgsProduct({{int(Precision::fp32), int(Precision::fp16), int(Precision::int16), int(Precision::int8)},
                   {1, 32, 128, 256}})
    ->Unit(benchmark::kMicrosecond);

void BM_Layer(benchmark::State& state) {
  const int out = 768, in = 256, n = int(state.range(1));
  std::vector<float> w(size_t(out) * in), bias(out, 0.1f), x(size_t(n) * in), y(size_t(n) * out);  // [out, in], [n, in], [n, out]
  for (size_t i = 0; i < w.size(); ++i) w[i] = float(int(i % 61) - 30) / 300.f;
  for (size_t i = 0; i < x.size(); ++i) x[i] = float(int(i % 37) - 18) / 20.f;
  const detail::PackedLinear L(w.data(), bias.data(), out, in, Precision(state.range(0)));
  std::vector<float> scratch(detail::PackedLinear::scratch_floats(in, n));
  for (auto _ : state) {
    L.apply(n, x.data(), in, y.data(), out, scratch.data());
    benchmark::DoNotOptimize(y.data());
  }
  state.counters["gmac_per_s"] = benchmark::Counter(1e-9 * out * in * double(n) * double(state.iterations()),
                                                    benchmark::Counter::kIsRate);
}
BENCHMARK(BM_Layer)
    ->ArgNames({"precision", "streams"})
    ->ArgsProduct({{int(Precision::fp32), int(Precision::int8)}, {1, 128}})
    ->Unit(benchmark::kMicrosecond);

}  // namespace
