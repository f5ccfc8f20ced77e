// Micro-benchmarks of the training engine's pieces: the per-step recurrent product, a GRU
// cell, and one streaming step of the full model (B streams).
#include <benchmark/benchmark.h>

#include <random>

#include "nn/nn.hpp"
#include "train/network.hpp"

using namespace transgesture;

namespace {

std::vector<float> filled(size_t n, float s) {
  std::mt19937 rng(1);
  std::uniform_real_distribution<float> u(-s, s);
  std::vector<float> v(n);
  for (auto& x : v) x = u(rng);
  return v;
}

// gh = h W_hh^T + b_hh for B rows: the product every recurrent step runs.
void BM_RecurrentProduct(benchmark::State& st) {
  const int B = int(st.range(0)), H = 256;
  auto h = filled(size_t(B) * H, 1), w = filled(size_t(3) * H * H, 0.06f), b = filled(3 * H, 0.06f);
  std::vector<float> out(size_t(B) * 3 * H);
  for (auto _ : st) {
    nn::linear_forward(B, H, 3 * H, h.data(), w.data(), b.data(), out.data());
    benchmark::DoNotOptimize(out.data());
  }
  st.counters["GFLOP/s"] = benchmark::Counter(2.0 * B * H * 3 * H, benchmark::Counter::kIsIterationInvariantRate, benchmark::Counter::kIs1000);
}
BENCHMARK(BM_RecurrentProduct)->Arg(16)->Arg(32);

void BM_GruCell(benchmark::State& st) {
  const int B = 32, H = 256;
  auto gi = filled(size_t(B) * 3 * H, 2), gh = filled(size_t(B) * 3 * H, 2), hp = filled(size_t(B) * H, 1);
  std::vector<float> gates(gi.size()), ghn(hp.size()), hn(hp.size());
  for (auto _ : st) {
    nn::gru_cell_forward(B, H, gi.data(), gh.data(), hp.data(), gates.data(), ghn.data(), hn.data());
    benchmark::DoNotOptimize(hn.data());
  }
}
BENCHMARK(BM_GruCell);

void BM_ModelStep(benchmark::State& st) {
  const int B = int(st.range(0));
  ModelConfig cfg;
  Model<float> m(cfg);
  StreamState<float> s(cfg, B);
  StepWorkspace<float> ws(cfg, B);
  auto x = filled(size_t(B) * cfg.input_dim, 1);
  std::vector<float> y(size_t(B) * cfg.output_dim);
  for (auto _ : st) {
    m.step(x.data(), s, ws, y.data());
    benchmark::DoNotOptimize(y.data());
  }
  st.counters["frames/s"] = benchmark::Counter(B, benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_ModelStep)->Arg(1)->Arg(8);

}  // namespace
