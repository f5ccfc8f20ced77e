// The packed network: weights packed once (in row blocks, fp16 / int16 / int8 quantised), and
// one batched step (the products are the run-time dispatched kernels of kernels.cpp; the
// gates and LayerNorm are plain code, the same on every CPU).
#include <algorithm>
#include <cmath>
#include <cstring>

#include <Eigen/Core>

#include "infer/impl.hpp"
#include "transgesture/error.hpp"

namespace transgesture::detail {

namespace {

using AVec = Eigen::Map<Eigen::ArrayXf>;
using CAVec = Eigen::Map<const Eigen::ArrayXf>;

// sum over j of (x[j] - c)^p, p = 1 or 2, in double over 8 interleaved partial sums: one
// serial chain of 2h additions was most of LayerNorm's time; the order is fixed, so every
// path (solo, batched, offline) still gets the same bits.
template <int p>
double partial_sums(const float* x, int h, double c) {
  double s[8] = {0, 0, 0, 0, 0, 0, 0, 0};
  int j = 0;
  for (; j + 8 <= h; j += 8)
    for (int k = 0; k < 8; ++k) {
      const double d = double(x[j + k]) - c;
      s[k] += p == 1 ? d : d * d;
    }
  for (; j < h; ++j) s[j % 8] += p == 1 ? double(x[j]) - c : (double(x[j]) - c) * (double(x[j]) - c);
  return ((s[0] + s[4]) + (s[1] + s[5])) + ((s[2] + s[6]) + (s[3] + s[7]));
}

// LayerNorm as nn::layernorm_forward (double statistics, eps 1e-5), in place allowed.
void layernorm(int batch, int h, const float* x, const float* g, const float* bta, float* y) {
  for (int b = 0; b < batch; ++b) {
    const float* xr = x + size_t(b) * h;
    float* yr = y + size_t(b) * h;
    const double mean = partial_sums<1>(xr, h, 0.0) / h;
    const double var = partial_sums<2>(xr, h, mean) / h;
    const float rs = float(1.0 / std::sqrt(var + 1e-5)), m = float(mean);
    for (int j = 0; j < h; ++j) yr[j] = (xr[j] - m) * rs * g[j] + bta[j];
  }
}

// y = L x on this thread, or shared by rows with the RowSplit's worker.
void product(RowSplit* rows, const PackedLinear& L, int B, const float* x, int ldx, float* y, int ldy, float* sc) {
  if (rows) rows->apply(L, B, x, ldx, y, ldy, sc);
  else L.apply(B, x, ldx, y, ldy, sc);
}

// The last layer's whh h of one stream, its rows [t.split, 3H) taken from the worker's job.
const float* last_whh(EncoderThread& t, const PackedLinear& whh, const float* h, float* sc) {
  whh.apply_rows(0, t.split, 1, h, whh.in, t.gh_pre.data(), whh.out, sc);
  if (!t.gh_ready.load(std::memory_order_acquire)) t.worker.wait();  // not started or not there yet
  return t.gh_pre.data();
}

// ahead: the prediction net on one stream beside its EncoderThread (see there).
void net_step(const PackedNet& n, NetScratch& b, int B, const float* x, std::vector<std::vector<float>>& hs,
              float* e, RowSplit* rows = nullptr, EncoderThread* ahead = nullptr) {
  const int H = n.h;
  float* sc = b.scratch.data();
  product(rows, n.fc_in, B, x, n.in, b.a.data(), H, sc);
  layernorm(B, H, b.a.data(), n.ln_in_g.data(), n.ln_in_b.data(), b.u.data());
  const float* in = b.u.data();
  for (int l = 0; l < n.layers; ++l) {
    product(rows, n.wih[l], B, in, H, b.gi.data(), 3 * H, sc);
    const float* gh = b.gh.data();
    if (ahead && l == n.layers - 1) gh = last_whh(*ahead, n.whh[l], hs[l].data(), sc);
    else product(rows, n.whh[l], B, hs[l].data(), H, b.gh.data(), 3 * H, sc);
    gru_cell(B, H, b.gi.data(), gh, hs[l].data());
    in = hs[l].data();
  }
  layernorm(B, H, in, n.ln_gru_g.data(), n.ln_gru_b.data(), b.u.data());
  product(rows, n.fc_out, B, b.u.data(), H, b.a.data(), H, sc);
  layernorm(B, H, b.a.data(), n.ln_out_g.data(), n.ln_out_b.data(), e);
}

void encoder_job(void* p) {
  auto& t = *static_cast<EncoderThread*>(p);
  const PackedLinear& whh = t.model->pre.whh.back();
  const float* h = t.b->h_pre.back().data();
  if (t.split < whh.out) whh.apply_rows(t.split, whh.out, 1, h, whh.in, t.gh_pre.data(), whh.out, t.s.scratch.data());
  t.gh_ready.store(true, std::memory_order_release);
  net_step(t.model->enc, t.s, 1, t.b->x_enc.data(), t.b->h_enc, t.b->e_enc.data());
}

}  // namespace

// IEEE binary16, round to nearest even (what F16C's cvtps_ph does), the same on every CPU.
uint16_t f16_from_f32(float f) {
  uint32_t x;
  std::memcpy(&x, &f, 4);
  const uint16_t sign = uint16_t((x >> 16) & 0x8000);
  x &= 0x7fffffffu;
  if (x > 0x7f800000u) return sign | 0x7e00;  // NaN
  if (x >= 0x477ff000u) return sign | 0x7c00;  // >= 65520 (or inf): inf
  if (x < 0x38800000u) {                       // below 2^-14: subnormal half, exact * 2^24
    float a;
    std::memcpy(&a, &x, 4);
    return sign | uint16_t(std::lrint(a * 16777216.f));
  }
  uint32_t h = (x - 0x38000000u) >> 13;  // rebias 127 -> 15, drop 13 mantissa bits
  const uint32_t rest = x & 0x1fffu;
  if (rest > 0x1000u || (rest == 0x1000u && (h & 1))) ++h;  // a carry into the exponent is right
  return uint16_t(sign | h);
}

PackedLinear::PackedLinear(const float* w, const float* b, int out_, int in_, Precision p)
    : in(in_), out(out_), precision(p), scale(size_t(blocks()) * kBlock, 1.f), bias(scale.size(), 0.f) {
  std::copy_n(b, out, bias.begin());
  const float q = p == Precision::int8 ? 127.f : p == Precision::int16 ? 32767.f : 0.f;  // 0: not quantised
  for (int r = 0; r < out && q > 0; ++r) {
    float m = 0;
    for (int k = 0; k < in; ++k) m = std::max(m, std::abs(w[size_t(r) * in + k]));
    scale[r] = m > 0 ? m / q : 1.f;
  }
  const size_t n = size_t(blocks()) * kBlock * in;  // [blocks][in][kBlock], zero rows past out
  if (p == Precision::fp32) w32.resize(n);
  else if (p == Precision::fp16) w16.resize(n);
  else if (p == Precision::int16) wi16.resize(n);
  else w8.resize(n);
  for (int r = 0; r < out; ++r)
    for (int k = 0; k < in; ++k) {
      const float v = w[size_t(r) * in + k];
      const size_t i = index(r, k);
      if (p == Precision::fp32) w32[i] = v;
      else if (p == Precision::fp16) w16[i] = f16_from_f32(v);
      else {
        const long iv = std::lrint(std::clamp(v / scale[r], -q, q));
        if (p == Precision::int8) w8[i] = int8_t(iv);
        else wi16[i] = int16_t(iv);
      }
    }
}

size_t PackedLinear::bytes() const {
  const size_t scales = precision == Precision::int8 || precision == Precision::int16 ? scale.size() : 0;
  return w32.size() * 4 + (w16.size() + wi16.size()) * 2 + w8.size() + (scales + bias.size()) * 4;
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

NetScratch::NetScratch(const PackedModel& m, int cap) {
  const size_t B = cap, H = m.h;
  a.assign(B * H, 0.f);
  u.assign(B * H, 0.f);
  gi.assign(B * 3 * H, 0.f);
  gh.assign(B * 3 * H, 0.f);
  scratch.assign(PackedLinear::scratch_floats(std::max({m.enc.in, m.pre.in, m.h}), cap), 0.f);
}

BatchBuffers::BatchBuffers(const PackedModel& m, int cap_, int threads) : cap(cap_), s(m, std::max(cap_, 1)) {
  if (cap < 1) fail("StepBatch", "capacity must be at least 1");
  const size_t B = cap, H = m.h;
  active.reserve(B);
  x_enc.assign(B * m.enc.in, 0.f);
  x_pre.assign(B * m.pre.in, 0.f);
  e_enc.assign(B * H, 0.f);
  e_pre.assign(B * H, 0.f);
  out.assign(B * m.d, 0.f);
  h_enc.assign(m.enc.layers, std::vector<float>(B * H, 0.f));
  h_pre.assign(m.pre.layers, std::vector<float>(B * H, 0.f));
  if (threads == 2) enc_thread = std::make_unique<EncoderThread>(m);
}
BatchBuffers::~BatchBuffers() = default;

EncoderThread::EncoderThread(const PackedModel& m) : s(m, 1), model(&m), gh_pre(size_t(3) * m.h, 0.f) {
  constexpr int A = PackedLinear::kRowAlign;
  split = std::min(3 * m.h, (2 * m.h + A - 1) / A * A);  // the n gate's rows, whole blocks
}

void packed_step(const PackedModel& m, BatchBuffers& b, int B) {
  EncoderThread* t = b.e_enc_given || b.rows || B != 1 ? nullptr : b.enc_thread.get();
  if (b.e_enc_given) {
    std::copy_n(b.e_enc_given, size_t(B) * m.h, b.e_enc.data());
  } else if (t) {
    t->b = &b;
    t->gh_ready.store(false, std::memory_order_relaxed);  // published by the post
    t->worker.post(encoder_job, t);
  } else {
    net_step(m.enc, b.s, B, b.x_enc.data(), b.h_enc, b.e_enc.data(), b.rows);
  }
  net_step(m.pre, b.s, B, b.x_pre.data(), b.h_pre, b.e_pre.data(), b.rows, t);
  if (t) t->worker.wait();  // rethrows what the encoder threw
  const size_t n = size_t(B) * m.h;
  for (size_t i = 0; i < n; ++i) b.e_enc[i] += b.e_pre[i];
  product(b.rows, m.joint, B, b.e_enc.data(), m.h, b.out.data(), m.d, b.s.scratch.data());
  AVec o(b.out.data(), Eigen::Index(B) * m.d);
  o = o.tanh();
}

EncoderBuffers::EncoderBuffers(const PackedModel& m, int cap_) : cap(cap_) {
  const size_t H = m.h;
  p0.assign(cap * H, 0.f);
  p1.assign(cap * H, 0.f);
  gi.assign(cap * 3 * H, 0.f);
  gh.assign(3 * H, 0.f);
  scratch.assign(PackedLinear::scratch_floats(std::max(m.enc.in, m.h), cap), 0.f);
  h.assign(m.enc.layers, std::vector<float>(H, 0.f));
}

void encode_frames(const PackedModel& m, EncoderBuffers& eb, int T, const float* x, float* e, RowSplit* rows) {
  const PackedNet& n = m.enc;
  const int H = n.h;
  float* sc = eb.scratch.data();
  float *in = eb.p0.data(), *out = eb.p1.data();  // [T, H] each, in turn input and output
  product(rows, n.fc_in, T, x, n.in, out, H, sc);
  layernorm(T, H, out, n.ln_in_g.data(), n.ln_in_b.data(), in);
  for (int l = 0; l < n.layers; ++l) {
    product(rows, n.wih[l], T, in, H, eb.gi.data(), 3 * H, sc);  // all frames' input gates at once
    float* hs = eb.h[l].data();
    for (int t = 0; t < T; ++t) {
      product(rows, n.whh[l], 1, hs, H, eb.gh.data(), 3 * H, sc);
      gru_cell(1, H, eb.gi.data() + size_t(t) * 3 * H, eb.gh.data(), hs);
      std::copy_n(hs, H, out + size_t(t) * H);
    }
    std::swap(in, out);
  }
  layernorm(T, H, in, n.ln_gru_g.data(), n.ln_gru_b.data(), out);
  product(rows, n.fc_out, T, out, H, in, H, sc);
  layernorm(T, H, in, n.ln_out_g.data(), n.ln_out_b.data(), e);
}

RowSplit::RowSplit(const PackedModel& m, int cap)
    : scratch_(PackedLinear::scratch_floats(std::max({m.enc.in, m.pre.in, m.h}), cap), 0.f) {}

void RowSplit::run(void* self) {
  auto& r = *static_cast<RowSplit*>(self);
  r.L_->apply_rows(r.split_, r.L_->out, r.batch_, r.x_, r.ldx_, r.y_, r.ldy_, r.scratch_.data());
}

void RowSplit::apply(const PackedLinear& L, int batch, const float* x, int ldx, float* y, int ldy, float* scratch) {
  constexpr int A = PackedLinear::kRowAlign;
  const int split = ((L.out + 1) / 2 + A - 1) / A * A;  // half the rows, whole blocks
  if (split >= L.out) return L.apply(batch, x, ldx, y, ldy, scratch);
  L_ = &L, split_ = split, batch_ = batch, x_ = x, ldx_ = ldx, y_ = y, ldy_ = ldy;
  worker_.post(run, this);
  L.apply_rows(0, split, batch, x, ldx, y, ldy, scratch);
  worker_.wait();  // rethrows what the worker threw
}

}  // namespace transgesture::detail
