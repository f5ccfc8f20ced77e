// Linear layer kernels (PyTorch layout: weight [out, in]).
#include <algorithm>

#include "nn/nn.hpp"

namespace transgesture::nn {

template <class T>
void linear_forward(int n, int in, int out, const T* x, const T* w, const T* b, T* y) {
  // Pre-fill with the bias so the GEMM adds into it (beta = 1).
  for (int r = 0; r < n; ++r) std::copy(b, b + out, y + static_cast<size_t>(r) * out);
  gemm<T>(false, true, n, out, in, T(1), x, in, w, in, T(1), y, out);
}

template <class T>
void linear_backward_input(int n, int in, int out, const T* dy, const T* w, T* dx,
                           bool accumulate) {
  gemm<T>(false, false, n, in, out, T(1), dy, out, w, in, accumulate ? T(1) : T(0), dx, in);
}

template <class T>
void linear_backward_params(int n, int in, int out, const T* x, const T* dy, T* dw, T* db) {
  gemm<T>(true, false, out, in, n, T(1), dy, out, x, in, T(1), dw, in);
  for (int r = 0; r < n; ++r) {
    const T* row = dy + static_cast<size_t>(r) * out;
    for (int j = 0; j < out; ++j) db[j] += row[j];
  }
}

#define TG_INSTANTIATE(T)                                                                  \
  template void linear_forward<T>(int, int, int, const T*, const T*, const T*, T*);        \
  template void linear_backward_input<T>(int, int, int, const T*, const T*, T*, bool);     \
  template void linear_backward_params<T>(int, int, int, const T*, const T*, T*, T*);
TG_INSTANTIATE(float)
TG_INSTANTIATE(double)
#undef TG_INSTANTIATE

}  // namespace transgesture::nn
