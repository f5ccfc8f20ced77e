// Streaming step micro-benchmarks: one network step (+ smoothing and Euler) for a batch of
// streams, per weight precision. Counter frames_per_s = stream-frames per second; a stream
// needs 30 of them per second of audio.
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
    ->ArgsProduct({{int(Precision::fp32), int(Precision::fp16), int(Precision::int16), int(Precision::int8)}, {1, 16, 128}})
    ->Unit(benchmark::kMicrosecond);

}  // namespace
