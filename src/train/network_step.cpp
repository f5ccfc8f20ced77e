// Inference: one frame for B independent streams with caller-owned state, and free-running
// generation of a whole sequence built on it.
#include <algorithm>

#include "train/network_impl.hpp"
#include "transgesture/error.hpp"

namespace transgesture {

using namespace nn;

template <class T>
StreamState<T>::StreamState(const ModelConfig& c, int batch_) : batch(batch_) {
  c.Validate();
  if (batch < 1) fail("stream batch", "must be at least 1");
  const size_t h = size_t(c.gru_layers) * batch * c.hidden;
  enc_h.assign(h, 0);
  pre_h.assign(h, 0);
  y_prev.assign(size_t(batch) * c.output_dim, 0);
}

template <class T>
void StreamState<T>::reset() {
  std::fill(enc_h.begin(), enc_h.end(), T(0));
  std::fill(pre_h.begin(), pre_h.end(), T(0));
  std::fill(y_prev.begin(), y_prev.end(), T(0));
}

namespace detail {
template <class T>
StepBuffers<T>::StepBuffers(const ModelConfig& c, int batch)
    : enc(c.input_dim, c.hidden, c.gru_layers, batch, 1, false),
      pre(c.output_dim, c.hidden, c.gru_layers, batch, 1, false),
      s(size_t(batch) * c.hidden, 0),
      out(size_t(batch) * c.output_dim, 0) {}

namespace {
// Runs one step of a network whose GRU states live in `state` ([layers, B, H]).
template <class T>
void net_step(NetTrace<T>& tr, const T* p, const NetOffsets& o, std::vector<T>& state) {
  const size_t n = size_t(tr.batch) * tr.h;
  for (int l = 0; l < tr.layers; ++l) std::copy_n(state.data() + l * n, n, tr.hs[l].data());
  tr.forward_step(p, o, 0);
  for (int l = 0; l < tr.layers; ++l) std::copy_n(tr.hs[l].data() + n, n, state.data() + l * n);
}
}  // namespace
}  // namespace detail

template <class T>
StepWorkspace<T>::StepWorkspace(const ModelConfig& c, int batch)
    : buf_(std::make_unique<detail::StepBuffers<T>>(c, batch)) {}
template <class T>
StepWorkspace<T>::~StepWorkspace() = default;
template <class T>
StepWorkspace<T>::StepWorkspace(StepWorkspace&&) noexcept = default;
template <class T>
int StepWorkspace<T>::batch() const {
  return buf_->enc.batch;
}

template <class T>
void Model<T>::step(const T* x, StreamState<T>& st, StepWorkspace<T>& ws, T* y) const {
  auto& b = ws.buffers();
  const int B = b.enc.batch, H = cfg_.hidden, D = cfg_.output_dim;
  if (st.batch != B || b.enc.h != H || b.enc.in != cfg_.input_dim || b.pre.in != D ||
      st.y_prev.size() != size_t(B) * D)
    fail("Model::step", "stream state or workspace was made for another batch or model");
  const auto& L = *layout_;
  std::copy_n(x, size_t(B) * cfg_.input_dim, b.enc.x.data());
  std::copy_n(st.y_prev.data(), size_t(B) * D, b.pre.x.data());
  detail::net_step(b.enc, data_.data(), L.enc, st.enc_h);
  detail::net_step(b.pre, data_.data(), L.pre, st.pre_h);
  const size_t n = size_t(B) * H;
  for (size_t i = 0; i < n; ++i) b.s[i] = b.enc.e[i] + b.pre.e[i];
  linear_forward<T>(B, H, D, b.s.data(), data_.data() + L.joint_w, data_.data() + L.joint_b,
                    b.out.data());
  tanh_forward<T>(size_t(B) * D, b.out.data(), b.out.data());
  std::copy(b.out.begin(), b.out.end(), st.y_prev.begin());
  std::copy(b.out.begin(), b.out.end(), y);
}

template <class T>
std::vector<T> Model<T>::run(const T* x, int steps) const {
  if (steps < 0) fail("Model::run", "negative number of steps");
  StreamState<T> st(cfg_, 1);
  StepWorkspace<T> ws(cfg_, 1);
  std::vector<T> out(size_t(steps) * cfg_.output_dim);
  for (int t = 0; t < steps; ++t)
    step(x + size_t(t) * cfg_.input_dim, st, ws, out.data() + size_t(t) * cfg_.output_dim);
  return out;
}

#define TG_INSTANTIATE(T)                                                             \
  template struct StreamState<T>;                                                    \
  template struct detail::StepBuffers<T>;                                            \
  template class StepWorkspace<T>;                                                   \
  template void Model<T>::step(const T*, StreamState<T>&, StepWorkspace<T>&, T*) const; \
  template std::vector<T> Model<T>::run(const T*, int) const;
TG_INSTANTIATE(float)
TG_INSTANTIATE(double)
#undef TG_INSTANTIATE

}  // namespace transgesture
