// The FGD feature extractor: the GENEA numerical evaluations' embedding net (the convolutional
// pose autoencoder of Yoon et al. 2020, "Speech Gesture Generation from the Trimodal Context"),
// rebuilt on our kernels. Input windows x [batch, frames, dim] of z-normalised joint positions.
//
// Encoder: 3 × (Conv1d k3 | k3 | k4 stride 2, BatchNorm1d, LeakyReLU 0.2): dim→32→64→64,
//   Conv1d 64→32 k3, flatten, Linear→256, BN, LeakyReLU(1), Linear→128, BN, LeakyReLU(1),
//   Linear→32 = the feature. (The reference writes nn.LeakyReLU(True), whose negative slope is
//   True == 1: those two activations are the identity; we keep them so the layers match.)
// Decoder: Linear 32→64, BN, LeakyReLU(1), Linear→4·frames, view [4, frames],
//   2 × (ConvTranspose1d k3, BN, LeakyReLU 0.2): 4→32→32, Conv1d 32→32 k3, Conv1d 32→dim k3.
// Parameters and buffers carry the reference's state_dict names (pose_encoder.net.0.0.weight,
// ..., decoder.net.7.bias). Templated on the scalar: float trains, double checks gradients.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "nn/conv.hpp"

namespace transgesture::fgd {

enum class LayerKind { Conv, ConvTranspose, Linear, BatchNorm, LeakyRelu };

struct Layer {
  LayerKind kind;
  std::string name;      // state_dict prefix ("" for activations)
  int in_c, in_l;        // per-sample input [channels, length] (Linear: [features, 1])
  int out_c, out_l;
  nn::ConvShape conv;    // Conv / ConvTranspose geometry
  double slope = 0;      // LeakyRelu
  size_t w = 0, b = 0;   // offsets into params (weight, bias; BN: gamma, beta)
  size_t rm = 0, rv = 0; // BN: offsets into buffers (running mean, running var)
};

struct TensorInfo {
  std::string name;
  std::vector<int64_t> shape;
  size_t offset = 0, size = 0;
};

inline constexpr int kFeatureDim = 32;

template <class T>
class EmbeddingNet {
 public:
  // Throws Error for dim < 1 or frames < 14 (the encoder's downsampling needs them).
  EmbeddingNet(int dim, int frames);
  int dim() const { return dim_; }
  int frames() const { return frames_; }

  std::vector<T> params, grads;  // flat, in state_dict order of the parameters
  std::vector<T> buffers;        // BN running means and variances
  int64_t batches_tracked = 0;   // BN num_batches_tracked (the same for every BN)
  const std::vector<TensorInfo>& param_info() const { return param_info_; }
  const std::vector<TensorInfo>& buffer_info() const { return buffer_info_; }
  const std::vector<Layer>& layers() const { return layers_; }

  // PyTorch's default initialisation (uniform ±1/sqrt(fan_in) for weights and biases,
  // BN gamma 1, beta 0, running mean 0, var 1) from `seed`.
  void init(uint64_t seed);

  // x [batch, frames, dim] -> feat [batch, 32] and, if recon is not null, recon
  // [batch, frames, dim]. train: BN uses batch statistics and updates its running ones.
  void forward(int batch, const T* x, bool train, T* feat, T* recon);
  // Encoder only (inference form): the FGD feature.
  void encode(int batch, const T* x, T* feat);
  // After forward(train = true) with recon: accumulates dL/dparams into grads from
  // drecon [batch, frames, dim].
  void backward(const T* drecon);

 private:
  void run(int batch, size_t first, size_t last, bool train);
  int dim_, frames_;
  size_t encoder_end_ = 0;  // layers [0, encoder_end_) are the encoder
  std::vector<Layer> layers_;
  std::vector<TensorInfo> param_info_, buffer_info_;
  int batch_ = 0;
  bool trained_forward_ = false;
  std::vector<std::vector<T>> acts_;  // acts_[i] [batch, in_c, in_l] of layer i; last = output
  std::vector<std::vector<T>> xhat_, rstd_;  // BN saved values, per layer
  std::vector<T> work_, grad_a_, grad_b_;
};

}  // namespace transgesture::fgd
