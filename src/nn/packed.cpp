// Packed small-M GEMM: 6 x 16 register tiles (12 AVX2 accumulators) over panels of 16 columns.
// Each output element is one k-ordered chain of FMAs, so results do not depend on how the
// panels are split over threads.
#include "nn/packed.hpp"

#include <algorithm>

#if defined(__AVX2__) && defined(__FMA__)
#include <immintrin.h>
#define TG_PACKED_AVX2 1
#endif

namespace transgesture::nn {

template <class T>
void PackedMatrix<T>::pack_transposed(const T* w, int out, int in) {
  k = in;
  n = out;
  data.assign(size_t(panels()) * k * kPanel, T(0));
  for (int j = 0; j < n; ++j) {
    T* dst = data.data() + size_t(j / kPanel) * k * kPanel + j % kPanel;
    const T* src = w + size_t(j) * in;
    for (int kk = 0; kk < k; ++kk) dst[size_t(kk) * kPanel] = src[kk];
  }
}

template <class T>
void PackedMatrix<T>::pack_plain(const T* w, int out, int in) {
  k = out;
  n = in;
  data.assign(size_t(panels()) * k * kPanel, T(0));
  for (int kk = 0; kk < k; ++kk)
    for (int j = 0; j < n; ++j)
      data[size_t(j / kPanel) * k * kPanel + size_t(kk) * kPanel + j % kPanel] =
          w[size_t(kk) * in + j];
}

namespace {

// Writes a tile's 16-wide row `acc` into c (only `cols` valid columns).
template <class T>
inline void store_row(const T* acc, T* c, int cols, const T* bias, bool accumulate) {
  if (accumulate)
    for (int j = 0; j < cols; ++j) c[j] += acc[j];
  else if (bias)
    for (int j = 0; j < cols; ++j) c[j] = acc[j] + bias[j];
  else
    for (int j = 0; j < cols; ++j) c[j] = acc[j];
}

// Generic tile (double, or float without AVX2): same k-ordered accumulation.
template <class T>
void tile_generic(int mr, int k, const T* a, int lda, const T* bp, T* c, int ldc, int cols,
                  const T* bias, bool accumulate) {
  constexpr int P = PackedMatrix<T>::kPanel;
  for (int r = 0; r < mr; ++r) {
    T acc[P] = {};
    const T* ar = a + size_t(r) * lda;
    for (int kk = 0; kk < k; ++kk) {
      const T av = ar[kk];
      const T* b = bp + size_t(kk) * P;
      for (int j = 0; j < P; ++j) acc[j] += av * b[j];
    }
    store_row(acc, c + size_t(r) * ldc, cols, bias, accumulate);
  }
}

#ifdef TG_PACKED_AVX2
template <int MR>
void tile_avx2(int k, const float* a, int lda, const float* bp, float* c, int ldc, int cols,
               const float* bias, bool accumulate) {
  __m256 lo[MR], hi[MR];
#pragma GCC unroll 8
  for (int r = 0; r < MR; ++r) lo[r] = hi[r] = _mm256_setzero_ps();
  for (int kk = 0; kk < k; ++kk) {
    const __m256 b0 = _mm256_loadu_ps(bp + size_t(kk) * 16);
    const __m256 b1 = _mm256_loadu_ps(bp + size_t(kk) * 16 + 8);
#pragma GCC unroll 8
    for (int r = 0; r < MR; ++r) {
      const __m256 av = _mm256_broadcast_ss(a + size_t(r) * lda + kk);
      lo[r] = _mm256_fmadd_ps(av, b0, lo[r]);
      hi[r] = _mm256_fmadd_ps(av, b1, hi[r]);
    }
  }
#pragma GCC unroll 8
  for (int r = 0; r < MR; ++r) {
    float* cr = c + size_t(r) * ldc;
    if (cols == 16) {
      __m256 v0 = lo[r], v1 = hi[r];
      if (accumulate) {
        v0 = _mm256_add_ps(v0, _mm256_loadu_ps(cr));
        v1 = _mm256_add_ps(v1, _mm256_loadu_ps(cr + 8));
      } else if (bias) {
        v0 = _mm256_add_ps(v0, _mm256_loadu_ps(bias));
        v1 = _mm256_add_ps(v1, _mm256_loadu_ps(bias + 8));
      }
      _mm256_storeu_ps(cr, v0);
      _mm256_storeu_ps(cr + 8, v1);
    } else {
      alignas(32) float tmp[16];
      _mm256_store_ps(tmp, lo[r]);
      _mm256_store_ps(tmp + 8, hi[r]);
      store_row(tmp, cr, cols, bias, accumulate);
    }
  }
}

void tile(int mr, int k, const float* a, int lda, const float* bp, float* c, int ldc, int cols,
          const float* bias, bool accumulate) {
  switch (mr) {
    case 6: return tile_avx2<6>(k, a, lda, bp, c, ldc, cols, bias, accumulate);
    case 5: return tile_avx2<5>(k, a, lda, bp, c, ldc, cols, bias, accumulate);
    case 4: return tile_avx2<4>(k, a, lda, bp, c, ldc, cols, bias, accumulate);
    case 3: return tile_avx2<3>(k, a, lda, bp, c, ldc, cols, bias, accumulate);
    case 2: return tile_avx2<2>(k, a, lda, bp, c, ldc, cols, bias, accumulate);
    default: return tile_avx2<1>(k, a, lda, bp, c, ldc, cols, bias, accumulate);
  }
}
#else
void tile(int mr, int k, const float* a, int lda, const float* bp, float* c, int ldc, int cols,
          const float* bias, bool accumulate) {
  tile_generic<float>(mr, k, a, lda, bp, c, ldc, cols, bias, accumulate);
}
#endif

void tile(int mr, int k, const double* a, int lda, const double* bp, double* c, int ldc,
          int cols, const double* bias, bool accumulate) {
  tile_generic<double>(mr, k, a, lda, bp, c, ldc, cols, bias, accumulate);
}

}  // namespace

template <class T>
void packed_gemm(int m, const T* a, int lda, const PackedMatrix<T>& b, T* c, int ldc,
                 const T* bias, bool accumulate, int p0, int p1) {
  constexpr int P = PackedMatrix<T>::kPanel, MR = 6;
  if (p1 < 0) p1 = b.panels();
  // Panel-outer: one panel (k x 16) stays in L1/L2 while all row tiles use it.
  for (int p = p0; p < p1; ++p) {
    const T* bp = b.data.data() + size_t(p) * b.k * P;
    const int j0 = p * P, cols = std::min(P, b.n - j0);
    const T* bj = bias && !accumulate ? bias + j0 : nullptr;
    for (int r = 0; r < m; r += MR)
      tile(std::min(MR, m - r), b.k, a + size_t(r) * lda, lda, bp, c + size_t(r) * ldc + j0, ldc,
           cols, bj, accumulate);
  }
}

template struct PackedMatrix<float>;
template struct PackedMatrix<double>;
template void packed_gemm<float>(int, const float*, int, const PackedMatrix<float>&, float*, int,
                                 const float*, bool, int, int);
template void packed_gemm<double>(int, const double*, int, const PackedMatrix<double>&, double*,
                                  int, const double*, bool, int, int);

}  // namespace transgesture::nn
