// The network's architecture and its parameters as PyTorch names them: the one flat layout
// that model files, the inference kernels and the training engine all read.
#pragma once
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

namespace transgesture {

struct ModelConfig {
  int input_dim = 13;   // MFCCs
  int output_dim = 54;  // 3 * joints
  int hidden = 256;
  int gru_layers = 2;
  void Validate() const;  // throws Error naming the bad field
};
void to_json(nlohmann::json& j, const ModelConfig& c);
void from_json(const nlohmann::json& j, ModelConfig& c);  // missing fields keep defaults

namespace detail {

// Offsets of one network's tensors in the flat parameter array.
struct NetOffsets {
  size_t fc_in_w, fc_in_b, ln_in_g, ln_in_b;
  struct Gru {
    size_t wih, whh, bih, bhh;
  };
  std::vector<Gru> gru;
  size_t ln_gru_g, ln_gru_b, fc_out_w, fc_out_b, ln_out_g, ln_out_b;
};

// Canonical order: enc.*, pre.*, joint.* (PyTorch names and shapes, [out, in] for weights).
struct Layout {
  NetOffsets enc, pre;
  size_t joint_w, joint_b, total;
  struct Entry {
    std::string name;
    std::vector<int> shape;
    size_t offset, size;
  };
  std::vector<Entry> entries;
  static Layout of(const ModelConfig& c);
};

}  // namespace detail

// PyTorch's default initialisation from a seeded RNG, in canonical order: LayerNorm weight 1
// and bias 0, GRU +-1/sqrt(H), Linear weight and bias +-1/sqrt(fan_in). Drawn in double so
// float and double models start from the same values.
std::vector<double> init_params(const ModelConfig& c, uint64_t seed);

}  // namespace transgesture
