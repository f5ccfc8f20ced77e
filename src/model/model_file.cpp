#include "model/model_file.hpp"

#include <algorithm>
#include <cstdio>
#include <cmath>
#include <set>

#include "model/config.hpp"
#include "motion/genea.hpp"
#include "motion/skeleton.hpp"
#include "transgesture/bvh.hpp"
#include "transgesture/error.hpp"

namespace transgesture {
using nlohmann::json;

namespace {

constexpr const char* kFormat = "transgesture-model";
constexpr const char* kTensorsOfBundle[] = {"input.mean", "input.std", "output.mean", "output.scale"};

std::vector<int64_t> shape64(const std::vector<int>& s) { return {s.begin(), s.end()}; }

json metadata_json(const SafeTensors& st, const std::string& key) {
  try {
    return json::parse(st.metadata_at(key));
  } catch (const json::exception& e) {
    fail(st.source, "metadata '" + key + "' is not valid JSON: " + e.what());
  }
}

size_t float_elements(const SafeTensors& st) {
  size_t n = 0;
  for (const auto& [name, t] : st.tensors) n += t.bytes.size() / dtype_size(t.dtype);
  return n;
}

std::vector<double> vector_tensor(const SafeTensors& st, const std::string& name, int64_t n) {
  return st.require_shape(name, {n}).to_doubles();
}

}  // namespace

ModelBundle::ModelBundle(const ModelConfig& c)
    : config(c), weights(detail::Layout::of(c).total, 0.f) {}

void put_weights(const ModelConfig& c, const float* w, SafeTensors& st) {
  for (const auto& e : detail::Layout::of(c).entries)
    st.tensors[e.name] = Tensor::from_floats(shape64(e.shape), std::span<const float>(w + e.offset, e.size));
}

void take_weights(const SafeTensors& st, const ModelConfig& c, float* w) {
  std::vector<std::string> problems;
  std::set<std::string> expected;
  for (const auto& e : detail::Layout::of(c).entries) {
    expected.insert(e.name);
    if (!st.has(e.name)) {
      problems.push_back("missing tensor '" + e.name + "'");
      continue;
    }
    const Tensor& t = st.tensors.at(e.name);
    if (t.shape != shape64(e.shape)) {
      problems.push_back("tensor '" + e.name + "' has shape " + shape_string(t.shape) + ", expected " +
                         shape_string(shape64(e.shape)));
      continue;
    }
    if (!dtype_is_float(t.dtype)) {
      problems.push_back("tensor '" + e.name + "' has dtype " + dtype_name(t.dtype) + ", expected a float type");
      continue;
    }
    const std::vector<float> v = t.to_floats();
    std::copy(v.begin(), v.end(), w + e.offset);
  }
  for (const auto& [name, t] : st.tensors) {
    const bool bundle = std::find(std::begin(kTensorsOfBundle), std::end(kTensorsOfBundle), name) != std::end(kTensorsOfBundle);
    if (!expected.count(name) && !bundle) problems.push_back("unexpected tensor '" + name + "'");
  }
  if (problems.empty()) return;
  std::string msg;
  for (size_t i = 0; i < problems.size() && i < 8; ++i) msg += (i ? "; " : "") + problems[i];
  if (problems.size() > 8) msg += "; and " + std::to_string(problems.size() - 8) + " more";
  fail(st.source, "weights do not fit the architecture in its metadata: " + msg);
}

std::string tensor_checksum(const SafeTensors& st) {
  uint64_t h = 14695981039346656037ull;  // FNV-1a 64: offset basis, prime below
  for (const auto& [name, t] : st.tensors)
    for (uint8_t b : t.bytes) h = (h ^ b) * 1099511628211ull;
  char hex[17];
  std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(h));
  return std::string("fnv1a64:") + hex;
}

void ModelBundle::Validate() const {
  const ModelConfig& c = config;
  c.Validate();
  if (const size_t needed = detail::Layout::of(c).total; weights.size() != needed)
    fail("model.weights", std::to_string(weights.size()) + " values, the architecture needs " +
                              std::to_string(needed));
  mfcc.Validate();
  if (mfcc.n_mfcc != c.input_dim) fail("model.mfcc.n_mfcc", "is " + std::to_string(mfcc.n_mfcc) + " but the network takes " + std::to_string(c.input_dim));
  if (static_cast<int>(input_mean.size()) != c.input_dim || input_std.size() != input_mean.size())
    fail("model.input", "mean/std must have input_dim = " + std::to_string(c.input_dim) + " values");
  for (double s : input_std)
    if (!(s > 0) || !std::isfinite(s)) fail("model.input.std", "values must be positive and finite");
  output_stats.Validate();
  if (static_cast<int>(output_stats.dims()) != c.output_dim)
    fail("model.output", "statistics have " + std::to_string(output_stats.dims()) + " dimensions, the network outputs " + std::to_string(c.output_dim));
  if (static_cast<int>(joints.size()) * 3 != c.output_dim)
    fail("model.joints", std::to_string(joints.size()) + " joints do not give output_dim " + std::to_string(c.output_dim));
  if (!(fps > 0) || !std::isfinite(fps)) fail("model.fps", "must be positive and finite");
  if (!(source_fps > 0) || !std::isfinite(source_fps)) fail("model.source_fps", "must be positive and finite");
  const Motion sk = parse_bvh(skeleton_bvh, "model.skeleton_bvh");
  if (sk.num_frames < 1) fail("model.skeleton_bvh", "has no template frame");
  for (const auto& j : joints) sk.skeleton.Require(j);
}

ModelBundle untrained_model(const ModelConfig& config, uint64_t seed) {
  ModelBundle m(config);
  const std::vector<double> w = init_params(config, seed);
  std::copy(w.begin(), w.end(), m.weights.begin());
  m.input_mean.assign(config.input_dim, -20.0);
  m.input_std.assign(config.input_dim, 15.0);
  m.output_stats.mean.assign(config.output_dim, 0.0);
  m.output_stats.scale.assign(config.output_dim, 0.5);
  m.joints = named_joint_set("upper-body");
  m.skeleton_bvh = genea2022_skeleton_bvh();
  m.Validate();
  return m;
}

SafeTensors model_to_safetensors(const ModelBundle& m) {
  m.Validate();
  SafeTensors st;
  put_weights(m.config, m.weights.data(), st);
  const int64_t din = m.config.input_dim, dout = m.config.output_dim;
  st.tensors["input.mean"] = Tensor::from_doubles({din}, m.input_mean);
  st.tensors["input.std"] = Tensor::from_doubles({din}, m.input_std);
  st.tensors["output.mean"] = Tensor::from_doubles({dout}, m.output_stats.mean);
  st.tensors["output.scale"] = Tensor::from_doubles({dout}, m.output_stats.scale);
  st.metadata["format"] = kFormat;
  st.metadata["version"] = "1";
  st.metadata["architecture"] = json(m.config).dump();
  st.metadata["mfcc"] = json(m.mfcc).dump();
  st.metadata["fps"] = json(m.fps).dump();
  st.metadata["source_fps"] = json(m.source_fps).dump();
  st.metadata["joints"] = json(m.joints).dump();
  st.metadata["skeleton_bvh"] = m.skeleton_bvh;
  st.metadata["training"] = m.training.dump();
  st.metadata["checksum"] = tensor_checksum(st);
  return st;
}

ModelBundle model_from_safetensors(const SafeTensors& st) {
  if (!st.metadata.count("format") || st.metadata.at("format") != kFormat)
    fail(st.source, "not a transgesture model file (metadata 'format' is not \"transgesture-model\")");
  if (st.metadata_at("version") != "1") fail(st.source, "unsupported model file version " + st.metadata_at("version"));
  ModelConfig cfg;
  try {
    cfg = metadata_json(st, "architecture").get<ModelConfig>();
    cfg.Validate();
  } catch (const json::exception& e) {
    fail(st.source, std::string("metadata 'architecture': ") + e.what());
  } catch (const Error& e) {
    fail(st.source, std::string("metadata 'architecture': ") + e.what());
  }
  // Checked against the file before allocating, so a corrupt architecture cannot request
  // gigabytes.
  const size_t needed = detail::Layout::of(cfg).total, held = float_elements(st);
  if (needed > held)
    fail(st.source, "the architecture in its metadata needs " + std::to_string(needed) +
                        " parameters but the file holds only " + std::to_string(held) + " values");
  ModelBundle m(cfg);
  take_weights(st, cfg, m.weights.data());
  // After the structural checks, which name a missing or misshapen tensor more precisely.
  if (const auto it = st.metadata.find("checksum"); it != st.metadata.end()) {
    const std::string data = tensor_checksum(st);
    if (it->second != data)
      fail(st.source, "checksum mismatch: the tensor data is corrupt (metadata 'checksum' " + it->second +
                          ", data " + data + ")");
  }
  try {
    m.mfcc = metadata_json(st, "mfcc").get<MfccConfig>();
    m.fps = metadata_json(st, "fps").get<double>();
    // Files from before source_fps was recorded wrote BVH at the model rate.
    m.source_fps = st.metadata.count("source_fps") ? metadata_json(st, "source_fps").get<double>() : m.fps;
    m.joints = metadata_json(st, "joints").get<std::vector<std::string>>();
    m.training = metadata_json(st, "training");
  } catch (const json::exception& e) {
    fail(st.source, std::string("metadata: ") + e.what());
  }
  m.skeleton_bvh = st.metadata_at("skeleton_bvh");
  m.input_mean = vector_tensor(st, "input.mean", cfg.input_dim);
  m.input_std = vector_tensor(st, "input.std", cfg.input_dim);
  m.output_stats.mean = vector_tensor(st, "output.mean", cfg.output_dim);
  m.output_stats.scale = vector_tensor(st, "output.scale", cfg.output_dim);
  try {
    m.Validate();
  } catch (const Error& e) {
    fail(st.source, e.what());
  }
  return m;
}

void save_model(const std::filesystem::path& path, const ModelBundle& m) {
  write_safetensors(path, model_to_safetensors(m));
}

ModelBundle load_model(const std::filesystem::path& path) { return model_from_safetensors(read_safetensors(path)); }

}  // namespace transgesture
