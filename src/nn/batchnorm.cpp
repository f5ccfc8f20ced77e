// BatchNorm1d (training and inference forms), LeakyReLU and the GENEA autoencoder's L1 loss.
#include <cmath>

#include "nn/conv.hpp"
#include "transgesture/error.hpp"

namespace transgesture::nn {

namespace {
inline size_t at(int i, int ch, int t, int c, int l) {
  return (static_cast<size_t>(i) * c + ch) * l + t;
}
}  // namespace

template <class T>
void batchnorm_train_forward(int n, int c, int l, const T* x, const T* gamma, const T* beta, T* xhat, T* rstd,
                             T* y, T* running_mean, T* running_var) {
  const double m = static_cast<double>(n) * l;
  if (m < 2) fail("batchnorm", "training needs at least 2 values per channel (batch of 1?)");
  for (int ch = 0; ch < c; ++ch) {
    double s = 0, s2 = 0;
    for (int i = 0; i < n; ++i)
      for (int t = 0; t < l; ++t) s += x[at(i, ch, t, c, l)];
    const double mean = s / m;
    for (int i = 0; i < n; ++i)
      for (int t = 0; t < l; ++t) {
        const double d = x[at(i, ch, t, c, l)] - mean;
        s2 += d * d;
      }
    const double var = s2 / m, r = 1.0 / std::sqrt(var + kBatchNormEps);
    rstd[ch] = static_cast<T>(r);
    for (int i = 0; i < n; ++i)
      for (int t = 0; t < l; ++t) {
        const size_t k = at(i, ch, t, c, l);
        xhat[k] = static_cast<T>((x[k] - mean) * r);
        y[k] = gamma[ch] * xhat[k] + beta[ch];
      }
    if (running_mean && running_var) {
      running_mean[ch] = static_cast<T>((1 - kBatchNormMomentum) * running_mean[ch] + kBatchNormMomentum * mean);
      running_var[ch] = static_cast<T>((1 - kBatchNormMomentum) * running_var[ch] +
                                       kBatchNormMomentum * s2 / (m - 1));
    }
  }
}

template <class T>
void batchnorm_train_backward_input(int n, int c, int l, const T* dy, const T* gamma, const T* xhat,
                                    const T* rstd, T* dx) {
  const double m = static_cast<double>(n) * l;
  for (int ch = 0; ch < c; ++ch) {
    double sd = 0, sdx = 0;  // Σ dxhat, Σ dxhat·xhat
    for (int i = 0; i < n; ++i)
      for (int t = 0; t < l; ++t) {
        const size_t k = at(i, ch, t, c, l);
        const double d = static_cast<double>(dy[k]) * gamma[ch];
        sd += d;
        sdx += d * xhat[k];
      }
    for (int i = 0; i < n; ++i)
      for (int t = 0; t < l; ++t) {
        const size_t k = at(i, ch, t, c, l);
        const double d = static_cast<double>(dy[k]) * gamma[ch];
        dx[k] = static_cast<T>(rstd[ch] / m * (m * d - sd - xhat[k] * sdx));
      }
  }
}

template <class T>
void batchnorm_eval_forward(int n, int c, int l, const T* x, const T* gamma, const T* beta, const T* running_mean,
                            const T* running_var, T* xhat, T* y) {
  for (int ch = 0; ch < c; ++ch) {
    const double r = 1.0 / std::sqrt(static_cast<double>(running_var[ch]) + kBatchNormEps);
    for (int i = 0; i < n; ++i)
      for (int t = 0; t < l; ++t) {
        const size_t k = at(i, ch, t, c, l);
        const T xh = static_cast<T>((x[k] - running_mean[ch]) * r);
        if (xhat) xhat[k] = xh;
        y[k] = gamma[ch] * xh + beta[ch];
      }
  }
}

template <class T>
void batchnorm_eval_backward_input(int n, int c, int l, const T* dy, const T* gamma, const T* running_var, T* dx) {
  for (int ch = 0; ch < c; ++ch) {
    const T g = static_cast<T>(gamma[ch] / std::sqrt(static_cast<double>(running_var[ch]) + kBatchNormEps));
    for (int i = 0; i < n; ++i)
      for (int t = 0; t < l; ++t) dx[at(i, ch, t, c, l)] = dy[at(i, ch, t, c, l)] * g;
  }
}

template <class T>
void batchnorm_backward_params(int n, int c, int l, const T* dy, const T* xhat, T* dgamma, T* dbeta) {
  for (int ch = 0; ch < c; ++ch) {
    T sg = 0, sb = 0;
    for (int i = 0; i < n; ++i)
      for (int t = 0; t < l; ++t) {
        const size_t k = at(i, ch, t, c, l);
        sg += dy[k] * xhat[k];
        sb += dy[k];
      }
    dgamma[ch] += sg;
    dbeta[ch] += sb;
  }
}

template <class T>
void leaky_relu_forward(size_t count, double slope, const T* x, T* y) {
  const T s = static_cast<T>(slope);
  for (size_t i = 0; i < count; ++i) y[i] = x[i] > 0 ? x[i] : s * x[i];
}

template <class T>
void leaky_relu_backward(size_t count, double slope, const T* y, const T* dy, T* dx) {
  const T s = static_cast<T>(slope);
  for (size_t i = 0; i < count; ++i) dx[i] = y[i] > 0 ? dy[i] : s * dy[i];
}

namespace {
template <class T>
T sign(T v) {
  return v > 0 ? T(1) : (v < 0 ? T(-1) : T(0));
}
}  // namespace

template <class T>
double l1_motion_loss(int batch, int frames, int dim, const T* pred, const T* target, T* dpred) {
  if (frames < 2) fail("l1_motion_loss", "need at least 2 frames for frame differences");
  const double per = static_cast<double>(frames) * dim, per_d = static_cast<double>(frames - 1) * dim;
  double total = 0;
  for (int b = 0; b < batch; ++b) {
    const size_t off = static_cast<size_t>(b) * frames * dim;
    const T* p = pred + off;
    const T* y = target + off;
    T* g = dpred ? dpred + off : nullptr;
    double s = 0, sd = 0;
    for (int k = 0; k < frames * dim; ++k) {
      const T e = p[k] - y[k];
      s += std::abs(static_cast<double>(e));
      if (g) g[k] = static_cast<T>(sign(e) / per);
    }
    for (int k = dim; k < frames * dim; ++k) {  // Δ at frame t: x[t] − x[t−1]
      const T e = (p[k] - p[k - dim]) - (y[k] - y[k - dim]);
      sd += std::abs(static_cast<double>(e));
      if (g) {
        const T v = static_cast<T>(sign(e) / per_d);
        g[k] += v;
        g[k - dim] -= v;
      }
    }
    total += s / per + sd / per_d;
  }
  return total;
}

#define TG_INSTANTIATE(T)                                                                                          \
  template void batchnorm_train_forward<T>(int, int, int, const T*, const T*, const T*, T*, T*, T*, T*, T*);      \
  template void batchnorm_train_backward_input<T>(int, int, int, const T*, const T*, const T*, const T*, T*);     \
  template void batchnorm_eval_forward<T>(int, int, int, const T*, const T*, const T*, const T*, const T*, T*,     \
                                          T*);                                                                     \
  template void batchnorm_eval_backward_input<T>(int, int, int, const T*, const T*, const T*, T*);                \
  template void batchnorm_backward_params<T>(int, int, int, const T*, const T*, T*, T*);                          \
  template void leaky_relu_forward<T>(size_t, double, const T*, T*);                                               \
  template void leaky_relu_backward<T>(size_t, double, const T*, const T*, T*);                                    \
  template double l1_motion_loss<T>(int, int, int, const T*, const T*, T*);
TG_INSTANTIATE(float)
TG_INSTANTIATE(double)
#undef TG_INSTANTIATE

}  // namespace transgesture::nn
