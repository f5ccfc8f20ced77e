// LayerNorm kernels: per-row normalisation with learned scale and shift.
#include <cmath>

#include "nn/nn.hpp"

namespace transgesture::nn {

template <class T>
void layernorm_forward(int n, int h, const T* x, const T* gamma, const T* beta, T* xhat,
                       T* rstd, T* y) {
  for (int r = 0; r < n; ++r) {
    const T* xr = x + static_cast<size_t>(r) * h;
    T* xh = xhat + static_cast<size_t>(r) * h;
    T* yr = y + static_cast<size_t>(r) * h;
    // Accumulate in double: cheap next to the GEMMs and keeps float rows accurate.
    double mean = 0;
    for (int j = 0; j < h; ++j) mean += xr[j];
    mean /= h;
    double var = 0;
    for (int j = 0; j < h; ++j) var += (xr[j] - mean) * (xr[j] - mean);
    var /= h;
    const T rs = static_cast<T>(1.0 / std::sqrt(var + kLayerNormEps));
    const T m = static_cast<T>(mean);
    rstd[r] = rs;
    for (int j = 0; j < h; ++j) {
      xh[j] = (xr[j] - m) * rs;
      yr[j] = xh[j] * gamma[j] + beta[j];
    }
  }
}

template <class T>
void layernorm_backward_input(int n, int h, const T* dy, const T* gamma, const T* xhat,
                              const T* rstd, T* dx) {
  for (int r = 0; r < n; ++r) {
    const T* dyr = dy + static_cast<size_t>(r) * h;
    const T* xh = xhat + static_cast<size_t>(r) * h;
    T* dxr = dx + static_cast<size_t>(r) * h;
    // dx = rstd * (g - mean(g) - xhat * mean(g * xhat)), g = dy * gamma.
    T sg = 0, sgx = 0;
    for (int j = 0; j < h; ++j) {
      const T g = dyr[j] * gamma[j];
      sg += g;
      sgx += g * xh[j];
    }
    const T mg = sg / h, mgx = sgx / h, rs = rstd[r];
    for (int j = 0; j < h; ++j) dxr[j] = rs * (dyr[j] * gamma[j] - mg - xh[j] * mgx);
  }
}

template <class T>
void layernorm_backward_params(int n, int h, const T* dy, const T* xhat, T* dgamma, T* dbeta) {
  for (int r = 0; r < n; ++r) {
    const T* dyr = dy + static_cast<size_t>(r) * h;
    const T* xh = xhat + static_cast<size_t>(r) * h;
    for (int j = 0; j < h; ++j) {
      dgamma[j] += dyr[j] * xh[j];
      dbeta[j] += dyr[j];
    }
  }
}

#define TG_INSTANTIATE(T)                                                                     \
  template void layernorm_forward<T>(int, int, const T*, const T*, const T*, T*, T*, T*);     \
  template void layernorm_backward_input<T>(int, int, const T*, const T*, const T*, const T*, \
                                            T*);                                              \
  template void layernorm_backward_params<T>(int, int, const T*, const T*, T*, T*);
TG_INSTANTIATE(float)
TG_INSTANTIATE(double)
#undef TG_INSTANTIATE

}  // namespace transgesture::nn
