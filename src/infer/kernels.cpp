// Inference kernels, written once with Google Highway and compiled for every SIMD target
// (SSE4/AVX2/AVX-512 on x86, NEON/SVE on ARM, plus EMU128); the best one the CPU has is
// chosen at run time (HWY_DYNAMIC_DISPATCH). Matrix-vector / small-batch products on packed
// weights (fp32, fp16, int16 / int8 with a per-row scale), fp32 accumulation.
//
// The arithmetic (the same for every precision, block shape and batch): each output row is
// one FMA chain over k = 0 .. in-1 from 0, then y = fma(acc, scale, bias) (scale 1 for fp32
// and fp16, so that is acc + bias). Weights are packed in blocks of 16 rows, [in][16] each,
// so a vector holds up to 16 rows at one k and each lane is its own row's chain. Hence:
//  - batched and solo steps agree bitwise on every target (tests/infer/test_kernels.cpp);
//  - the result does not depend on the vector width: targets with a fused MulAdd (AVX2,
//    AVX-512, NEON, SVE) give bitwise the same. SSE4 and EMU128 (Highway 1.0.3: mul, then
//    add) round twice per step and differ from those by rounding only.
// One stream is bandwidth-bound (each weight used once): several row vectors at a time
// share a broadcast of x[k]. Many streams are compute-bound: tiles of R row vectors x S
// streams, each weight vector loaded (quantised ones decoded once per product) for all S.
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "infer/kernels.cpp"
#include <hwy/foreach_target.h>  // re-includes this file once per target
#include <hwy/cache_control.h>
#include <hwy/contrib/math/math-inl.h>
#include <hwy/highway.h>

#include <algorithm>
#include <cmath>
#include <type_traits>

#include "infer/impl.hpp"

HWY_BEFORE_NAMESPACE();
namespace transgesture::detail::HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

// Up to a block's 16 rows per vector (Highway's lane counts are powers of two, so a block
// is a whole number of vectors: 1 on AVX-512, 2 on AVX2, 4 on SSE4 / NEON, SVE any).
using DF = hn::CappedTag<float, kBlock>;
using VF = hn::Vec<DF>;

HWY_INLINE VF load_w(DF d, const float* w) { return hn::LoadU(d, w); }
HWY_INLINE VF load_w(DF d, const uint16_t* w) {
  return hn::PromoteTo(d, hn::LoadU(hn::Rebind<hwy::float16_t, DF>(), reinterpret_cast<const hwy::float16_t*>(w)));
}
HWY_INLINE VF load_w(DF d, const int16_t* w) {
  return hn::ConvertTo(d, hn::PromoteTo(hn::Rebind<int32_t, DF>(), hn::LoadU(hn::Rebind<int16_t, DF>(), w)));
}
HWY_INLINE VF load_w(DF d, const int8_t* w) {
  return hn::ConvertTo(d, hn::PromoteTo(hn::Rebind<int32_t, DF>(), hn::LoadU(hn::Rebind<int8_t, DF>(), w)));
}

// Offset of (row r, k = 0) in weights whose first block is b0: element k is 16 k further.
HWY_INLINE size_t at(int in, int b0, int r) { return size_t(r / kBlock - b0) * kBlock * in + r % kBlock; }

// y[r .. r + N) of one stream from the chains' sums; rows past `out` are padding.
HWY_INLINE void finish(const PackedLinear& L, int r, VF acc, float* y) {
  const DF d;
  const int N = int(hn::Lanes(d));
  const VF v = hn::MulAdd(acc, hn::LoadU(d, L.scale.data() + r), hn::LoadU(d, L.bias.data() + r));
  if (r + N <= L.out) return hn::StoreU(v, d, y + r);
  HWY_ALIGN float t[kBlock];
  hn::Store(v, d, t);
  std::copy_n(t, L.out - r, y + r);
}

// Named accumulators, not arrays: SVE vectors are sizeless and cannot be array elements.
#define TG_V8(X) X(0) X(1) X(2) X(3) X(4) X(5) X(6) X(7)
#define TG_V4(X) X(0) X(1) X(2) X(3)
#define TG_S6(X) X(0) X(1) X(2) X(3) X(4) X(5)

// Software prefetch kAhead steps of k ahead in each row vector's stream (one cache line per
// kLineK steps): the hardware prefetcher ramps up late on a product's many short streams.
constexpr int kAhead = 8;
template <class W>
constexpr int kLineK = 64 / int(kBlock * sizeof(W)) > 0 ? 64 / int(kBlock * sizeof(W)) : 1;

// One stream, R (<= 8) row vectors from row r0: R independent chains hide the FMA latency.
template <int R, class W>
HWY_INLINE void solo_rows(const PackedLinear& L, const W* w, int r0, const float* x, float* y) {
  const DF d;
  const int N = int(hn::Lanes(d)), in = L.in;
#define TG_Z(i) const W* p##i = w + at(in, 0, r0 + (i < R ? i : 0) * N); VF a##i = hn::Zero(d);
#define TG_F(i) if constexpr (i < R) a##i = hn::MulAdd(load_w(d, p##i + size_t(k) * kBlock), xk, a##i);
#define TG_PF(i) if constexpr (i < R) hwy::Prefetch(p##i + size_t(k + kAhead) * kBlock);
#define TG_Y(i) if constexpr (i < R) finish(L, r0 + i * N, a##i, y);
  TG_V8(TG_Z)
  for (int k = 0; k < in; ++k) {
    const VF xk = hn::Set(d, x[k]);
    if (k % kLineK<W> == 0) { TG_V8(TG_PF) }
    TG_V8(TG_F)
  }
  TG_V8(TG_Y)
#undef TG_Z
#undef TG_F
#undef TG_PF
#undef TG_Y
}

// Registers per tile: R * S accumulators + R weights + a broadcast. 32 vector registers
// (AVX-512, NEON, SVE): 4 x 6; 16 (AVX2, SSE4): 2 x 6.
constexpr int kTileRows = (HWY_TARGET == HWY_AVX2 || HWY_TARGET == HWY_SSE4 || HWY_TARGET == HWY_SSSE3) ? 2 : 4;
constexpr int kTileStreams = 6;

// S (<= 6) streams x R (<= 4) row vectors from row r0 of fp32 weights w (first block b0).
template <int R, int S>
HWY_INLINE void tile(const PackedLinear& L, const float* w, int b0, int r0, const float* x, int ldx, float* y,
                     int ldy) {
  const DF d;
  const int N = int(hn::Lanes(d)), in = L.in;
#define TG_P(i) const float* p##i = w + at(in, b0, r0 + (i < R ? i : 0) * N);
#define TG_Z(s) \
  const float* x##s = x + size_t(s < S ? s : 0) * ldx; VF a0##s = hn::Zero(d), a1##s = a0##s, a2##s = a0##s, a3##s = a0##s;
#define TG_W(i) const VF w##i = hn::LoadU(d, p##i + size_t(k) * kBlock);
#define TG_FMA(i, s) if constexpr (i < R) a##i##s = hn::MulAdd(w##i, xs, a##i##s);
#define TG_F(s)                                                             \
  if constexpr (s < S) {                                                    \
    const VF xs = hn::Set(d, x##s[k]);                                      \
    TG_FMA(0, s) TG_FMA(1, s) TG_FMA(2, s) TG_FMA(3, s)                     \
  }
#define TG_YR(i, s) if constexpr (i < R) finish(L, r0 + i * N, a##i##s, y + size_t(s) * ldy);
#define TG_Y(s) if constexpr (s < S) { TG_YR(0, s) TG_YR(1, s) TG_YR(2, s) TG_YR(3, s) }
  TG_V4(TG_P)
  TG_S6(TG_Z)
  for (int k = 0; k < in; ++k) {
    TG_V4(TG_W)
    TG_S6(TG_F)
  }
  TG_S6(TG_Y)
#undef TG_P
#undef TG_Z
#undef TG_W
#undef TG_FMA
#undef TG_F
#undef TG_YR
#undef TG_Y
}
#undef TG_V8
#undef TG_V4
#undef TG_S6

// Every stream of the batch over R row vectors from r0: tiles of kTileStreams, then the rest.
template <int R>
HWY_INLINE void tiles(const PackedLinear& L, const float* w, int b0, int r0, int batch, const float* x, int ldx,
                      float* y, int ldy) {
  constexpr int S = kTileStreams;
  int s = 0;
  for (; s + S <= batch; s += S) tile<R, S>(L, w, b0, r0, x + size_t(s) * ldx, ldx, y + size_t(s) * ldy, ldy);
  x += size_t(s) * ldx, y += size_t(s) * ldy;
  switch (batch - s) {
    case 1: return tile<R, 1>(L, w, b0, r0, x, ldx, y, ldy);
    case 2: return tile<R, 2>(L, w, b0, r0, x, ldx, y, ldy);
    case 3: return tile<R, 3>(L, w, b0, r0, x, ldx, y, ldy);
    case 4: return tile<R, 4>(L, w, b0, r0, x, ldx, y, ldy);
    case 5: return tile<R, 5>(L, w, b0, r0, x, ldx, y, ldy);
  }
  static_assert(S == 6);
}

// Rows [r0, r1) (r0 at a block; r1 at a block or out): row vectors r0 / N .. nv - 1, which
// never straddle a block boundary.
template <class W>
HWY_INLINE void apply_typed(const PackedLinear& L, const W* w, int r0, int r1, int batch, const float* x, int ldx,
                            float* y, int ldy, float* scratch) {
  const DF d;
  const int N = int(hn::Lanes(d)), nv = (r1 + N - 1) / N;  // row vectors with a row < r1
  if (batch == 1) {
    int v = r0 / N;
    for (; v + 8 <= nv; v += 8) solo_rows<8>(L, w, v * N, x, y);
    if (v + 4 <= nv) solo_rows<4>(L, w, v * N, x, y), v += 4;
    if (v + 2 <= nv) solo_rows<2>(L, w, v * N, x, y), v += 2;
    if (v < nv) solo_rows<1>(L, w, v * N, x, y);
    return;
  }
  // Groups of whole blocks holding at least one tile's rows, decoded to fp32 once (exact).
  constexpr int R = kTileRows;
  const int gv = std::max(R, kBlock / N), gb = gv * N / kBlock;  // vectors, blocks per group
  for (int v0 = r0 / N; v0 < nv; v0 += gv) {
    const int b0 = v0 * N / kBlock;
    const float* wf;
    if constexpr (std::is_same_v<W, float>) {
      wf = w + size_t(b0) * kBlock * L.in;
    } else {
      const size_t n = size_t(std::min(gb, L.blocks() - b0)) * kBlock * L.in;  // [blocks][in][16]
      const W* src = w + size_t(b0) * kBlock * L.in;
      for (size_t i = 0; i < n; i += N) hn::StoreU(load_w(d, src + i), d, scratch + i);
      wf = scratch;
    }
    for (int v = v0; v < std::min(v0 + gv, nv); v += R) {
      switch (std::min(R, nv - v)) {
        case 1: tiles<1>(L, wf, b0, v * N, batch, x, ldx, y, ldy); break;
        case 2: tiles<2>(L, wf, b0, v * N, batch, x, ldx, y, ldy); break;
        case 3: tiles<3>(L, wf, b0, v * N, batch, x, ldx, y, ldy); break;
        default: tiles<R>(L, wf, b0, v * N, batch, x, ldx, y, ldy);
      }
    }
  }
}

void apply_packed(const PackedLinear& L, int r0, int r1, int batch, const float* x, int ldx, float* y, int ldy,
                  float* scratch) {
  switch (L.precision) {
    case Precision::fp32: return apply_typed(L, L.w32.data(), r0, r1, batch, x, ldx, y, ldy, scratch);
    case Precision::fp16: return apply_typed(L, L.w16.data(), r0, r1, batch, x, ldx, y, ldy, scratch);
    case Precision::int16: return apply_typed(L, L.wi16.data(), r0, r1, batch, x, ldx, y, ldy, scratch);
    case Precision::int8: return apply_typed(L, L.w8.data(), r0, r1, batch, x, ldx, y, ldy, scratch);
  }
}

const char* target_name() { return hwy::TargetName(HWY_TARGET); }

// The GRU cell after its products, row by row (PyTorch's gate order r, z, n): r = σ(i_r + h_r),
// z = σ(i_z + h_z), n = tanh(i_n + r h_n), h' = (1 - z) n + z h. gi, gh: [batch, 3h] (gi is
// scratch), hs: [batch, h], h in, h' out. σ(x) = 1 / (1 + e^-x), e^-x capped at e^88 (finite).
void gru_gates(int batch, int h, float* gi, const float* gh, float* hs) {
  const hn::ScalableTag<float> d;
  const int n_lanes = int(hn::Lanes(d));
  const auto one = hn::Set(d, 1.f), cap = hn::Set(d, 88.f);
  const auto sigmoid = [&](auto x) { return hn::Div(one, hn::Add(one, hn::Exp(d, hn::Min(hn::Neg(x), cap)))); };
  for (int b = 0; b < batch; ++b) {
    const float* i3 = gi + size_t(b) * 3 * size_t(h);
    const float* h3 = gh + size_t(b) * 3 * size_t(h);
    float* hp = hs + size_t(b) * size_t(h);
    int j = 0;
    for (; j + n_lanes <= h; j += n_lanes) {
      const auto r = sigmoid(hn::Add(hn::LoadU(d, i3 + j), hn::LoadU(d, h3 + j)));
      const auto z = sigmoid(hn::Add(hn::LoadU(d, i3 + h + j), hn::LoadU(d, h3 + h + j)));
      const auto n = hn::Tanh(d, hn::Add(hn::LoadU(d, i3 + 2 * h + j), hn::Mul(r, hn::LoadU(d, h3 + 2 * h + j))));
      hn::StoreU(hn::Add(hn::Mul(hn::Sub(one, z), n), hn::Mul(z, hn::LoadU(d, hp + j))), d, hp + j);
    }
    for (; j < h; ++j) {  // a width that is not a multiple of the lanes
      const float r = 1.f / (1.f + std::exp(std::min(-(i3[j] + h3[j]), 88.f)));
      const float z = 1.f / (1.f + std::exp(std::min(-(i3[h + j] + h3[h + j]), 88.f)));
      const float n = std::tanh(i3[2 * h + j] + r * h3[2 * h + j]);
      hp[j] = (1.f - z) * n + z * hp[j];
    }
  }
}

}  // namespace transgesture::detail::HWY_NAMESPACE
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
#include <cstdlib>
#include <cstring>

#include "transgesture/error.hpp"

namespace transgesture {
namespace detail {

namespace {
// TG_SIMD_TARGET=AVX2 (any name TargetName gives) restricts the kernels to that target, for
// benchmarks and bug reports; unknown or unsupported names are ignored.
const bool g_target_override = [] {
  const char* want = std::getenv("TG_SIMD_TARGET");
  if (!want) return false;
  for (int64_t t : hwy::SupportedAndGeneratedTargets())
    if (std::strcmp(hwy::TargetName(t), want) == 0) {
      hwy::SetSupportedTargetsForTest(t);
      return true;
    }
  return false;
}();
}  // namespace

HWY_EXPORT(apply_packed);
HWY_EXPORT(target_name);
HWY_EXPORT(gru_gates);

void gru_cell(int batch, int h, float* gi, const float* gh, float* hs) {
  HWY_DYNAMIC_DISPATCH(gru_gates)(batch, h, gi, gh, hs);
}

void PackedLinear::apply(int batch, const float* x, int ldx, float* y, int ldy, float* scratch) const {
  HWY_DYNAMIC_DISPATCH(apply_packed)(*this, 0, out, batch, x, ldx, y, ldy, scratch);
}

void PackedLinear::apply_rows(int r0, int r1, int batch, const float* x, int ldx, float* y, int ldy,
                              float* scratch) const {
  if (r0 < 0 || r1 > out || r0 > r1 || r0 % kRowAlign != 0 || (r1 % kRowAlign != 0 && r1 != out))
    fail("PackedLinear::apply_rows", "bad row range");
  HWY_DYNAMIC_DISPATCH(apply_packed)(*this, r0, r1, batch, x, ldx, y, ldy, scratch);
}

const char* dispatched_target() { return HWY_DYNAMIC_DISPATCH(target_name)(); }

}  // namespace detail

std::string simd_target() { return detail::dispatched_target(); }

}  // namespace transgesture
#endif  // HWY_ONCE
