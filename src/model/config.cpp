// Model configuration, the flat parameter layout with PyTorch names, and initialisation.
#include "model/config.hpp"

#include <algorithm>
#include <cmath>
#include <random>

#include <nlohmann/json.hpp>

#include "transgesture/error.hpp"
#include "util/random.hpp"

namespace transgesture {

void ModelConfig::Validate() const {
  auto check = [](int v, int lo, int hi, const char* name) {
    if (v < lo || v > hi)
      fail(std::string("model.") + name,
           "must be in [" + std::to_string(lo) + ", " + std::to_string(hi) + "], got " +
               std::to_string(v));
  };
  check(input_dim, 1, 4096, "input_dim");
  check(output_dim, 1, 4096, "output_dim");
  check(hidden, 1, 8192, "hidden");
  check(gru_layers, 1, 16, "gru_layers");
}

void to_json(nlohmann::json& j, const ModelConfig& c) {
  j = nlohmann::json{{"input_dim", c.input_dim},
                     {"output_dim", c.output_dim},
                     {"hidden", c.hidden},
                     {"gru_layers", c.gru_layers}};
}

void from_json(const nlohmann::json& j, ModelConfig& c) {
  if (!j.is_object()) fail("model config", "must be a JSON object");
  auto get = [&](const char* key, int& dst) {
    if (!j.contains(key)) return;
    if (!j[key].is_number_integer()) fail(std::string("model.") + key, "must be an integer");
    dst = j[key].get<int>();
  };
  get("input_dim", c.input_dim);
  get("output_dim", c.output_dim);
  get("hidden", c.hidden);
  get("gru_layers", c.gru_layers);
  c.Validate();
}

namespace detail {

Layout Layout::of(const ModelConfig& c) {
  Layout L;
  size_t off = 0;
  const int H = c.hidden;
  auto add = [&](const std::string& name, std::vector<int> shape) {
    size_t n = 1;
    for (int s : shape) n *= size_t(s);
    L.entries.push_back({name, shape, off, n});
    off += n;
    return off - n;
  };
  auto net = [&](const std::string& pfx, int in, NetOffsets& o) {
    o.fc_in_w = add(pfx + "fc_in.weight", {H, in});
    o.fc_in_b = add(pfx + "fc_in.bias", {H});
    o.ln_in_g = add(pfx + "ln_in.weight", {H});
    o.ln_in_b = add(pfx + "ln_in.bias", {H});
    o.gru.resize(c.gru_layers);
    for (int l = 0; l < c.gru_layers; ++l) {
      const std::string k = std::to_string(l);
      o.gru[l].wih = add(pfx + "gru.weight_ih_l" + k, {3 * H, H});
      o.gru[l].whh = add(pfx + "gru.weight_hh_l" + k, {3 * H, H});
      o.gru[l].bih = add(pfx + "gru.bias_ih_l" + k, {3 * H});
      o.gru[l].bhh = add(pfx + "gru.bias_hh_l" + k, {3 * H});
    }
    o.ln_gru_g = add(pfx + "ln_gru.weight", {H});
    o.ln_gru_b = add(pfx + "ln_gru.bias", {H});
    o.fc_out_w = add(pfx + "fc_out.weight", {H, H});
    o.fc_out_b = add(pfx + "fc_out.bias", {H});
    o.ln_out_g = add(pfx + "ln_out.weight", {H});
    o.ln_out_b = add(pfx + "ln_out.bias", {H});
  };
  net("enc.", c.input_dim, L.enc);
  net("pre.", c.output_dim, L.pre);
  L.joint_w = add("joint.weight", {c.output_dim, H});
  L.joint_b = add("joint.bias", {c.output_dim});
  L.total = off;
  return L;
}

}  // namespace detail

std::vector<double> init_params(const ModelConfig& c, uint64_t seed) {
  std::mt19937_64 rng(seed);
  const detail::Layout L = detail::Layout::of(c);
  std::vector<double> out(L.total);
  for (const auto& e : L.entries) {
    double* p = out.data() + e.offset;
    const std::string& n = e.name;
    auto ends = [&](const std::string& s) {
      return n.size() >= s.size() && n.compare(n.size() - s.size(), s.size(), s) == 0;
    };
    if (n.find(".ln_") != std::string::npos) {  // LayerNorm: weight 1, bias 0
      std::fill(p, p + e.size, ends(".weight") ? 1.0 : 0.0);
      continue;
    }
    // GRU: +-1/sqrt(H); Linear weight and bias: +-1/sqrt(fan_in).
    const bool gru = n.find(".gru.") != std::string::npos;
    const int fan_in = gru ? c.hidden : L.entries[&e - &L.entries[0] - (ends(".bias") ? 1 : 0)].shape[1];
    const double bound = 1.0 / std::sqrt(double(fan_in));
    for (size_t i = 0; i < e.size; ++i) p[i] = -bound + 2 * bound * uniform01(rng);
  }
  return out;
}

}  // namespace transgesture
