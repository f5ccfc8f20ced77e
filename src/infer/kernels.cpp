// Inference kernels, written once with Google Highway and compiled for every SIMD target
// (SSE4/AVX2/AVX-512 on x86, NEON/SVE on ARM, plus EMU128); the best one the CPU has is
// chosen at run time (HWY_DYNAMIC_DISPATCH). Matrix-vector / small-batch products on packed
// weights (fp32, fp16, int16 / int8 with a per-row scale), fp32 accumulation.
// One stream is bandwidth-bound on its ~1.75 M weights, so each row block is read once per
// step and applied to every stream of the batch while it sits in L1. Within one target, a
// row's arithmetic (one chain of FMAs over k, then a sum of the lanes) is the same in every
// block shape, so batched and solo steps agree bitwise.
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "infer/kernels.cpp"
#include <hwy/foreach_target.h>  // re-includes this file once per target
#include <hwy/highway.h>

#include <algorithm>
#include <type_traits>

#include "infer/impl.hpp"

HWY_BEFORE_NAMESPACE();
namespace transgesture::detail::HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

// Lanes per vector, by weight type: at most 16, so rows padded to kPad = 16 floats are whole
// vectors on every target. fp32 uses at most 8: on AVX-512 the 16-lane version was slower
// (measured on an AMD EPYC: the shorter loops and wider lane sums cost more than they
// save), while the quantised types gain from 16 (their decoding is the work).
template <class W>
using DW = hn::CappedTag<float, std::is_same_v<W, float> ? 8 : 16>;

template <class D>
HWY_INLINE hn::Vec<D> load_w(D d, const float* w) { return hn::LoadU(d, w); }
template <class D>
HWY_INLINE hn::Vec<D> load_w(D d, const uint16_t* w) {
  const hn::Rebind<hwy::float16_t, D> dh;
  return hn::PromoteTo(d, hn::LoadU(dh, reinterpret_cast<const hwy::float16_t*>(w)));
}
template <class D>
HWY_INLINE hn::Vec<D> load_w(D d, const int16_t* w) {
  const hn::Rebind<int32_t, D> di;
  return hn::ConvertTo(d, hn::PromoteTo(di, hn::LoadU(hn::Rebind<int16_t, D>(), w)));
}
template <class D>
HWY_INLINE hn::Vec<D> load_w(D d, const int8_t* w) {
  const hn::Rebind<int32_t, D> di;
  return hn::ConvertTo(d, hn::PromoteTo(di, hn::LoadU(hn::Rebind<int8_t, D>(), w)));
}

template <class D>
HWY_INLINE float hsum(D d, hn::Vec<D> v) { return hn::GetLane(hn::SumOfLanes(d, v)); }

// The first `count` (< lanes) floats at p, zeros after: reads nothing past p + count
// (Highway 1.0.3's MaskedLoad on SSE4 loads the whole vector).
template <class D>
HWY_INLINE hn::Vec<D> load_tail(D d, const float* p, int count) {
  HWY_ALIGN float buf[16] = {};
  for (int i = 0; i < count; ++i) buf[i] = p[i];
  return hn::Load(d, buf);
}

// Named accumulators, not arrays: SVE vectors are sizeless and cannot be array elements.
#define TG_R4(X) X(0) X(1) X(2) X(3)
#define TG_R8(X) X(0) X(1) X(2) X(3) X(4) X(5) X(6) X(7)

// Over k < n: full vectors, then a zero-filled tail (x is read only up to n: rows of H-wide
// buffers are packed back to back). The weights are padded with zeros up to the stride.
#define TG_FULL(p) hn::LoadU(d, p)
#define TG_TAIL(p) load_tail(d, p, n - k)
#define TG_OVER_K(LOADS, BODY)       \
  {                                  \
    const int L = int(hn::Lanes(d)); \
    int k = 0;                       \
    for (; k + L <= n; k += L) {     \
      LOADS(TG_FULL)                 \
      BODY                           \
    }                                \
    if (k < n) {                     \
      LOADS(TG_TAIL)                 \
      BODY                           \
    }                                \
  }

// acc[i] = dot(w_i, x) over n for 8 / 4 / 1 rows spaced `stride` apart.
template <class W>
HWY_INLINE void dot8(const W* w, size_t stride, const float* x, int n, float* acc) {
  const DW<W> d;
  using VF = hn::Vec<decltype(d)>;
#define TG_Z(i) VF a##i = hn::Zero(d);
#define TG_F(i) a##i = hn::MulAdd(load_w(d, w + i * stride + k), xv, a##i);
#define TG_S(i) acc[i] = hsum(d, a##i);
#define TG_X1(LD) const VF xv = LD(x + k);
  TG_R8(TG_Z)
  TG_OVER_K(TG_X1, TG_R8(TG_F))
  TG_R8(TG_S)
}

// LW: the stored weight type, which sets the lanes; T: what w holds (LW, or decoded fp32).
template <class LW, class T>
HWY_INLINE void dot4(const T* w, size_t stride, const float* x, int n, float* acc) {
  const DW<LW> d;
  using VF = hn::Vec<decltype(d)>;
  TG_R4(TG_Z)
  TG_OVER_K(TG_X1, TG_R4(TG_F))
  TG_R4(TG_S)
}

template <class W>
HWY_INLINE float dot1(const W* w, const float* x, int n) {
  const DW<W> d;
  auto a = hn::Zero(d);
  using VF = hn::Vec<decltype(d)>;
  TG_OVER_K(TG_X1, a = hn::MulAdd(load_w(d, w + k), xv, a);)
  return hsum(d, a);
}

// 4 rows x 3 streams: the arithmetic of dot4 per (row, stream), each weight vector loaded
// once for the three streams. acc[s][i]; the streams' inputs are x, x + ldx, x + 2 ldx.
// w holds fp32 (decoded) weights; the lanes are those of the stored type W, as in dot4.
template <class W>
HWY_INLINE void dot4x3(const float* w, size_t stride, const float* x, size_t ldx, int n, float (*acc)[4]) {
  const DW<W> d;
  using VF = hn::Vec<decltype(d)>;
#define TG_Z3(i) VF a##i = hn::Zero(d), b##i = hn::Zero(d), c##i = hn::Zero(d);
#define TG_F3(i)                                    \
  {                                                 \
    const VF wv = hn::LoadU(d, w + i * stride + k); \
    a##i = hn::MulAdd(wv, u, a##i);                 \
    b##i = hn::MulAdd(wv, v, b##i);                 \
    c##i = hn::MulAdd(wv, t, c##i);                 \
  }
#define TG_S3(i) acc[0][i] = hsum(d, a##i), acc[1][i] = hsum(d, b##i), acc[2][i] = hsum(d, c##i);
  TG_R4(TG_Z3)
  const float *x1 = x + ldx, *x2 = x + 2 * ldx;
#define TG_X3(LD) const VF u = LD(x + k), v = LD(x1 + k), t = LD(x2 + k);
  TG_OVER_K(TG_X3, TG_R4(TG_F3))
  TG_R4(TG_S3)
}
#undef TG_Z
#undef TG_F
#undef TG_S
#undef TG_Z3
#undef TG_F3
#undef TG_S3
#undef TG_X1
#undef TG_X3
#undef TG_OVER_K
#undef TG_FULL
#undef TG_TAIL
#undef TG_R4
#undef TG_R8

// Streams in lanes (x86 targets, fp32, a whole vector of streams or more): per (row, stream)
// exactly the arithmetic of dot8 / dot4 -- L chains of FMAs over k = j, j + L, ..., then the
// tree of Highway's SumOfLanes on x86 -- but with the streams across the vector, so each
// weight is one broadcast for a whole vector of streams and every FMA is full width. The
// inputs are transposed once per product, a vector of streams at a time (zeros past `in`).
#undef TG_STREAMS_IN_LANES  // this file is compiled once per target: decide afresh each time
#if HWY_TARGET == HWY_AVX3_DL || HWY_TARGET == HWY_AVX3 || HWY_TARGET == HWY_AVX2 || HWY_TARGET == HWY_SSE4
#define TG_STREAMS_IN_LANES 1
constexpr int kSoloLanes = int(hn::MaxLanes(DW<float>()));  // dot8's lanes: 8, or 4 on SSE4

// SumOfLanes on x86 for 8 lanes: (a0+a4)+(a2+a6) and (a1+a5)+(a3+a7), then their sum; for 4
// lanes: (a0+a2)+(a1+a3). Additions commute bitwise, so only the grouping matters.
template <class V>
HWY_INLINE V lane_tree(V* a) {
  if constexpr (kSoloLanes == 8) {
#pragma GCC unroll 4
    for (int i = 0; i < 4; ++i) a[i] = hn::Add(a[i], a[i + 4]);
  }
  return hn::Add(hn::Add(a[0], a[2]), hn::Add(a[1], a[3]));
}

// One row x S vectors of streams: out[s * V + i] = dot(w, x of stream i of group s), k < kend;
// xt: S groups of [kend][V], `gstride` floats apart. One broadcast weight feeds S FMAs.
template <int S>
HWY_INLINE void row_x_streams(const float* w, const float* xt, size_t gstride, int kend, float* out) {
  const hn::ScalableTag<float> d;
  using V = hn::Vec<decltype(d)>;
  constexpr int L = kSoloLanes;
  const size_t nv = hn::Lanes(d);
  V acc[S][L];  // fully unrolled below, so these stay in registers
#pragma GCC unroll 8
  for (int g = 0; g < S; ++g)
#pragma GCC unroll 8
    for (int j = 0; j < L; ++j) acc[g][j] = hn::Zero(d);
  for (int k = 0; k < kend; k += L) {
#pragma GCC unroll 8
    for (int j = 0; j < L; ++j) {
      const V wv = hn::Set(d, w[k + j]);
#pragma GCC unroll 8
      for (int g = 0; g < S; ++g) acc[g][j] = hn::MulAdd(wv, hn::LoadU(d, xt + g * gstride + size_t(k + j) * nv), acc[g][j]);
    }
  }
#pragma GCC unroll 8
  for (int g = 0; g < S; ++g) hn::Store(lane_tree(acc[g]), d, out + g * nv);
}

// The first (batch / V) * V streams of the batch; returns how many it did (the rest go the
// usual way).
HWY_INLINE int apply_streams_in_lanes(const PackedLinear& L, int r0, int r1, int batch, const float* x, int ldx,
                                      float* y, int ldy, float* scratch) {
  const hn::ScalableTag<float> d;
  const int V = int(hn::Lanes(d)), done = batch / V * V;
  if (done == 0) return 0;
  const int kend = (L.in + kSoloLanes - 1) / kSoloLanes * kSoloLanes;  // dot8's last (zero-filled) vector
  // [done / V][kend][V]: each group's inputs contiguous (a stride of `done` floats between k
  // would map them onto a few L1 sets).
  float* xt = scratch;
  const size_t gstride = size_t(kend) * V;
  for (int b = 0; b < done; ++b) {
    const float* xb = x + size_t(b) * ldx;
    float* col = xt + size_t(b / V) * gstride + b % V;
    for (int k = 0; k < kend; ++k) col[size_t(k) * V] = k < L.in ? xb[k] : 0.f;
  }
  // Registers: S * 8 accumulators (32 vector registers on AVX-512, 16 on AVX2 and SSE4).
  constexpr int S = kSoloLanes == 8 && HWY_TARGET != HWY_AVX2 ? 3 : 1;
  // Results of 16 rows gathered, then written a stream at a time: 16 floats in a row each,
  // instead of a scattered store per (row, stream).
  constexpr int kRows = 16;
  HWY_ALIGN float tile[kRows][S * 16];
  const float* w = L.w32.data();
  auto groups = [&](auto s_tag, int g) {
    constexpr int G = decltype(s_tag)::value;
    for (int rb = r0; rb < r1; rb += kRows) {
      const int rows = std::min(kRows, r1 - rb);
      for (int r = 0; r < rows; ++r)
        row_x_streams<G>(w + size_t(rb + r) * L.stride, xt + size_t(g / V) * gstride, gstride, kend, tile[r]);
      for (int i = 0; i < G * V; ++i) {
        float* yr = y + size_t(g + i) * ldy + rb;
        for (int r = 0; r < rows; ++r) yr[r] = tile[r][i] + L.bias[rb + r];
      }
    }
  };
  int g = 0;
  for (; g + S * V <= done; g += S * V) groups(std::integral_constant<int, S>(), g);
  for (; g < done; g += V) groups(std::integral_constant<int, 1>(), g);
  return done;
}
#endif

// Decodes n (a multiple of kPad) weights to fp32: exact, so results equal the solo path.
template <class W>
HWY_INLINE void decode_rows(const W* w, size_t n, float* out) {
  const DW<W> d;
  for (size_t k = 0; k < n; k += hn::Lanes(d)) hn::StoreU(load_w(d, w + k), d, out + k);
}

template <class W>
HWY_INLINE void apply_typed(const PackedLinear& L, const W* w, int r0, int r1, int batch, const float* x, int ldx,
                            float* y, int ldy, float* scratch) {
  const int n = L.stride, in = L.in;
  const bool scaled = L.precision == Precision::int8 || L.precision == Precision::int16;
  auto finish = [&](int r, float acc) { return (scaled ? acc * L.scale[r] : acc) + L.bias[r]; };
  int r = r0;
  if (batch == 1) {  // eight independent FMA chains hide the FMA latency
    float acc[8];
    for (; r + 8 <= r1; r += 8) {
      dot8(w + size_t(r) * n, n, x, in, acc);
      for (int i = 0; i < 8; ++i) y[r + i] = finish(r + i, acc[i]);
    }
    for (; r < r1; ++r) y[r] = finish(r, dot1(w + size_t(r) * n, x, in));
    return;
  }
#ifdef TG_STREAMS_IN_LANES
  if constexpr (std::is_same_v<W, float>) {
    const int done = apply_streams_in_lanes(L, r0, r1, batch, x, ldx, y, ldy, scratch);
    x += size_t(done) * ldx, y += size_t(done) * ldy, batch -= done;
    if (batch == 0) return;
  }
#endif
  for (; r + 4 <= r1; r += 4) {
    const W* wr = w + size_t(r) * n;
    const float* wf;
    if constexpr (std::is_same_v<W, float>) {
      wf = wr;
    } else {
      decode_rows(wr, size_t(4) * n, scratch);
      wf = scratch;
    }
    int b = 0;
    float accs[3][4];
    for (; b + 3 <= batch; b += 3) {
      dot4x3<W>(wf, n, x + size_t(b) * ldx, size_t(ldx), L.in, accs);
      for (int s = 0; s < 3; ++s)
        for (int i = 0; i < 4; ++i) y[size_t(b + s) * ldy + r + i] = finish(r + i, accs[s][i]);
    }
    for (; b < batch; ++b) {
      dot4<W>(wf, n, x + size_t(b) * ldx, in, accs[0]);
      for (int i = 0; i < 4; ++i) y[size_t(b) * ldy + r + i] = finish(r + i, accs[0][i]);
    }
  }
  for (; r < r1; ++r)
    for (int b = 0; b < batch; ++b)
      y[size_t(b) * ldy + r] = finish(r, dot1(w + size_t(r) * n, x + size_t(b) * ldx, in));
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

void PackedLinear::apply(int batch, const float* x, int ldx, float* y, int ldy, float* scratch) const {
  HWY_DYNAMIC_DISPATCH(apply_packed)(*this, 0, out, batch, x, ldx, y, ldy, scratch);
}

void PackedLinear::apply_rows(int r0, int r1, int batch, const float* x, int ldx, float* y, int ldy,
                              float* scratch) const {
  if (r0 < 0 || r1 > out || r0 > r1 || r0 % kRowAlign != 0) fail("PackedLinear::apply_rows", "bad row range");
  HWY_DYNAMIC_DISPATCH(apply_packed)(*this, r0, r1, batch, x, ldx, y, ldy, scratch);
}

const char* dispatched_target() { return HWY_DYNAMIC_DISPATCH(target_name)(); }

}  // namespace detail

std::string simd_target() { return detail::dispatched_target(); }

}  // namespace transgesture
#endif  // HWY_ONCE
