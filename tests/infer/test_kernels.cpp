// The run-time dispatched inference kernels (src/infer/kernels.cpp), on every SIMD target
// this build has and this CPU runs, against a plain double-precision loop over the same
// stored (quantised) weights: every precision, block shapes and batch sizes, inputs of any
// width read no further than their row; batched equals solo bitwise within a target, and
// every target with a fused MulAdd equals every other; the whole generator on each target
// against the training network.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include "infer/impl.hpp"
#include "support/random.hpp"
#include "support/simd_targets.hpp"
#include "train/network.hpp"
#include "transgesture/error.hpp"
#include "transgesture/transgesture.hpp"

using namespace transgesture;
using detail::PackedLinear;
using transgesture::test::rnd;

namespace {

// IEEE binary16 bits -> float, by definition (independent of the code under test).
float f32_from_f16(uint16_t h) {
  const int e = (h >> 10) & 31, m = h & 1023;
  const float s = (h & 0x8000) ? -1.f : 1.f;
  if (e == 0) return s * std::ldexp(float(m), -24);
  if (e == 31) return m ? std::numeric_limits<float>::quiet_NaN() : s * INFINITY;
  return s * std::ldexp(float(m | 1024), e - 25);
}

// The stored weight (r, k) as the kernels must see it, scale included.
double stored(const PackedLinear& L, int r, int k) {
  const size_t i = L.index(r, k);
  switch (L.precision) {
    case Precision::fp32: return L.w32[i];
    case Precision::fp16: return f32_from_f16(L.w16[i]);
    case Precision::int16: return double(L.wi16[i]) * L.scale[r];
    case Precision::int8: return double(L.w8[i]) * L.scale[r];
  }
  return 0;
}

// One layer on `batch` inputs of width `in`, each row followed by NaNs (a kernel that read
// past its row would make the output NaN), against the double reference.
void check_layer(const std::string& target, Precision p, int out, int in, int batch) {
  SCOPED_TRACE(testing::Message() << to_string(p) << " out " << out << " in " << in << " batch " << batch);
  const std::vector<float> w = rnd(size_t(out) * in, 1 + out), b = rnd(out, 2);
  const PackedLinear L(w.data(), b.data(), out, in, p);
  ASSERT_EQ(detail::dispatched_target(), target);
  const int ldx = in + 3, ldy = out + 1;
  std::vector<float> x(size_t(batch) * ldx + 16, std::numeric_limits<float>::quiet_NaN());
  const std::vector<float> xv = rnd(size_t(batch) * in, 3);
  for (int s = 0; s < batch; ++s) std::copy_n(xv.data() + size_t(s) * in, in, x.data() + size_t(s) * ldx);
  std::vector<float> y(size_t(batch) * ldy, -1.f), solo(out), scratch(PackedLinear::scratch_floats(in, batch));
  L.apply(batch, x.data(), ldx, y.data(), ldy, scratch.data());
  for (int s = 0; s < batch; ++s) {
    L.apply(1, x.data() + size_t(s) * ldx, ldx, solo.data(), out, scratch.data());
    for (int r = 0; r < out; ++r) {
      double ref = b[r], mag = std::abs(b[r]);
      for (int k = 0; k < in; ++k) {
        ref += stored(L, r, k) * x[size_t(s) * ldx + k];
        mag += std::abs(stored(L, r, k) * x[size_t(s) * ldx + k]);
      }
      const float got = y[size_t(s) * ldy + r];
      ASSERT_NEAR(got, ref, 1e-5 * mag + 1e-7) << "stream " << s << " row " << r;
      ASSERT_EQ(std::memcmp(&got, &solo[r], 4), 0) << "batched != solo, stream " << s << " row " << r;
    }
    EXPECT_EQ(y[size_t(s) * ldy + out], -1.f);  // the gap of y is left alone
  }
}

}  // namespace

TEST(Kernels, EveryTargetMatchesThePlainLoopForEveryPrecisionAndShape) {
  int targets = 0;
  test::ForEachTarget([&](const std::string& t) {
    ++targets;
    for (Precision p : {Precision::fp32, Precision::fp16, Precision::int16, Precision::int8})
      for (auto [out, in] : {std::pair{768, 256}, std::pair{256, 13}, std::pair{54, 256}, std::pair{37, 54},
                             std::pair{5, 7}, std::pair{19, 24}, std::pair{9, 40}})
        for (int batch : {1, 2, 3, 5, 6, 7, 16, 21, 37}) check_layer(t, p, out, in, batch);
  });
  EXPECT_GE(targets, 1);
}

// Each row is one FMA chain over k whatever the vector width, so the targets with a fused
// MulAdd agree bitwise (SSE4 and EMU128 round the product first: checked above only).
TEST(Kernels, TargetsWithFusedMulAddAgreeBitwise) {
  const int out = 37, in = 54;
  const std::vector<float> w = rnd(size_t(out) * in, 5), b = rnd(out, 6), x = rnd(size_t(7) * in, 7);
  for (Precision p : {Precision::fp32, Precision::fp16, Precision::int16, Precision::int8}) {
    const PackedLinear L(w.data(), b.data(), out, in, p);
    std::vector<float> scratch(PackedLinear::scratch_floats(in, 7)), first;
    std::string first_target;
    int fused = 0;
    test::ForEachTarget([&](const std::string& t) {
      if (t == "SSE4" || t == "SSSE3" || t == "EMU128" || t == "SCALAR") return;
      std::vector<float> y(size_t(7) * out);
      L.apply(7, x.data(), in, y.data(), out, scratch.data());
      ++fused;
      if (first.empty()) first = y, first_target = t;
      EXPECT_EQ(std::memcmp(y.data(), first.data(), y.size() * 4), 0) << to_string(p) << ": " << t << " vs " << first_target;
    });
#if HWY_ARCH_X86
    // AVX3 and AVX2 at least, where this build has both (a -march=native build has one).
    const std::vector<int64_t> built = hwy::SupportedAndGeneratedTargets();
    auto has = [&](int64_t t) { return std::find(built.begin(), built.end(), t) != built.end(); };
    if (has(HWY_AVX3) && has(HWY_AVX2)) {
      EXPECT_GE(fused, 2);
    }
#endif
  }
}

TEST(Kernels, TheDispatchedTargetIsTheBestOneThisCpuRuns) {
  const std::vector<int64_t> t = hwy::SupportedAndGeneratedTargets();
  ASSERT_FALSE(t.empty());
  EXPECT_EQ(simd_target(), hwy::TargetName(t.front()));  // best first
  EXPECT_EQ(simd_target(), detail::dispatched_target());
}

TEST(Kernels, Fp16RoundsToNearestEven) {
  for (uint32_t h = 0; h < 0x10000; ++h) {
    const float f = f32_from_f16(uint16_t(h));
    if (std::isnan(f)) {
      EXPECT_TRUE(std::isnan(f32_from_f16(detail::f16_from_f32(f))));
      continue;
    }
    ASSERT_EQ(detail::f16_from_f32(f), h) << "round trip of " << f;
    if ((h & 0x7fff) >= 0x7bff) continue;  // the next half up is inf: no midpoint
    const float mid = float((double(f) + f32_from_f16(uint16_t(h + 1))) / 2);  // exact in float
    const uint16_t even = (h & 1) ? uint16_t(h + 1) : uint16_t(h);
    ASSERT_EQ(detail::f16_from_f32(mid), even) << "midpoint above " << f;
  }
  EXPECT_EQ(detail::f16_from_f32(65520.f), 0x7c00);  // rounds up to inf
  EXPECT_EQ(detail::f16_from_f32(65519.f), 0x7bff);
  EXPECT_EQ(detail::f16_from_f32(-1e-8f), 0x8000);
}

TEST(Kernels, TheGeneratorOnEveryTargetMatchesTheTrainingNetwork) {
  ModelConfig c;
  c.hidden = 96;  // not a multiple of 16: H-wide rows are packed back to back
  const ModelBundle b = untrained_model(c, 4);
  Audio a;
  a.sample_rate = 16000;
  for (int i = 0; i < 16000; ++i) a.samples.push_back(0.3f * std::sin(0.05f * i) * std::sin(0.0007f * i));
  std::vector<float> mf = compute_mfcc(a, b.mfcc);
  const int T = int(mf.size() / 13);
  for (int t = 0; t < T; ++t)
    for (int k = 0; k < 13; ++k) mf[t * 13 + k] = float((mf[t * 13 + k] - b.input_mean[k]) / b.input_std[k]);
  Model<float> net(b.config);
  std::copy(b.weights.begin(), b.weights.end(), net.data());
  const std::vector<float> ref = net.run(mf.data(), T);
  const std::vector<std::pair<Precision, double>> bounds{
      {Precision::fp32, 2e-5}, {Precision::int16, 1e-3}, {Precision::fp16, 3e-3}, {Precision::int8, 5e-2}};
  test::ForEachTarget([&](const std::string&) {
    for (auto [p, bound] : bounds) {
      GeneratorOptions o;
      o.precision = p;
      const Generated g = generate(detail::Access::make(b, o), a);
      ASSERT_EQ(g.raw.size(), ref.size());
      double worst = 0;
      for (size_t i = 0; i < ref.size(); ++i) worst = std::max(worst, double(std::abs(ref[i] - g.raw[i])));
      EXPECT_LT(worst, bound) << to_string(p);
    }
  });
}

// Two threads share a product by rows (RowSplit): each range must give exactly the whole
// product's rows and write nothing else.
TEST(Kernels, RowRangesOfAProductAreBitwiseTheWholeProduct) {
  test::ForEachTarget([&](const std::string& t) {
    for (Precision p : {Precision::fp32, Precision::fp16, Precision::int16, Precision::int8})
      for (auto [out, in] : {std::pair{768, 256}, std::pair{54, 256}, std::pair{37, 54}})
        for (int batch : {1, 3, 21}) {
          SCOPED_TRACE(testing::Message() << t << " " << to_string(p) << " out " << out << " batch " << batch);
          const std::vector<float> w = rnd(size_t(out) * in, 5), b = rnd(out, 6), x = rnd(size_t(batch) * in, 7);
          const PackedLinear L(w.data(), b.data(), out, in, p);
          std::vector<float> whole(size_t(batch) * out), lo(whole.size(), -1.f), hi(whole.size(), -1.f);
          std::vector<float> scratch(PackedLinear::scratch_floats(L.in, batch));
          L.apply(batch, x.data(), in, whole.data(), out, scratch.data());
          const int split = 32;
          L.apply_rows(0, split, batch, x.data(), in, lo.data(), out, scratch.data());
          L.apply_rows(split, out, batch, x.data(), in, hi.data(), out, scratch.data());
          for (size_t i = 0; i < whole.size(); ++i) {
            const bool low = int(i % size_t(out)) < split;
            ASSERT_EQ((low ? hi : lo)[i], -1.f) << "wrote outside its rows: " << i;
            const float got = (low ? lo : hi)[i];
            ASSERT_EQ(std::memcmp(&got, &whole[i], 4), 0) << i;
          }
        }
  });
  const std::vector<float> w = rnd(64 * 8, 1), b = rnd(64, 2);
  const PackedLinear L(w.data(), b.data(), 64, 8, Precision::fp32);
  std::vector<float> x(8), y(64), scratch(PackedLinear::scratch_floats(L.in, 1));
  for (auto [r0, r1] : {std::pair{8, 64}, std::pair{0, 40}, std::pair{0, 65}, std::pair{32, 16}, std::pair{-16, 16}})
    EXPECT_THROW(L.apply_rows(r0, r1, 1, x.data(), 8, y.data(), 64, scratch.data()), Error) << r0 << " " << r1;
}
