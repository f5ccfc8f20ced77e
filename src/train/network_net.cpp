// One network of the model (encoder or prediction network) over a trace of T x B rows:
// forward and backward stages that run either over all steps at once (big GEMMs) or one step.
#include <algorithm>

#include "train/network_impl.hpp"

namespace transgesture::detail {

using namespace nn;

template <class T>
NetTrace<T>::NetTrace(int in_, int h_, int layers_, int batch_, int steps_, bool train)
    : in(in_), h(h_), layers(layers_), batch(batch_), steps(steps_) {
  const size_t n = size_t(batch) * steps;
  x.assign(n * in, 0);
  for (auto* b : {&a, &xhat_in, &u, &xhat_g, &v, &xhat_o, &e}) b->assign(n * h, 0);
  for (auto* b : {&rstd_in, &rstd_g, &rstd_o}) b->assign(n, 0);
  gh.assign(size_t(batch) * 3 * h, 0);
  gi.assign(layers, std::vector<T>(n * 3 * h, 0));
  gates.assign(layers, std::vector<T>(n * 3 * h, 0));
  ghn.assign(layers, std::vector<T>(n * h, 0));
  hs.assign(layers, std::vector<T>((n + batch) * h, 0));
  if (!train) return;
  for (auto* b : {&dc, &dv, &du, &da}) b->assign(n * h, 0);
  dx.assign(n * in, 0);
  dhout.assign(layers, std::vector<T>(n * h, 0));
  dgi.assign(layers, std::vector<T>(n * 3 * h, 0));
  dgh.assign(layers, std::vector<T>(n * 3 * h, 0));
  carry.assign(layers, std::vector<T>(size_t(batch) * h, 0));
}

template <class T>
void NetPacks<T>::pack(const T* p, const NetOffsets& o, int in, int h, int layers, bool all,
                       bool backward) {
  // Unused packs are emptied so that a stale one can never be used (see use()).
  auto pk = [](PackedMatrix<T>& m, bool want, bool plain, const T* w, int out, int inn) {
    if (!want) {
      m.k = m.n = 0;
      return;
    }
    plain ? m.pack_plain(w, out, inn) : m.pack_transposed(w, out, inn);
  };
  for (auto* v : {&whh_f, &whh_b, &wih_f, &wih_b}) v->resize(layers);
  for (int l = 0; l < layers; ++l) {
    pk(whh_f[l], true, false, p + o.gru[l].whh, 3 * h, h);
    pk(whh_b[l], backward, true, p + o.gru[l].whh, 3 * h, h);
    pk(wih_f[l], all, false, p + o.gru[l].wih, 3 * h, h);
    pk(wih_b[l], all && backward, true, p + o.gru[l].wih, 3 * h, h);
  }
  pk(fc_in_f, all, false, p + o.fc_in_w, h, in);
  pk(fc_out_f, all, false, p + o.fc_out_w, h, h);
  pk(fc_in_b, all && backward, true, p + o.fc_in_w, h, in);
  pk(fc_out_b, all && backward, true, p + o.fc_out_w, h, h);
}

// The packed weight if packs exist, this is a single step and it was packed; else null (BLAS).
template <class T>
static const PackedMatrix<T>* use(const NetPacks<T>* pk, const PackedMatrix<T> NetPacks<T>::*m,
                                  int nt) {
  if (!pk || nt != 1 || (pk->*m).k == 0) return nullptr;
  return &(pk->*m);
}
template <class T>
static const PackedMatrix<T>* use(const NetPacks<T>* pk,
                                  const std::vector<PackedMatrix<T>> NetPacks<T>::*m, int l,
                                  int nt) {
  if (!pk || nt != 1 || size_t(l) >= (pk->*m).size() || (pk->*m)[l].k == 0) return nullptr;
  return &(pk->*m)[l];
}

// y = x W^T + b through the packed weight for a single step, else one BLAS GEMM.
template <class T>
static void lin_fwd(const PackedMatrix<T>* pw, int n, int in, int out, const T* x, const T* w,
                    const T* b, T* y) {
  if (pw)
    packed_gemm<T>(n, x, in, *pw, y, out, b, false);
  else
    linear_forward<T>(n, in, out, x, w, b, y);
}

template <class T>
static void lin_bwd(const PackedMatrix<T>* pw, int n, int in, int out, const T* dy, const T* w,
                    T* dx, bool accumulate) {
  if (pw)
    packed_gemm<T>(n, dy, out, *pw, dx, in, nullptr, accumulate);
  else
    linear_backward_input<T>(n, in, out, dy, w, dx, accumulate);
}

template <class T>
void NetTrace<T>::forward_in(const T* p, const NetOffsets& o, int t0, int nt) {
  const int n = nt * batch;
  lin_fwd<T>(use(pk, &NetPacks<T>::fc_in_f, nt), n, in, h, row(x, t0, in), p + o.fc_in_w,
             p + o.fc_in_b, row(a, t0, h));
  layernorm_forward<T>(n, h, row(a, t0, h), p + o.ln_in_g, p + o.ln_in_b, row(xhat_in, t0, h),
                       rstd_in.data() + size_t(t0) * batch, row(u, t0, h));
}

template <class T>
void NetTrace<T>::forward_proj(const T* p, const NetOffsets& o, int l, int t0, int nt) {
  lin_fwd<T>(use(pk, &NetPacks<T>::wih_f, l, nt), nt * batch, h, 3 * h, layer_in(l, t0),
             p + o.gru[l].wih, p + o.gru[l].bih, row(gi[l], t0, 3 * h));
}

template <class T>
void NetTrace<T>::forward_recur(const T* p, const NetOffsets& o, int l, int t) {
  const T* hprev = row(hs[l], t, h);
  lin_fwd<T>(use(pk, &NetPacks<T>::whh_f, l, 1), batch, h, 3 * h, hprev, p + o.gru[l].whh,
             p + o.gru[l].bhh, gh.data());
  gru_cell_forward<T>(batch, h, row(gi[l], t, 3 * h), gh.data(), hprev, row(gates[l], t, 3 * h),
                      row(ghn[l], t, h), row(hs[l], t + 1, h));
}

template <class T>
void NetTrace<T>::forward_out(const T* p, const NetOffsets& o, int t0, int nt) {
  const int n = nt * batch;
  T* rows = row(a, t0, h);
  layernorm_forward<T>(n, h, row(hs[layers - 1], t0 + 1, h), p + o.ln_gru_g, p + o.ln_gru_b,
                       row(xhat_g, t0, h), rstd_g.data() + size_t(t0) * batch, row(v, t0, h));
  lin_fwd<T>(use(pk, &NetPacks<T>::fc_out_f, nt), n, h, h, row(v, t0, h), p + o.fc_out_w,
             p + o.fc_out_b, rows);
  layernorm_forward<T>(n, h, rows, p + o.ln_out_g, p + o.ln_out_b, row(xhat_o, t0, h),
                       rstd_o.data() + size_t(t0) * batch, row(e, t0, h));
}

template <class T>
void NetTrace<T>::forward_sequence(const T* p, const NetOffsets& o) {
  forward_in(p, o, 0, steps);
  for (int l = 0; l < layers; ++l) {
    forward_proj(p, o, l, 0, steps);
    for (int t = 0; t < steps; ++t) forward_recur(p, o, l, t);
  }
  forward_out(p, o, 0, steps);
}

template <class T>
void NetTrace<T>::forward_step(const T* p, const NetOffsets& o, int t) {
  forward_in(p, o, t, 1);
  for (int l = 0; l < layers; ++l) {
    forward_proj(p, o, l, t, 1);
    forward_recur(p, o, l, t);
  }
  forward_out(p, o, t, 1);
}

template <class T>
void NetTrace<T>::begin_backward() {
  for (auto& c : carry) std::fill(c.begin(), c.end(), T(0));
}

template <class T>
void NetTrace<T>::backward_out(const T* p, const NetOffsets& o, const T* de, int t0, int nt) {
  const int n = nt * batch;
  const size_t r0 = size_t(t0) * batch;
  layernorm_backward_input<T>(n, h, de + r0 * h, p + o.ln_out_g, row(xhat_o, t0, h),
                              rstd_o.data() + r0, row(dc, t0, h));
  lin_bwd<T>(use(pk, &NetPacks<T>::fc_out_b, nt), n, h, h, row(dc, t0, h), p + o.fc_out_w,
             row(dv, t0, h), false);
  layernorm_backward_input<T>(n, h, row(dv, t0, h), p + o.ln_gru_g, row(xhat_g, t0, h),
                              rstd_g.data() + r0, row(dhout[layers - 1], t0, h));
}

template <class T>
void NetTrace<T>::backward_recur(const T* p, const NetOffsets& o, int l, int t) {
  T* dh = row(dhout[l], t, h);
  T* c = carry[l].data();
  const size_t n = size_t(batch) * h;
  for (size_t i = 0; i < n; ++i) dh[i] += c[i];
  T* dgh_t = row(dgh[l], t, 3 * h);
  gru_cell_backward<T>(batch, h, dh, row(hs[l], t, h), row(gates[l], t, 3 * h),
                       row(ghn[l], t, h), row(dgi[l], t, 3 * h), dgh_t, c);
  lin_bwd<T>(use(pk, &NetPacks<T>::whh_b, l, 1), batch, h, 3 * h, dgh_t, p + o.gru[l].whh, c, true);
}

template <class T>
void NetTrace<T>::backward_proj(const T* p, const NetOffsets& o, int l, int t0, int nt) {
  lin_bwd<T>(use(pk, &NetPacks<T>::wih_b, l, nt), nt * batch, h, 3 * h,
             row(dgi[l], t0, 3 * h), p + o.gru[l].wih, layer_din(l, t0), false);
}

template <class T>
void NetTrace<T>::backward_in(const T* p, const NetOffsets& o, int t0, int nt, bool need_dx) {
  const int n = nt * batch;
  layernorm_backward_input<T>(n, h, row(du, t0, h), p + o.ln_in_g, row(xhat_in, t0, h),
                              rstd_in.data() + size_t(t0) * batch, row(da, t0, h));
  if (need_dx)
    lin_bwd<T>(use(pk, &NetPacks<T>::fc_in_b, nt), n, in, h, row(da, t0, h), p + o.fc_in_w,
               row(dx, t0, in), false);
}

template <class T>
void NetTrace<T>::backward_sequence(const T* p, const NetOffsets& o, const T* de, bool need_dx) {
  begin_backward();
  backward_out(p, o, de, 0, steps);
  for (int l = layers - 1; l >= 0; --l) {
    for (int t = steps - 1; t >= 0; --t) backward_recur(p, o, l, t);
    backward_proj(p, o, l, 0, steps);
  }
  backward_in(p, o, 0, steps, need_dx);
}

template <class T>
void NetTrace<T>::backward_step(const T* p, const NetOffsets& o, const T* de, int t,
                                bool need_dx) {
  backward_out(p, o, de, t, 1);
  for (int l = layers - 1; l >= 0; --l) {
    backward_recur(p, o, l, t);
    backward_proj(p, o, l, t, 1);
  }
  backward_in(p, o, t, 1, need_dx);
}

template <class T>
void NetTrace<T>::backward_params(const NetOffsets& o, const T* de, T* g) {
  const int n = steps * batch;
  linear_backward_params<T>(n, in, h, x.data(), da.data(), g + o.fc_in_w, g + o.fc_in_b);
  layernorm_backward_params<T>(n, h, du.data(), xhat_in.data(), g + o.ln_in_g, g + o.ln_in_b);
  for (int l = 0; l < layers; ++l) {
    linear_backward_params<T>(n, h, 3 * h, layer_in(l, 0), dgi[l].data(), g + o.gru[l].wih,
                              g + o.gru[l].bih);
    linear_backward_params<T>(n, h, 3 * h, hs[l].data(), dgh[l].data(), g + o.gru[l].whh,
                              g + o.gru[l].bhh);
  }
  layernorm_backward_params<T>(n, h, dv.data(), xhat_g.data(), g + o.ln_gru_g, g + o.ln_gru_b);
  linear_backward_params<T>(n, h, h, v.data(), dc.data(), g + o.fc_out_w, g + o.fc_out_b);
  layernorm_backward_params<T>(n, h, de, xhat_o.data(), g + o.ln_out_g, g + o.ln_out_b);
}

template struct NetPacks<float>;
template struct NetPacks<double>;
template struct NetTrace<float>;
template struct NetTrace<double>;

}  // namespace transgesture::detail
