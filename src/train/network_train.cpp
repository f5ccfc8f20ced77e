// Training passes of the model: each worker runs forward, loss and backward (BPTT through the
// GRU states and the output feedback) on its slice of the batch; gradients are summed in order.
#include <algorithm>


#include "train/network_impl.hpp"
#include "transgesture/error.hpp"
#include "util/parallel.hpp"

namespace transgesture {

using namespace nn;

namespace detail {

template <class T>
Worker<T>::Worker(const ModelConfig& c, int batch_, int steps_)
    : batch(batch_),
      steps(steps_),
      enc(c.input_dim, c.hidden, c.gru_layers, batch_, steps_, true),
      pre(c.output_dim, c.hidden, c.gru_layers, batch_, steps_, true) {
  const size_t n = size_t(batch) * steps;
  s.assign(n * c.hidden, 0);
  ds.assign(n * c.hidden, 0);
  for (auto* b : {&yhat, &y, &dyhat, &dout}) b->assign(n * c.output_dim, 0);
  mask.assign(n, 0);
}

template <class T>
void Packs<T>::pack(const ModelConfig& c, const Layout& L, const T* p, bool stepwise_pre,
                    bool backward) {
  const int H = c.hidden, D = c.output_dim, layers = c.gru_layers;
  enc.pack(p, L.enc, c.input_dim, H, layers, false, backward);
  pre.pack(p, L.pre, D, H, layers, stepwise_pre, backward);
  joint_f.pack_transposed(p + L.joint_w, D, H);
  if (backward) joint_b.pack_plain(p + L.joint_w, D, H);
}

namespace {

// Gathers rows [b0, b0+nb) of a [B,T,w] batch into time-major [T,nb,w].
template <class T>
void to_time_major(const T* src, int steps, int w, int b0, int nb, T* dst) {
  for (int t = 0; t < steps; ++t)
    for (int b = 0; b < nb; ++b)
      std::copy_n(src + (size_t(b0 + b) * steps + t) * w, w, dst + (size_t(t) * nb + b) * w);
}

template <class T>
void from_time_major(const T* src, int steps, int w, int b0, int nb, T* dst) {
  for (int t = 0; t < steps; ++t)
    for (int b = 0; b < nb; ++b)
      std::copy_n(src + (size_t(t) * nb + b) * w, w, dst + (size_t(b0 + b) * steps + t) * w);
}

// Feedback input of the prediction network at step t: 0, ground truth or own output.
template <class T>
void feed_input(Worker<T>& wk, int d, int t) {
  T* xt = wk.pre.row(wk.pre.x, t, d);
  if (t == 0) {
    std::fill_n(xt, size_t(wk.batch) * d, T(0));
    return;
  }
  for (int b = 0; b < wk.batch; ++b) {
    const auto& src = wk.mask[size_t(t) * wk.batch + b] ? wk.y : wk.yhat;
    std::copy_n(src.data() + (size_t(t - 1) * wk.batch + b) * d, d, xt + size_t(b) * d);
  }
}

template <class T>
void joint_forward(const ModelConfig& c, const Layout& L, const T* p, Worker<T>& wk, int t0,
                   int nt) {
  const size_t r0 = size_t(t0) * wk.batch, n = size_t(nt) * wk.batch, H = c.hidden;
  const T* e = wk.enc.e.data() + r0 * H;
  const T* q = wk.pre.e.data() + r0 * H;
  T* s = wk.s.data() + r0 * H;
  for (size_t i = 0; i < n * H; ++i) s[i] = e[i] + q[i];
  T* o = wk.yhat.data() + r0 * c.output_dim;
  if (nt == 1 && wk.packs)
    packed_gemm<T>(int(n), s, c.hidden, wk.packs->joint_f, o, c.output_dim, p + L.joint_b, false);
  else
    linear_forward<T>(int(n), c.hidden, c.output_dim, s, p + L.joint_w, p + L.joint_b, o);
  tanh_forward<T>(n * c.output_dim, o, o);
}

template <class T>
void joint_backward(const ModelConfig& c, const Layout& L, const T* p, Worker<T>& wk, int t0,
                    int nt) {
  const size_t r0 = size_t(t0) * wk.batch, n = size_t(nt) * wk.batch, D = c.output_dim;
  T* dout = wk.dout.data() + r0 * D;
  tanh_backward<T>(n * D, wk.yhat.data() + r0 * D, wk.dyhat.data() + r0 * D, dout);
  T* ds = wk.ds.data() + r0 * c.hidden;
  if (nt == 1 && wk.packs)
    packed_gemm<T>(int(n), dout, int(D), wk.packs->joint_b, ds, c.hidden, nullptr, false);
  else
    linear_backward_input<T>(int(n), c.hidden, c.output_dim, dout, p + L.joint_w, ds, false);
}

template <class T>
void forward(const ModelConfig& c, const Layout& L, const T* p, Worker<T>& wk, bool seq_pre) {
  wk.enc.forward_sequence(p, L.enc);
  if (seq_pre) {  // teacher forcing: the prediction network is not recurrent through yhat
    for (int t = 0; t < wk.steps; ++t) feed_input(wk, c.output_dim, t);
    wk.pre.forward_sequence(p, L.pre);
    joint_forward(c, L, p, wk, 0, wk.steps);
    return;
  }
  for (int t = 0; t < wk.steps; ++t) {
    feed_input(wk, c.output_dim, t);
    wk.pre.forward_step(p, L.pre, t);
    joint_forward(c, L, p, wk, t, 1);
  }
}

template <class T>
void backward(const ModelConfig& c, const Layout& L, const T* p, Worker<T>& wk, bool seq_pre) {
  const int D = c.output_dim, B = wk.batch;
  if (seq_pre) {
    joint_backward(c, L, p, wk, 0, wk.steps);
    wk.pre.backward_sequence(p, L.pre, wk.ds.data(), false);
  } else {
    wk.pre.begin_backward();
    for (int t = wk.steps - 1; t >= 0; --t) {
      joint_backward(c, L, p, wk, t, 1);
      bool any_fed = false;
      for (int b = 0; t > 0 && b < B; ++b) any_fed |= !wk.mask[size_t(t) * B + b];
      wk.pre.backward_step(p, L.pre, wk.ds.data(), t, any_fed);
      if (!any_fed) continue;
      // The input at t was yhat_{t-1} for these sequences: its gradient flows back.
      for (int b = 0; b < B; ++b) {
        if (wk.mask[size_t(t) * B + b]) continue;
        const T* g = wk.pre.row(wk.pre.dx, t, D) + size_t(b) * D;
        T* dst = wk.dyhat.data() + (size_t(t - 1) * B + b) * D;
        for (int d = 0; d < D; ++d) dst[d] += g[d];
      }
    }
  }
  wk.enc.backward_sequence(p, L.enc, wk.ds.data(), false);
  T* g = wk.grad.data();
  linear_backward_params<T>(wk.steps * B, c.hidden, D, wk.s.data(), wk.dout.data(),
                            g + L.joint_w, g + L.joint_b);
  wk.pre.backward_params(L.pre, wk.ds.data(), g);
  wk.enc.backward_params(L.enc, wk.ds.data(), g);
}

}  // namespace
}  // namespace detail

template <class T>
void Model<T>::set_threads(int workers, int blas_threads) {
  if (workers < 1 || workers > 64) fail("threads", "must be in [1, 64]");
  if (blas_threads < 1 || blas_threads > 64) fail("blas threads", "must be in [1, 64]");
  workers_n_ = workers;
  workers_.clear();
  nn::set_blas_threads(workers > 1 ? 1 : blas_threads);
}

template <class T>
nn::LossTerms Model<T>::evaluate(const T* x, const T* y, int batch, int steps,
                                 const uint8_t* mask, const nn::LossWeights& w, bool stepwise,
                                 bool backward, T* pred) {
  if (batch < 1) fail("batch", "must have at least one sequence");
  w.Validate();
  const auto scale = LossScale::of(batch, steps, cfg_.output_dim);
  const auto& L = *layout_;
  const bool seq_pre = !stepwise && std::all_of(mask, mask + size_t(batch) * steps,
                                                [](uint8_t m) { return m != 0; });
  const int nw = std::min(workers_n_, batch);
  if (int(workers_.size()) != nw) workers_.resize(nw);
  const int D = cfg_.output_dim;
  std::vector<LossSums> sums(nw);
  if (!packs_) packs_ = std::make_unique<detail::Packs<T>>();
  packs_->pack(cfg_, L, data_.data(), !seq_pre, backward);
  auto job = [&](int i) {
    const int b0 = batch * i / nw, nb = batch * (i + 1) / nw - b0;
    auto& wk = workers_[i];
    if (!wk || wk->batch != nb || wk->steps != steps)
      wk = std::make_unique<detail::Worker<T>>(cfg_, nb, steps);
    wk->packs = packs_.get();
    wk->enc.pk = &packs_->enc;
    wk->pre.pk = &packs_->pre;
    for (int t = 0; t < steps; ++t)
      std::copy_n(mask + size_t(t) * batch + b0, nb, wk->mask.data() + size_t(t) * nb);
    detail::to_time_major(x, steps, cfg_.input_dim, b0, nb, wk->enc.x.data());
    detail::to_time_major(y, steps, D, b0, nb, wk->y.data());
    detail::forward(cfg_, L, data_.data(), *wk, seq_pre);
    sums[i] = loss_forward_backward<T>(steps, nb, D, wk->yhat.data(), wk->y.data(), w, scale,
                                       backward ? wk->dyhat.data() : nullptr);
    if (pred) detail::from_time_major(wk->yhat.data(), steps, D, b0, nb, pred);
    if (!backward) return;
    wk->grad.assign(data_.size(), T(0));
    detail::backward(cfg_, L, data_.data(), *wk, seq_pre);
  };
  parallel_for(size_t(nw), nw, [&](size_t i) { job(int(i)); });
  LossSums total;
  for (const auto& s : sums) {  // fixed order: deterministic for a given thread count
    total.mse += s.mse;
    total.vel += s.vel;
    total.mean += s.mean;
    total.var += s.var;
  }
  if (backward)
    for (int i = 0; i < nw; ++i) {
      const T* g = workers_[i]->grad.data();
      for (size_t k = 0; k < grad_.size(); ++k) grad_[k] += g[k];
    }
  return finish_loss(total, w, scale);
}

template <class T>
nn::LossTerms Model<T>::forward_backward(const T* x, const T* y, int batch, int steps,
                                         Feedback f, const nn::LossWeights& w, double p,
                                         std::mt19937_64& rng) {
  const auto mask = make_feedback_mask(f, batch, steps, p, rng);
  return evaluate(x, y, batch, steps, mask.data(), w, false, true, nullptr);
}

template <class T>
nn::LossTerms Model<T>::forward_backward_masked(const T* x, const T* y, int batch, int steps,
                                                const uint8_t* mask, const nn::LossWeights& w,
                                                bool stepwise) {
  return evaluate(x, y, batch, steps, mask, w, stepwise, true, nullptr);
}

template <class T>
nn::LossTerms Model<T>::loss_only(const T* x, const T* y, int batch, int steps,
                                  const uint8_t* mask, const nn::LossWeights& w, T* pred) {
  return evaluate(x, y, batch, steps, mask, w, false, false, pred);
}

#define TG_INSTANTIATE(T)                                                                     \
  template struct detail::Worker<T>;                                                         \
  template struct detail::Packs<T>;                                                         \
  template void Model<T>::set_threads(int, int);                                             \
  template nn::LossTerms Model<T>::evaluate(const T*, const T*, int, int, const uint8_t*,    \
                                            const nn::LossWeights&, bool, bool, T*);         \
  template nn::LossTerms Model<T>::forward_backward(const T*, const T*, int, int, Feedback,  \
                                                    const nn::LossWeights&, double,          \
                                                    std::mt19937_64&);                       \
  template nn::LossTerms Model<T>::forward_backward_masked(                                  \
      const T*, const T*, int, int, const uint8_t*, const nn::LossWeights&, bool);           \
  template nn::LossTerms Model<T>::loss_only(const T*, const T*, int, int, const uint8_t*,   \
                                             const nn::LossWeights&, T*);
TG_INSTANTIATE(float)
TG_INSTANTIATE(double)
#undef TG_INSTANTIATE

}  // namespace transgesture
