// Inference kernels for streaming: AVX2 matrix-vector / small-batch products on packed
// weights (fp32, fp16 via F16C, int16 / int8 with a per-row scale), fp32 accumulation.
// One stream is bandwidth-bound on its ~1.75 M weights, so each row block is read once per
// step and applied to every stream of the batch while it sits in L1.
#include <immintrin.h>

#include <algorithm>
#include <cmath>

#include <Eigen/Core>

#include "infer/impl.hpp"
#include "transgesture/error.hpp"

namespace transgesture::detail {

namespace {

using AVec = Eigen::Map<Eigen::ArrayXf>;
using CAVec = Eigen::Map<const Eigen::ArrayXf>;

inline float hsum(__m256 v) {
  __m128 s = _mm_add_ps(_mm256_castps256_ps128(v), _mm256_extractf128_ps(v, 1));
  s = _mm_add_ps(s, _mm_movehl_ps(s, s));
  s = _mm_add_ss(s, _mm_movehdup_ps(s));
  return _mm_cvtss_f32(s);
}

inline __m256 load_w(const float* w) { return _mm256_loadu_ps(w); }
inline __m256 load_w(const uint16_t* w) {
  return _mm256_cvtph_ps(_mm_loadu_si128(reinterpret_cast<const __m128i*>(w)));
}
inline __m256 load_w(const int16_t* w) {
  return _mm256_cvtepi32_ps(_mm256_cvtepi16_epi32(_mm_loadu_si128(reinterpret_cast<const __m128i*>(w))));
}
inline __m256 load_w(const int8_t* w) {
  return _mm256_cvtepi32_ps(_mm256_cvtepi8_epi32(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(w))));
}

// acc[i] = dot(w_i, x) over n (multiple of 8) for `R` rows spaced `stride` apart.
template <int R, class W>
inline void dot_rows(const W* w, size_t stride, const float* x, int n, float* acc) {
  __m256 a[R];
  for (int i = 0; i < R; ++i) a[i] = _mm256_setzero_ps();
  for (int k = 0; k < n; k += 8) {
    const __m256 xv = _mm256_loadu_ps(x + k);
    for (int i = 0; i < R; ++i) a[i] = _mm256_fmadd_ps(load_w(w + i * stride + k), xv, a[i]);
  }
  for (int i = 0; i < R; ++i) acc[i] = hsum(a[i]);
}

// 4 rows x S streams: the same per-(row, stream) arithmetic as dot_rows<4> (one chain per
// row over k, then hsum), with each weight vector loaded once for all S streams.
template <int S>
inline void dot_rows_nx(const float* w, size_t stride, const float* const* x, int n, float (*acc)[4]) {
  __m256 a[S][4];
  for (int s = 0; s < S; ++s)
    for (int i = 0; i < 4; ++i) a[s][i] = _mm256_setzero_ps();
  for (int k = 0; k < n; k += 8) {
    __m256 xv[S];
    for (int s = 0; s < S; ++s) xv[s] = _mm256_loadu_ps(x[s] + k);
    for (int i = 0; i < 4; ++i) {
      const __m256 wv = _mm256_loadu_ps(w + i * stride + k);
      for (int s = 0; s < S; ++s) a[s][i] = _mm256_fmadd_ps(wv, xv[s], a[s][i]);
    }
  }
  for (int s = 0; s < S; ++s)
    for (int i = 0; i < 4; ++i) acc[s][i] = hsum(a[s][i]);
}

template <class W>
void decode_rows(const W* w, size_t n, float* out) {
  for (size_t k = 0; k < n; k += 8) _mm256_storeu_ps(out + k, load_w(w + k));
}

template <class W>
void apply_typed(const PackedLinear& L, const W* w, int batch, const float* x, int ldx, float* y,
                 int ldy, float* scratch) {
  const int n = L.stride;
  const bool scaled = L.precision == Precision::int8 || L.precision == Precision::int16;
  auto finish = [&](int r, float acc) {
    return (scaled ? acc * L.scale[r] : acc) + L.bias[r];
  };
  int r = 0;
  if (batch == 1) {
    // Eight independent FMA chains hide the FMA latency. Each row's arithmetic (one chain
    // over k, then hsum) is the same in every block shape, so this equals the batched path.
    float acc[8];
    for (; r + 8 <= L.out; r += 8) {
      dot_rows<8>(w + size_t(r) * n, n, x, n, acc);
      for (int i = 0; i < 8; ++i) y[r + i] = finish(r + i, acc[i]);
    }
    for (; r < L.out; ++r) {
      dot_rows<1>(w + size_t(r) * n, n, x, n, acc);
      y[r] = finish(r, acc[0]);
    }
    return;
  }
  for (; r + 4 <= L.out; r += 4) {
    const W* wr = w + size_t(r) * n;
    float acc[4];
    const float* wf;
    if constexpr (std::is_same_v<W, float>) {
      wf = wr;
    } else {
      decode_rows(wr, size_t(4) * n, scratch);  // exact, so results equal the solo path
      wf = scratch;
    }
    int b = 0;
    float accs[3][4];
    for (; b + 3 <= batch; b += 3) {
      const float* xs[3] = {x + size_t(b) * ldx, x + size_t(b + 1) * ldx, x + size_t(b + 2) * ldx};
      dot_rows_nx<3>(wf, n, xs, n, accs);
      for (int s = 0; s < 3; ++s)
        for (int i = 0; i < 4; ++i) y[size_t(b + s) * ldy + r + i] = finish(r + i, accs[s][i]);
    }
    for (; b < batch; ++b) {
      dot_rows<4>(wf, n, x + size_t(b) * ldx, n, acc);
      for (int i = 0; i < 4; ++i) y[size_t(b) * ldy + r + i] = finish(r + i, acc[i]);
    }
  }
  for (; r < L.out; ++r)
    for (int b = 0; b < batch; ++b) {
      float acc;
      dot_rows<1>(w + size_t(r) * n, n, x + size_t(b) * ldx, n, &acc);
      y[size_t(b) * ldy + r] = finish(r, acc);
    }
}

// LayerNorm as nn::layernorm_forward (double statistics, eps 1e-5), in place allowed.
void layernorm(int batch, int h, const float* x, const float* g, const float* bta, float* y) {
  for (int b = 0; b < batch; ++b) {
    const float* xr = x + size_t(b) * h;
    float* yr = y + size_t(b) * h;
    double mean = 0, var = 0;
    for (int j = 0; j < h; ++j) mean += xr[j];
    mean /= h;
    for (int j = 0; j < h; ++j) var += (xr[j] - mean) * (xr[j] - mean);
    var /= h;
    const float rs = float(1.0 / std::sqrt(var + 1e-5)), m = float(mean);
    for (int j = 0; j < h; ++j) yr[j] = (xr[j] - m) * rs * g[j] + bta[j];
  }
}

// GRU cell in place on hstate [B,H] from gi (overwritten with the gates), gh [B,3H].
void gru_cell(int batch, int h, float* gi, const float* gh, float* hs) {
  for (int b = 0; b < batch; ++b) {
    float* i3 = gi + size_t(b) * 3 * h;
    const float* h3 = gh + size_t(b) * 3 * h;
    AVec hp(hs + size_t(b) * h, h), r(i3, h), z(i3 + h, h), nn(i3 + 2 * h, h);
    CAVec ghr(h3, h), ghz(h3 + h, h), ghn(h3 + 2 * h, h);
    r = (r + ghr).logistic();
    z = (z + ghz).logistic();
    nn = (nn + r * ghn).tanh();
    hp = (1.f - z) * nn + z * hp;
  }
}

void net_step(const PackedNet& n, BatchBuffers& b, int B, const float* x, std::vector<std::vector<float>>& hs,
              float* e) {
  const int H = n.h;
  float* sc = b.scratch.data();
  n.fc_in.apply(B, x, n.in_stride, b.a.data(), H, sc);
  layernorm(B, H, b.a.data(), n.ln_in_g.data(), n.ln_in_b.data(), b.u.data());
  const float* in = b.u.data();
  for (int l = 0; l < n.layers; ++l) {
    n.wih[l].apply(B, in, H, b.gi.data(), 3 * H, sc);
    n.whh[l].apply(B, hs[l].data(), H, b.gh.data(), 3 * H, sc);
    gru_cell(B, H, b.gi.data(), b.gh.data(), hs[l].data());
    in = hs[l].data();
  }
  layernorm(B, H, in, n.ln_gru_g.data(), n.ln_gru_b.data(), b.u.data());
  n.fc_out.apply(B, b.u.data(), H, b.a.data(), H, sc);
  layernorm(B, H, b.a.data(), n.ln_out_g.data(), n.ln_out_b.data(), e);
}

int pad8(int n) { return (n + 7) / 8 * 8; }

}  // namespace

PackedLinear::PackedLinear(const float* w, const float* b, int out_, int in_, Precision p)
    : in(in_), out(out_), stride(pad8(in_)), precision(p), bias(b, b + out_) {
  const size_t n = size_t(out) * stride;
  std::vector<float> padded(n, 0.f);
  for (int r = 0; r < out; ++r) std::copy_n(w + size_t(r) * in, in, padded.data() + size_t(r) * stride);
  if (p == Precision::fp32) {
    w32 = std::move(padded);
  } else if (p == Precision::fp16) {
    w16.resize(n);
    for (size_t k = 0; k < n; k += 8)
      _mm_storeu_si128(reinterpret_cast<__m128i*>(w16.data() + k),
                       _mm256_cvtps_ph(_mm256_loadu_ps(padded.data() + k), _MM_FROUND_TO_NEAREST_INT));
  } else {
    const float q = p == Precision::int8 ? 127.f : 32767.f;
    (p == Precision::int8 ? w8.resize(n) : wi16.resize(n));
    scale.resize(out);
    for (int r = 0; r < out; ++r) {
      const float* row = padded.data() + size_t(r) * stride;
      float m = 0;
      for (int k = 0; k < stride; ++k) m = std::max(m, std::abs(row[k]));
      scale[r] = m > 0 ? m / q : 1.f;
      for (int k = 0; k < stride; ++k) {
        const long v = std::lrint(std::clamp(row[k] / scale[r], -q, q));
        if (p == Precision::int8) w8[size_t(r) * stride + k] = int8_t(v);
        else wi16[size_t(r) * stride + k] = int16_t(v);
      }
    }
  }
}

void PackedLinear::apply(int batch, const float* x, int ldx, float* y, int ldy, float* scratch) const {
  switch (precision) {
    case Precision::fp32: return apply_typed(*this, w32.data(), batch, x, ldx, y, ldy, scratch);
    case Precision::fp16: return apply_typed(*this, w16.data(), batch, x, ldx, y, ldy, scratch);
    case Precision::int16: return apply_typed(*this, wi16.data(), batch, x, ldx, y, ldy, scratch);
    case Precision::int8: return apply_typed(*this, w8.data(), batch, x, ldx, y, ldy, scratch);
  }
}

size_t PackedLinear::bytes() const {
  return w32.size() * 4 + (w16.size() + wi16.size()) * 2 + w8.size() + (scale.size() + bias.size()) * 4;
}

size_t PackedModel::bytes() const {
  size_t s = joint.bytes();
  for (const PackedNet* n : {&enc, &pre}) {
    s += n->fc_in.bytes() + n->fc_out.bytes();
    for (int l = 0; l < n->layers; ++l) s += n->wih[l].bytes() + n->whh[l].bytes();
  }
  return s;
}

PackedModel pack_model(const ModelBundle& model, Precision p) {
  // The flat weights in the layout's offsets (the same layout the model file was read into).
  const Layout L = Layout::of(model.config);
  const float* w = model.weights.data();
  const ModelConfig& c = model.config;
  const int H = c.hidden;
  auto vec = [&](size_t off) { return std::vector<float>(w + off, w + off + H); };
  auto make = [&](const NetOffsets& o, int in) {
    PackedNet n;
    n.in = in;
    n.in_stride = pad8(in);
    n.h = H;
    n.layers = c.gru_layers;
    n.fc_in = PackedLinear(w + o.fc_in_w, w + o.fc_in_b, H, in, p);
    n.fc_out = PackedLinear(w + o.fc_out_w, w + o.fc_out_b, H, H, p);
    for (const NetOffsets::Gru& g : o.gru) {
      n.wih.emplace_back(w + g.wih, w + g.bih, 3 * H, H, p);
      n.whh.emplace_back(w + g.whh, w + g.bhh, 3 * H, H, p);
    }
    n.ln_in_g = vec(o.ln_in_g), n.ln_in_b = vec(o.ln_in_b);
    n.ln_gru_g = vec(o.ln_gru_g), n.ln_gru_b = vec(o.ln_gru_b);
    n.ln_out_g = vec(o.ln_out_g), n.ln_out_b = vec(o.ln_out_b);
    return n;
  };
  PackedModel m;
  m.h = H;
  m.d = c.output_dim;
  m.enc = make(L.enc, c.input_dim);
  m.pre = make(L.pre, c.output_dim);
  m.joint = PackedLinear(w + L.joint_w, w + L.joint_b, c.output_dim, H, p);
  return m;
}

BatchBuffers::BatchBuffers(const PackedModel& m, int cap_) : cap(cap_) {
  if (cap < 1) fail("StepBatch", "capacity must be at least 1");
  const size_t B = cap, H = m.h;
  active.reserve(B);
  x_enc.assign(B * m.enc.in_stride, 0.f);
  x_pre.assign(B * m.pre.in_stride, 0.f);
  for (auto* v : {&a, &u, &e_enc, &e_pre}) v->assign(B * H, 0.f);
  gi.assign(B * 3 * H, 0.f);
  gh.assign(B * 3 * H, 0.f);
  out.assign(B * m.d, 0.f);
  scratch.assign(4 * size_t(std::max({m.enc.in_stride, m.pre.in_stride, int(H)})), 0.f);
  h_enc.assign(m.enc.layers, std::vector<float>(B * H, 0.f));
  h_pre.assign(m.pre.layers, std::vector<float>(B * H, 0.f));
}

void packed_step(const PackedModel& m, BatchBuffers& b, int B) {
  net_step(m.enc, b, B, b.x_enc.data(), b.h_enc, b.e_enc.data());
  net_step(m.pre, b, B, b.x_pre.data(), b.h_pre, b.e_pre.data());
  const size_t n = size_t(B) * m.h;
  for (size_t i = 0; i < n; ++i) b.e_enc[i] += b.e_pre[i];
  m.joint.apply(B, b.e_enc.data(), m.h, b.out.data(), m.d, b.scratch.data());
  AVec o(b.out.data(), Eigen::Index(B) * m.d);
  o = o.tanh();
}

}  // namespace transgesture::detail
