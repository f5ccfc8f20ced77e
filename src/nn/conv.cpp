// Conv1d and ConvTranspose1d as im2col + GEMM per sample: Conv1d is W·col(x), its transpose
// col⁻¹(Wᵀ·x); each backward pass is the other's forward.
#include "nn/conv.hpp"

#include <algorithm>
#include <string>

#include "nn/nn.hpp"
#include "transgesture/error.hpp"

namespace transgesture::nn {

void ConvShape::Validate(int len) const {
  if (cin < 1 || cout < 1 || k < 1 || stride < 1 || pad < 0 || len < 1)
    fail("ConvShape", "channels, kernel, stride and length must be positive, padding >= 0");
  if (conv_len(len) < 1 && transpose_len(len) < 1)
    fail("ConvShape", "input of length " + std::to_string(len) + " is too short for kernel " + std::to_string(k));
}

size_t conv1d_workspace(const ConvShape& s, int len) {
  return static_cast<size_t>(s.cin) * s.k * s.conv_len(len);
}
size_t conv_transpose1d_workspace(const ConvShape& s, int len) {
  return static_cast<size_t>(s.cout) * s.k * len;
}

namespace {

// col [c·k, lout]: col[(ch·k + j), t] = x[ch, t·stride + j − pad] (0 outside) for x [c, len].
template <class T>
void im2col(int c, int len, int k, int stride, int pad, int lout, const T* x, T* col) {
  for (int ch = 0; ch < c; ++ch)
    for (int j = 0; j < k; ++j) {
      T* row = col + (static_cast<size_t>(ch) * k + j) * lout;
      const T* xr = x + static_cast<size_t>(ch) * len;
      for (int t = 0; t < lout; ++t) {
        const int i = t * stride + j - pad;
        row[t] = (i >= 0 && i < len) ? xr[i] : T(0);
      }
    }
}

// The adjoint: x[ch, t·stride + j − pad] += col[(ch·k + j), t].
template <class T>
void col2im(int c, int len, int k, int stride, int pad, int lout, const T* col, T* x) {
  for (int ch = 0; ch < c; ++ch)
    for (int j = 0; j < k; ++j) {
      const T* row = col + (static_cast<size_t>(ch) * k + j) * lout;
      T* xr = x + static_cast<size_t>(ch) * len;
      for (int t = 0; t < lout; ++t) {
        const int i = t * stride + j - pad;
        if (i >= 0 && i < len) xr[i] += row[t];
      }
    }
}

template <class T>
void add_bias(int c, int l, const T* b, T* y) {
  if (!b) return;
  for (int ch = 0; ch < c; ++ch) std::fill(y + static_cast<size_t>(ch) * l, y + static_cast<size_t>(ch + 1) * l, b[ch]);
}

template <class T>
void bias_grad(int c, int l, const T* dy, T* db) {
  if (!db) return;
  for (int ch = 0; ch < c; ++ch) {
    T s = 0;
    for (int t = 0; t < l; ++t) s += dy[static_cast<size_t>(ch) * l + t];
    db[ch] += s;
  }
}

}  // namespace

template <class T>
void conv1d_forward(int n, int len, const ConvShape& s, const T* x, const T* w, const T* b, T* y, T* work) {
  const int lout = s.conv_len(len), ck = s.cin * s.k;
  for (int i = 0; i < n; ++i) {
    const T* xi = x + static_cast<size_t>(i) * s.cin * len;  // [cin, len]
    T* yi = y + static_cast<size_t>(i) * s.cout * lout;       // [cout, lout]
    im2col(s.cin, len, s.k, s.stride, s.pad, lout, xi, work);  // work [cin·k, lout]
    if (b) add_bias(s.cout, lout, b, yi);
    gemm<T>(false, false, s.cout, lout, ck, T(1), w, ck, work, lout, b ? T(1) : T(0), yi, lout);
  }
}

template <class T>
void conv1d_backward_input(int n, int len, const ConvShape& s, const T* dy, const T* w, T* dx, bool accumulate,
                           T* work) {
  const int lout = s.conv_len(len), ck = s.cin * s.k;
  for (int i = 0; i < n; ++i) {
    T* dxi = dx + static_cast<size_t>(i) * s.cin * len;
    if (!accumulate) std::fill(dxi, dxi + static_cast<size_t>(s.cin) * len, T(0));
    // work [cin·k, lout] = Wᵀ dy
    gemm<T>(true, false, ck, lout, s.cout, T(1), w, ck, dy + static_cast<size_t>(i) * s.cout * lout, lout, T(0),
            work, lout);
    col2im(s.cin, len, s.k, s.stride, s.pad, lout, work, dxi);
  }
}

template <class T>
void conv1d_backward_params(int n, int len, const ConvShape& s, const T* x, const T* dy, T* dw, T* db, T* work) {
  const int lout = s.conv_len(len), ck = s.cin * s.k;
  for (int i = 0; i < n; ++i) {
    const T* dyi = dy + static_cast<size_t>(i) * s.cout * lout;
    im2col(s.cin, len, s.k, s.stride, s.pad, lout, x + static_cast<size_t>(i) * s.cin * len, work);
    gemm<T>(false, true, s.cout, ck, lout, T(1), dyi, lout, work, lout, T(1), dw, ck);  // dw [cout, cin·k]
    bias_grad(s.cout, lout, dyi, db);
  }
}

template <class T>
void conv_transpose1d_forward(int n, int len, const ConvShape& s, const T* x, const T* w, const T* b, T* y,
                              T* work) {
  const int lout = s.transpose_len(len), ok = s.cout * s.k;
  for (int i = 0; i < n; ++i) {
    T* yi = y + static_cast<size_t>(i) * s.cout * lout;  // [cout, lout]
    // work [cout·k, len] = Wᵀ x, W viewed as [cin, cout·k]
    gemm<T>(true, false, ok, len, s.cin, T(1), w, ok, x + static_cast<size_t>(i) * s.cin * len, len, T(0), work,
            len);
    if (b) add_bias(s.cout, lout, b, yi);
    else std::fill(yi, yi + static_cast<size_t>(s.cout) * lout, T(0));
    col2im(s.cout, lout, s.k, s.stride, s.pad, len, work, yi);
  }
}

template <class T>
void conv_transpose1d_backward_input(int n, int len, const ConvShape& s, const T* dy, const T* w, T* dx,
                                     bool accumulate, T* work) {
  const int lout = s.transpose_len(len), ok = s.cout * s.k;
  for (int i = 0; i < n; ++i) {
    im2col(s.cout, lout, s.k, s.stride, s.pad, len, dy + static_cast<size_t>(i) * s.cout * lout, work);
    gemm<T>(false, false, s.cin, len, ok, T(1), w, ok, work, len, accumulate ? T(1) : T(0),
            dx + static_cast<size_t>(i) * s.cin * len, len);  // dx [cin, len]
  }
}

template <class T>
void conv_transpose1d_backward_params(int n, int len, const ConvShape& s, const T* x, const T* dy, T* dw, T* db,
                                      T* work) {
  const int lout = s.transpose_len(len), ok = s.cout * s.k;
  for (int i = 0; i < n; ++i) {
    const T* dyi = dy + static_cast<size_t>(i) * s.cout * lout;
    im2col(s.cout, lout, s.k, s.stride, s.pad, len, dyi, work);  // work [cout·k, len]
    gemm<T>(false, true, s.cin, ok, len, T(1), x + static_cast<size_t>(i) * s.cin * len, len, work, len, T(1), dw,
            ok);  // dw [cin, cout·k]
    bias_grad(s.cout, lout, dyi, db);
  }
}

#define TG_INSTANTIATE(T)                                                                                       \
  template void conv1d_forward<T>(int, int, const ConvShape&, const T*, const T*, const T*, T*, T*);            \
  template void conv1d_backward_input<T>(int, int, const ConvShape&, const T*, const T*, T*, bool, T*);         \
  template void conv1d_backward_params<T>(int, int, const ConvShape&, const T*, const T*, T*, T*, T*);          \
  template void conv_transpose1d_forward<T>(int, int, const ConvShape&, const T*, const T*, const T*, T*, T*);  \
  template void conv_transpose1d_backward_input<T>(int, int, const ConvShape&, const T*, const T*, T*, bool,    \
                                                   T*);                                                         \
  template void conv_transpose1d_backward_params<T>(int, int, const ConvShape&, const T*, const T*, T*, T*, T*);
TG_INSTANTIATE(float)
TG_INSTANTIATE(double)
#undef TG_INSTANTIATE

}  // namespace transgesture::nn
