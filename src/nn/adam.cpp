// Adam as torch.optim.Adam (bias-corrected, no weight decay), moments kept in float.
#include <cmath>
#include <string>

#include "nn/nn.hpp"
#include "transgesture/error.hpp"

namespace transgesture::nn {

void AdamConfig::Validate() const {
  if (!(lr > 0) || !std::isfinite(lr)) fail("adam.lr", "must be a positive number");
  if (!(beta1 >= 0 && beta1 < 1)) fail("adam.beta1", "must be in [0, 1)");
  if (!(beta2 >= 0 && beta2 < 1)) fail("adam.beta2", "must be in [0, 1)");
  if (!(eps > 0)) fail("adam.eps", "must be positive");
}

template <class T>
void adam_step(const AdamConfig& cfg, AdamState& st, size_t count, T* params, const T* grads) {
  if (st.m.empty()) st.m.assign(count, 0.0f);
  if (st.v.empty()) st.v.assign(count, 0.0f);
  if (st.m.size() != count || st.v.size() != count)
    fail("adam state", "has " + std::to_string(st.m.size()) + " moments for " +
                           std::to_string(count) + " parameters");
  ++st.step;
  // Same arithmetic order as PyTorch: p -= (lr / bc1) * m / (sqrt(v) / sqrt(bc2) + eps).
  const double bc1 = 1.0 - std::pow(cfg.beta1, static_cast<double>(st.step));
  const double bc2 = 1.0 - std::pow(cfg.beta2, static_cast<double>(st.step));
  const float step_size = static_cast<float>(cfg.lr / bc1);
  const float sqrt_bc2 = static_cast<float>(std::sqrt(bc2));
  const float b1 = static_cast<float>(cfg.beta1), b2 = static_cast<float>(cfg.beta2);
  const float eps = static_cast<float>(cfg.eps);
  for (size_t i = 0; i < count; ++i) {
    const float g = static_cast<float>(grads[i]);
    float& m = st.m[i];
    float& v = st.v[i];
    m = b1 * m + (1.0f - b1) * g;
    v = b2 * v + (1.0f - b2) * g * g;
    const float denom = std::sqrt(v) / sqrt_bc2 + eps;
    params[i] = static_cast<T>(params[i] - step_size * (m / denom));
  }
}

template void adam_step<float>(const AdamConfig&, AdamState&, size_t, float*, const float*);
template void adam_step<double>(const AdamConfig&, AdamState&, size_t, double*, const double*);

}  // namespace transgesture::nn
