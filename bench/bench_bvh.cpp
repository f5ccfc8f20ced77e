// Motion front-end speed. Goal (issue 3): a 10-minute 83-joint file (18000 frames x 498
// channels at 30 fps) parses in under 0.5 s on one core.
#include <benchmark/benchmark.h>

#include <random>

#include "motion/motion_features.hpp"
#include "motion/savgol.hpp"
#include "transgesture/bvh.hpp"

using namespace transgesture;

namespace {
// GENEA 2022 hierarchy with random values, written as a BVH text, built once.
const Motion& ten_minutes() {
  static const Motion m = [] {
    Motion g = read_bvh(std::string(TG_SOURCE_DIR) + "/src/motion/genea2022.bvh");
    const int n = g.skeleton.NumChannels();
    g.num_frames = 18000;
    g.values.resize(static_cast<size_t>(g.num_frames) * n);
    std::mt19937 rng(1);
    std::uniform_real_distribution<double> u(-180, 180);
    for (double& v : g.values) v = u(rng);
    return g;
  }();
  return m;
}
const std::string& ten_minutes_text() {
  static const std::string t = format_bvh(ten_minutes());
  return t;
}
}  // namespace

static void BM_ParseBvh10min83Joints(benchmark::State& state) {
  const std::string& text = ten_minutes_text();
  for (auto _ : state) {
    Motion m = parse_bvh(text, "bench.bvh");
    benchmark::DoNotOptimize(m.values.data());
  }
  state.SetBytesProcessed(static_cast<int64_t>(state.iterations()) * text.size());
  state.counters["MB"] = text.size() / 1e6;
}
BENCHMARK(BM_ParseBvh10min83Joints)->Unit(benchmark::kMillisecond)->Iterations(5);

static void BM_FormatBvh10min83Joints(benchmark::State& state) {
  const Motion& m = ten_minutes();
  for (auto _ : state) benchmark::DoNotOptimize(format_bvh(m).size());
}
BENCHMARK(BM_FormatBvh10min83Joints)->Unit(benchmark::kMillisecond)->Iterations(3);

static void BM_UpperBodyExpmaps10min(benchmark::State& state) {
  const Motion& m = ten_minutes();
  const std::vector<int> joints = resolve_joint_set(m.skeleton, "upper-body");
  for (auto _ : state) benchmark::DoNotOptimize(motion_expmaps(m, joints).data());
}
BENCHMARK(BM_UpperBodyExpmaps10min)->Unit(benchmark::kMillisecond)->Iterations(3);

static void BM_SavgolStreamPush54Dims(benchmark::State& state) {
  SavgolStream s(54, {});
  std::vector<double> frame(54, 0.5), out(13 * 54);
  for (int i = 0; i < 20; ++i) s.push(frame.data(), out.data());
  for (auto _ : state) benchmark::DoNotOptimize(s.push(frame.data(), out.data()));
}
BENCHMARK(BM_SavgolStreamPush54Dims);
