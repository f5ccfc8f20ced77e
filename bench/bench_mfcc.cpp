// MFCC extraction speed as a real-time factor: the counter audio_s_per_cpu_s is seconds of
// audio processed per CPU second on one core (goal: > 1000).
#include <benchmark/benchmark.h>

#include <cmath>
#include <random>

#include "transgesture/audio.hpp"
#include "transgesture/mfcc.hpp"

namespace {
using namespace transgesture;

Audio speechlike(int rate, double seconds) {
  std::mt19937 rng(1);
  std::normal_distribution<float> n(0.f, 0.1f);
  Audio a{rate, std::vector<float>(static_cast<size_t>(rate * seconds))};
  for (size_t i = 0; i < a.samples.size(); ++i) {
    const double t = static_cast<double>(i) / rate;
    a.samples[i] = static_cast<float>(0.3 * std::sin(2 * 3.14159265 * 180 * t) * (0.5 + 0.5 * std::sin(2 * 3.14159265 * 3 * t))) + n(rng);
  }
  return a;
}

void set_rtf(benchmark::State& state, double audio_seconds) {
  state.counters["audio_s_per_cpu_s"] =
      benchmark::Counter(audio_seconds * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}

// Offline extraction of 60 s of audio at the given input rate (16 kHz: no resampling).
void BM_ComputeMfcc(benchmark::State& state) {
  const int rate = static_cast<int>(state.range(0));
  const Audio a = speechlike(rate, 60.0);
  const MfccConfig cfg;
  for (auto _ : state) benchmark::DoNotOptimize(compute_mfcc(a, cfg));
  set_rtf(state, 60.0);
}
BENCHMARK(BM_ComputeMfcc)->Arg(16000)->Arg(44100)->Arg(48000)->Unit(benchmark::kMillisecond);

// Live streaming: 10 ms chunks, frames popped as they arrive.
void BM_StreamMfcc10msChunks(benchmark::State& state) {
  const Audio a = speechlike(16000, 60.0);
  MfccExtractor ex{MfccConfig{}};
  for (auto _ : state) {
    ex.Reset();
    for (size_t pos = 0; pos + 160 <= a.samples.size(); pos += 160) {
      ex.AcceptWaveform(16000, a.samples.data() + pos, 160);
      ex.PopFrames(ex.NumFramesReady() - ex.FirstAvailableFrame());
    }
    ex.InputFinished();
    benchmark::DoNotOptimize(ex.NumFramesReady());
  }
  set_rtf(state, 60.0);
}
BENCHMARK(BM_StreamMfcc10msChunks)->Unit(benchmark::kMillisecond);

void BM_Resample44kTo16k(benchmark::State& state) {
  const Audio a = speechlike(44100, 60.0);
  for (auto _ : state) benchmark::DoNotOptimize(resample(a.samples, 44100, 16000));
  set_rtf(state, 60.0);
}
BENCHMARK(BM_Resample44kTo16k)->Unit(benchmark::kMillisecond);
}  // namespace
