// Feedback modes, and the training network's storage over the flat parameter layout.
#include <algorithm>
#include <cmath>

#include "train/network_impl.hpp"
#include "transgesture/error.hpp"
#include "util/random.hpp"

namespace transgesture {

Feedback parse_feedback(const std::string& s) {
  if (s == "model") return Feedback::model;
  if (s == "teacher") return Feedback::teacher;
  if (s == "scheduled") return Feedback::scheduled;
  fail("feedback", "must be model, teacher or scheduled, got '" + s + "'");
}

std::string to_string(Feedback f) {
  switch (f) {
    case Feedback::model: return "model";
    case Feedback::teacher: return "teacher";
    case Feedback::scheduled: return "scheduled";
  }
  return "?";
}

std::vector<uint8_t> make_feedback_mask(Feedback f, int batch, int steps, double p,
                                        std::mt19937_64& rng) {
  std::vector<uint8_t> mask(size_t(batch) * steps, f == Feedback::teacher ? 1 : 0);
  if (f != Feedback::scheduled) return mask;
  if (!(p >= 0 && p <= 1)) fail("scheduled feedback probability", "must be in [0, 1]");
  for (auto& m : mask) m = uniform01(rng) < p ? 1 : 0;
  return mask;
}


template <class T>
Model<T>::Model(const ModelConfig& cfg) : cfg_(cfg) {
  cfg_.Validate();
  layout_ = std::make_unique<detail::Layout>(detail::Layout::of(cfg_));
  data_.assign(layout_->total, T(0));
  grad_.assign(layout_->total, T(0));
  init(0);
}

template <class T>
Model<T>::~Model() = default;
template <class T>
Model<T>::Model(Model&&) noexcept = default;
template <class T>
Model<T>& Model<T>::operator=(Model&&) noexcept = default;

template <class T>
void Model<T>::init(uint64_t seed) {
  const std::vector<double> v = init_params(cfg_, seed);
  std::transform(v.begin(), v.end(), data_.begin(), [](double x) { return T(x); });
}

template <class T>
std::vector<ParamRef<T>> Model<T>::params() {
  std::vector<ParamRef<T>> out;
  for (const auto& e : layout_->entries)
    out.push_back({e.name, e.shape, e.size, data_.data() + e.offset, grad_.data() + e.offset});
  return out;
}

template <class T>
void Model<T>::zero_grad() {
  std::fill(grad_.begin(), grad_.end(), T(0));
}

template class Model<float>;
template class Model<double>;

}  // namespace transgesture
