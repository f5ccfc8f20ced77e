// Model files: one self-contained safetensors file holding everything `generate` needs.
//
// Tensors: the network's weights under PyTorch names and shapes (enc.fc_in.weight, ...,
// joint.bias; F32), plus input.mean / input.std (MFCC standardisation, F64) and
// output.mean / output.scale (motion normalisation, F64).
// Metadata (strings): format = "transgesture-model", version = "1", architecture (JSON
// ModelConfig), mfcc (JSON MfccConfig), fps, source_fps (frame rate of the training capture,
// the default BVH output rate; optional, older files: = fps), joints (JSON list), skeleton_bvh
// (BVH text whose single frame is the template pose), training (JSON, informational), checksum
// ("fnv1a64:<16 hex digits>" over every tensor's bytes in name order; checked on load when
// present, so a flipped bit in the weights is an error rather than different motion).
#pragma once
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "audio/mfcc_json.hpp"
#include "model/config.hpp"
#include "model/safetensors.hpp"
#include "motion/motion_features.hpp"

namespace transgesture {

struct ModelBundle {
  explicit ModelBundle(const ModelConfig& c = {});
  ModelConfig config;
  std::vector<float> weights;  // [Layout::of(config).total], canonical order
  MfccConfig mfcc;
  double fps = 30.0;         // the network's frame rate (features and outputs)
  double source_fps = 30.0;  // frame rate of the reference training capture (BVH output rate)
  std::vector<double> input_mean, input_std;  // [input_dim]
  NormStats output_stats;                     // [output_dim]
  std::vector<std::string> joints;            // output_dim / 3 names, in output order
  std::string skeleton_bvh;                   // skeleton + template pose (one frame)
  nlohmann::json training = nlohmann::json::object();

  // Checks that every part fits the others; throws Error naming the field.
  void Validate() const;
};

// Weights only, by name (used by model files and checkpoints): `w` in canonical order.
void put_weights(const ModelConfig& c, const float* w, SafeTensors& st);
// Copies every weight from `st` into `w`, checking names and shapes; throws Error listing
// missing, misshapen and unexpected tensors.
void take_weights(const SafeTensors& st, const ModelConfig& c, float* w);

// "fnv1a64:<hex>" of every tensor's bytes in name order (the data section as written).
std::string tensor_checksum(const SafeTensors& st);

// An untrained network (PyTorch initialisation from `seed`) for the GENEA 2022 upper body with
// fixed, plausible statistics (MFCC mean -20 / std 15, motion mean 0 / scale 0.5): for tests,
// benchmarks, and trying the API before training a model.
ModelBundle untrained_model(const ModelConfig& config, uint64_t seed);

SafeTensors model_to_safetensors(const ModelBundle& m);
ModelBundle model_from_safetensors(const SafeTensors& st);
void save_model(const std::filesystem::path& path, const ModelBundle& m);  // atomic
ModelBundle load_model(const std::filesystem::path& path);

}  // namespace transgesture
