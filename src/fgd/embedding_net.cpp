#include "fgd/embedding_net.hpp"

#include <algorithm>
#include <cmath>
#include <random>

#include "nn/nn.hpp"
#include "transgesture/error.hpp"
#include "util/random.hpp"

namespace transgesture::fgd {

namespace {

// Appends layers while tracking the per-sample shape [c, l] and the flat offsets.
template <class T>
struct Builder {
  std::vector<Layer>& layers;
  std::vector<TensorInfo>& params;
  std::vector<TensorInfo>& buffers;
  int c, l;
  size_t np = 0, nb = 0;

  size_t param(const std::string& name, std::vector<int64_t> shape) {
    size_t n = 1;
    for (int64_t s : shape) n *= static_cast<size_t>(s);
    params.push_back({name, std::move(shape), np, n});
    np += n;
    return np - n;
  }
  size_t buffer(const std::string& name, int64_t n) {
    buffers.push_back({name, {n}, nb, static_cast<size_t>(n)});
    nb += static_cast<size_t>(n);
    return nb - static_cast<size_t>(n);
  }
  void conv(const std::string& name, int cout, int k, int stride, bool transpose) {
    Layer L{transpose ? LayerKind::ConvTranspose : LayerKind::Conv, name, c, l, cout, 0, {c, cout, k, stride, 0}};
    L.out_l = transpose ? L.conv.transpose_len(l) : L.conv.conv_len(l);
    if (L.out_l < 1) fail("EmbeddingNet", "window too short for layer " + name);
    L.w = param(name + ".weight", transpose ? std::vector<int64_t>{c, cout, k} : std::vector<int64_t>{cout, c, k});
    L.b = param(name + ".bias", {cout});
    layers.push_back(L);
    c = cout, l = L.out_l;
  }
  // Linear on the flattened sample; the output is viewed as [out_c, out_l].
  void linear(const std::string& name, int out_c, int out_l = 1) {
    Layer L{LayerKind::Linear, name, c, l, out_c, out_l, {}};
    L.w = param(name + ".weight", {out_c * out_l, c * l});
    L.b = param(name + ".bias", {out_c * out_l});
    layers.push_back(L);
    c = out_c, l = out_l;
  }
  void batchnorm(const std::string& name) {
    Layer L{LayerKind::BatchNorm, name, c, l, c, l, {}};
    L.w = param(name + ".weight", {c});
    L.b = param(name + ".bias", {c});
    L.rm = buffer(name + ".running_mean", c);
    L.rv = buffer(name + ".running_var", c);
    layers.push_back(L);
  }
  void leaky(double slope) {
    Layer L{LayerKind::LeakyRelu, "", c, l, c, l, {}};
    L.slope = slope;
    layers.push_back(L);
  }
};

}  // namespace

template <class T>
EmbeddingNet<T>::EmbeddingNet(int dim, int frames) : dim_(dim), frames_(frames) {
  if (dim < 1) fail("EmbeddingNet", "pose dimension must be positive");
  if (frames < 14) fail("EmbeddingNet", "window of " + std::to_string(frames) + " frames; need at least 14");
  Builder<T> b{layers_, param_info_, buffer_info_, dim, frames};
  const std::string e = "pose_encoder.", d = "decoder.";
  const int widths[3] = {32, 64, 64};
  for (int i = 0; i < 3; ++i) {
    const std::string blk = e + "net." + std::to_string(i);
    b.conv(blk + ".0", widths[i], i == 2 ? 4 : 3, i == 2 ? 2 : 1, false);
    b.batchnorm(blk + ".1");
    b.leaky(0.2);
  }
  b.conv(e + "net.3", 32, 3, 1, false);
  b.linear(e + "out_net.0", 256);
  b.batchnorm(e + "out_net.1");
  b.leaky(1.0);
  b.linear(e + "out_net.3", 128);
  b.batchnorm(e + "out_net.4");
  b.leaky(1.0);
  b.linear(e + "out_net.6", kFeatureDim);
  encoder_end_ = layers_.size();
  b.linear(d + "pre_net.0", 64);
  b.batchnorm(d + "pre_net.1");
  b.leaky(1.0);
  b.linear(d + "pre_net.3", 4, frames);
  b.conv(d + "net.0", 32, 3, 1, true);
  b.batchnorm(d + "net.1");
  b.leaky(0.2);
  b.conv(d + "net.3", 32, 3, 1, true);
  b.batchnorm(d + "net.4");
  b.leaky(0.2);
  b.conv(d + "net.6", 32, 3, 1, false);
  b.conv(d + "net.7", dim, 3, 1, false);
  if (b.c != dim || b.l != frames) fail("EmbeddingNet", "internal: decoder output shape");
  params.assign(b.np, T(0));
  grads.assign(b.np, T(0));
  buffers.assign(b.nb, T(0));
  acts_.resize(layers_.size() + 1);
  xhat_.resize(layers_.size());
  rstd_.resize(layers_.size());
  init(0);
}

template <class T>
void EmbeddingNet<T>::init(uint64_t seed) {
  std::mt19937_64 rng(seed);
  auto uniform = [&](size_t off, size_t n, double bound) {
    for (size_t i = 0; i < n; ++i) params[off + i] = static_cast<T>((2 * uniform01(rng) - 1) * bound);
  };
  for (const Layer& L : layers_) {
    if (L.kind == LayerKind::LeakyRelu) continue;
    if (L.kind == LayerKind::BatchNorm) {
      std::fill_n(params.begin() + L.w, L.in_c, T(1));
      std::fill_n(params.begin() + L.b, L.in_c, T(0));
      std::fill_n(buffers.begin() + L.rm, L.in_c, T(0));
      std::fill_n(buffers.begin() + L.rv, L.in_c, T(1));
      continue;
    }
    // PyTorch's fan_in: weight.size(1) · kernel (ConvTranspose's dim 1 is cout).
    const double fan_in = L.kind == LayerKind::Linear ? double(L.in_c) * L.in_l
                          : L.kind == LayerKind::Conv ? double(L.conv.cin) * L.conv.k
                                                      : double(L.conv.cout) * L.conv.k;
    const size_t nw = L.b - L.w, nbias = static_cast<size_t>(L.out_c) * (L.kind == LayerKind::Linear ? L.out_l : 1);
    uniform(L.w, nw, 1 / std::sqrt(fan_in));
    uniform(L.b, nbias, 1 / std::sqrt(fan_in));
  }
  batches_tracked = 0;
}

template <class T>
void EmbeddingNet<T>::run(int n, size_t first, size_t last, bool train) {
  for (size_t i = first; i < last; ++i) {
    const Layer& L = layers_[i];
    const T* x = acts_[i].data();
    std::vector<T>& out = acts_[i + 1];
    out.resize(static_cast<size_t>(n) * L.out_c * L.out_l);
    T* y = out.data();
    const T* w = params.data() + L.w;
    const T* bias = params.data() + L.b;
    switch (L.kind) {
      case LayerKind::Conv:
        work_.resize(nn::conv1d_workspace(L.conv, L.in_l));
        nn::conv1d_forward(n, L.in_l, L.conv, x, w, bias, y, work_.data());
        break;
      case LayerKind::ConvTranspose:
        work_.resize(nn::conv_transpose1d_workspace(L.conv, L.in_l));
        nn::conv_transpose1d_forward(n, L.in_l, L.conv, x, w, bias, y, work_.data());
        break;
      case LayerKind::Linear:
        nn::linear_forward(n, L.in_c * L.in_l, L.out_c * L.out_l, x, w, bias, y);
        break;
      case LayerKind::BatchNorm:
        xhat_[i].resize(out.size());
        rstd_[i].resize(L.in_c);
        if (train)
          nn::batchnorm_train_forward(n, L.in_c, L.in_l, x, w, bias, xhat_[i].data(), rstd_[i].data(), y,
                                      buffers.data() + L.rm, buffers.data() + L.rv);
        else
          nn::batchnorm_eval_forward(n, L.in_c, L.in_l, x, w, bias, buffers.data() + L.rm, buffers.data() + L.rv,
                                     xhat_[i].data(), y);
        break;
      case LayerKind::LeakyRelu:
        nn::leaky_relu_forward(out.size(), L.slope, x, y);
        break;
    }
  }
}

template <class T>
void EmbeddingNet<T>::forward(int n, const T* x, bool train, T* feat, T* recon) {
  if (n < 1) fail("EmbeddingNet", "empty batch");
  batch_ = n;
  // acts_[0] [n, dim, frames] = x [n, frames, dim] transposed
  acts_[0].resize(static_cast<size_t>(n) * dim_ * frames_);
  for (int b = 0; b < n; ++b)
    for (int t = 0; t < frames_; ++t)
      for (int d = 0; d < dim_; ++d)
        acts_[0][(static_cast<size_t>(b) * dim_ + d) * frames_ + t] = x[(static_cast<size_t>(b) * frames_ + t) * dim_ + d];
  const size_t last = recon ? layers_.size() : encoder_end_;
  run(n, 0, last, train);
  if (train) ++batches_tracked;
  trained_forward_ = train && recon;
  std::copy(acts_[encoder_end_].begin(), acts_[encoder_end_].end(), feat);  // [n, 32]
  if (!recon) return;
  const std::vector<T>& out = acts_.back();  // [n, dim, frames]
  for (int b = 0; b < n; ++b)
    for (int t = 0; t < frames_; ++t)
      for (int d = 0; d < dim_; ++d)
        recon[(static_cast<size_t>(b) * frames_ + t) * dim_ + d] = out[(static_cast<size_t>(b) * dim_ + d) * frames_ + t];
}

template <class T>
void EmbeddingNet<T>::encode(int n, const T* x, T* feat) {
  forward(n, x, false, feat, nullptr);
}

template <class T>
void EmbeddingNet<T>::backward(const T* drecon) {
  if (!trained_forward_) fail("EmbeddingNet", "backward() needs a training forward() with recon first");
  const int n = batch_;
  std::vector<T>& g = grad_a_;  // gradient w.r.t. the current layer's output
  g.resize(acts_.back().size());
  for (int b = 0; b < n; ++b)
    for (int t = 0; t < frames_; ++t)
      for (int d = 0; d < dim_; ++d)
        g[(static_cast<size_t>(b) * dim_ + d) * frames_ + t] = drecon[(static_cast<size_t>(b) * frames_ + t) * dim_ + d];
  for (size_t i = layers_.size(); i-- > 0;) {
    const Layer& L = layers_[i];
    std::vector<T>& gx = grad_b_;
    gx.resize(acts_[i].size());
    const T* x = acts_[i].data();
    const T* w = params.data() + L.w;
    T* dw = grads.data() + L.w;
    T* db = grads.data() + L.b;
    switch (L.kind) {
      case LayerKind::Conv:
        work_.resize(nn::conv1d_workspace(L.conv, L.in_l));
        nn::conv1d_backward_params(n, L.in_l, L.conv, x, g.data(), dw, db, work_.data());
        if (i > 0) nn::conv1d_backward_input(n, L.in_l, L.conv, g.data(), w, gx.data(), false, work_.data());
        break;
      case LayerKind::ConvTranspose:
        work_.resize(nn::conv_transpose1d_workspace(L.conv, L.in_l));
        nn::conv_transpose1d_backward_params(n, L.in_l, L.conv, x, g.data(), dw, db, work_.data());
        nn::conv_transpose1d_backward_input(n, L.in_l, L.conv, g.data(), w, gx.data(), false, work_.data());
        break;
      case LayerKind::Linear:
        nn::linear_backward_params(n, L.in_c * L.in_l, L.out_c * L.out_l, x, g.data(), dw, db);
        nn::linear_backward_input(n, L.in_c * L.in_l, L.out_c * L.out_l, g.data(), w, gx.data(), false);
        break;
      case LayerKind::BatchNorm:
        nn::batchnorm_backward_params(n, L.in_c, L.in_l, g.data(), xhat_[i].data(), dw, db);
        nn::batchnorm_train_backward_input(n, L.in_c, L.in_l, g.data(), w, xhat_[i].data(), rstd_[i].data(),
                                           gx.data());
        break;
      case LayerKind::LeakyRelu:
        nn::leaky_relu_backward(gx.size(), L.slope, acts_[i + 1].data(), g.data(), gx.data());
        break;
    }
    std::swap(grad_a_, grad_b_);
  }
}

template class EmbeddingNet<float>;
template class EmbeddingNet<double>;

}  // namespace transgesture::fgd
