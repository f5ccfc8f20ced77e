// The four loss terms (reconstruction, velocity, per-sequence mean and variance) and their
// gradient, on time-major [steps, batch, dim] arrays.
#include <cmath>
#include <string>

#include "nn/nn.hpp"
#include "transgesture/error.hpp"

namespace transgesture::nn {

void LossWeights::Validate() const {
  auto check = [](double v, const char* name) {
    if (!std::isfinite(v) || v < 0) fail(std::string("loss weight ") + name, "must be >= 0");
  };
  check(vel, "vel");
  check(mean, "mean");
  check(var, "var");
}

LossScale LossScale::of(int batch, int steps, int dim) {
  if (steps < 2) fail("loss", "needs at least 2 time steps (velocity and variance)");
  const double bd = static_cast<double>(batch) * dim;
  return {bd * steps, bd * (steps - 1), bd, bd};
}

LossTerms finish_loss(const LossSums& s, const LossWeights& w, const LossScale& k) {
  LossTerms t;
  t.mse = s.mse / k.mse;
  t.vel = s.vel / k.vel;
  t.mean = s.mean / k.mean;
  t.var = s.var / k.var;
  t.total = t.mse + w.vel * t.vel + w.mean * t.mean + w.var * t.var;
  return t;
}

template <class T>
LossSums loss_forward_backward(int steps, int batch, int dim, const T* pred, const T* target,
                               const LossWeights& w, const LossScale& k, T* dpred) {
  LossSums s;
  const size_t stride = static_cast<size_t>(batch) * dim;
  auto at = [&](int t, int b, int d) { return static_cast<size_t>(t) * stride + b * dim + d; };
  const double cm = 2.0 / k.mse, cv = 2.0 * w.vel / k.vel;
  const double cmean = 2.0 * w.mean / k.mean, cvar = 2.0 * w.var / k.var;
  for (int b = 0; b < batch; ++b) {
    for (int d = 0; d < dim; ++d) {
      double mp = 0, mt = 0;
      for (int t = 0; t < steps; ++t) {
        mp += pred[at(t, b, d)];
        mt += target[at(t, b, d)];
      }
      mp /= steps;
      mt /= steps;
      double vp = 0, vt = 0;
      for (int t = 0; t < steps; ++t) {
        const double ep = pred[at(t, b, d)] - mp, et = target[at(t, b, d)] - mt;
        vp += ep * ep;
        vt += et * et;
      }
      vp /= steps - 1;
      vt /= steps - 1;
      const double dmean = mp - mt, dvar = vp - vt;
      s.mean += dmean * dmean;
      s.var += dvar * dvar;
      for (int t = 0; t < steps; ++t) {
        const size_t i = at(t, b, d);
        const double e = pred[i] - target[i];
        s.mse += e * e;
        double ev = 0;
        if (t > 0) {
          const size_t j = at(t - 1, b, d);
          ev = (pred[i] - pred[j]) - (target[i] - target[j]);
          s.vel += ev * ev;
        }
        if (dpred) {
          double g = cm * e + cmean * dmean / steps +
                     cvar * dvar * 2.0 * (pred[i] - mp) / (steps - 1) + cv * ev;
          dpred[i] = static_cast<T>(g);
          if (t > 0) dpred[at(t - 1, b, d)] -= static_cast<T>(cv * ev);
        }
      }
    }
  }
  return s;
}

template LossSums loss_forward_backward<float>(int, int, int, const float*, const float*,
                                               const LossWeights&, const LossScale&, float*);
template LossSums loss_forward_backward<double>(int, int, int, const double*, const double*,
                                                const LossWeights&, const LossScale&, double*);

}  // namespace transgesture::nn
