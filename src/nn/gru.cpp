// GRU cell (torch.nn.GRU gate order r, z, n) and the tanh output, vectorised with Eigen arrays.
#include <Eigen/Core>

#include "nn/nn.hpp"

namespace transgesture::nn {
namespace {

template <class T>
using Vec = Eigen::Map<Eigen::Array<T, Eigen::Dynamic, 1>>;
template <class T>
using CVec = Eigen::Map<const Eigen::Array<T, Eigen::Dynamic, 1>>;

}  // namespace

template <class T>
void gru_cell_forward(int n, int h, const T* gi, const T* gh, const T* hprev, T* gates, T* ghn,
                      T* hnew) {
  for (int row = 0; row < n; ++row) {
    const size_t o3 = static_cast<size_t>(row) * 3 * h, o1 = static_cast<size_t>(row) * h;
    CVec<T> gir(gi + o3, h), giz(gi + o3 + h, h), gin(gi + o3 + 2 * h, h);
    CVec<T> ghr(gh + o3, h), ghz(gh + o3 + h, h), ghnn(gh + o3 + 2 * h, h);
    CVec<T> hp(hprev + o1, h);
    Vec<T> r(gates + o3, h), z(gates + o3 + h, h), nn(gates + o3 + 2 * h, h);
    Vec<T> ghn_out(ghn + o1, h), hn(hnew + o1, h);
    r = (gir + ghr).logistic();
    z = (giz + ghz).logistic();
    ghn_out = ghnn;
    nn = (gin + r * ghnn).tanh();
    hn = (T(1) - z) * nn + z * hp;
  }
}

template <class T>
void gru_cell_backward(int n, int h, const T* dhnew, const T* hprev, const T* gates,
                       const T* ghn, T* dgi, T* dgh, T* dhprev) {
  for (int row = 0; row < n; ++row) {
    const size_t o3 = static_cast<size_t>(row) * 3 * h, o1 = static_cast<size_t>(row) * h;
    CVec<T> dh(dhnew + o1, h), hp(hprev + o1, h), ghnn(ghn + o1, h);
    CVec<T> r(gates + o3, h), z(gates + o3 + h, h), nn(gates + o3 + 2 * h, h);
    Vec<T> dgir(dgi + o3, h), dgiz(dgi + o3 + h, h), dgin(dgi + o3 + 2 * h, h);
    Vec<T> dghr(dgh + o3, h), dghz(dgh + o3 + h, h), dghn(dgh + o3 + 2 * h, h);
    Vec<T> dhp(dhprev + o1, h);
    // n' = dL/d(pre-tanh n); r and z gradients go to both projections alike.
    dgin = dh * (T(1) - z) * (T(1) - nn * nn);
    dghn = dgin * r;
    dgir = dgin * ghnn * r * (T(1) - r);
    dgiz = dh * (hp - nn) * z * (T(1) - z);
    dghr = dgir;
    dghz = dgiz;
    dhp = dh * z;
  }
}

template <class T>
void tanh_forward(size_t count, const T* x, T* y) {
  Vec<T>(y, count) = CVec<T>(x, count).tanh();
}

template <class T>
void tanh_backward(size_t count, const T* y, const T* dy, T* dx) {
  CVec<T> yy(y, count);
  Vec<T>(dx, count) = CVec<T>(dy, count) * (T(1) - yy * yy);
}

#define TG_INSTANTIATE(T)                                                                     \
  template void gru_cell_forward<T>(int, int, const T*, const T*, const T*, T*, T*, T*);      \
  template void gru_cell_backward<T>(int, int, const T*, const T*, const T*, const T*, T*, T*, \
                                     T*);                                                     \
  template void tanh_forward<T>(size_t, const T*, T*);                                       \
  template void tanh_backward<T>(size_t, const T*, const T*, T*);
TG_INSTANTIATE(float)
TG_INSTANTIATE(double)
#undef TG_INSTANTIATE

}  // namespace transgesture::nn
