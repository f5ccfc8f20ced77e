// Convolutional layers for the FGD feature extractor (the GENEA embedding net): Conv1d,
// ConvTranspose1d, BatchNorm1d in its training and inference forms, LeakyReLU and the
// autoencoder's L1 motion loss. Same conventions as nn.hpp: row-major batches of `n` samples
// of [channels, length] (PyTorch's NCL), raw pointers, no allocation (convolutions take a
// caller-owned workspace). Templated on the scalar; float trains, double checks gradients.
#pragma once
#include <cstddef>

namespace transgesture::nn {

// Geometry of a 1-D convolution: `cin` input and `cout` output channels, kernel `k`, stride,
// zero padding on both sides. Conv1d weight [cout, cin, k]; ConvTranspose1d weight
// [cin, cout, k] (PyTorch's layouts); bias [cout] in both.
struct ConvShape {
  int cin = 1, cout = 1, k = 1, stride = 1, pad = 0;
  int conv_len(int len) const { return (len + 2 * pad - k) / stride + 1; }        // Conv1d output
  int transpose_len(int len) const { return (len - 1) * stride - 2 * pad + k; }   // ConvTranspose1d output
  void Validate(int len) const;  // throws Error for a non-positive size or output length
};

// Workspace elements one call needs for input length `len`.
size_t conv1d_workspace(const ConvShape& s, int len);
size_t conv_transpose1d_workspace(const ConvShape& s, int len);

// ---- Conv1d: x [n, cin, len] -> y [n, cout, conv_len(len)].
template <class T>
void conv1d_forward(int n, int len, const ConvShape& s, const T* x, const T* w, const T* b, T* y, T* work);
// dx [n, cin, len] = (or +=, with accumulate) the input gradient of dy.
template <class T>
void conv1d_backward_input(int n, int len, const ConvShape& s, const T* dy, const T* w, T* dx, bool accumulate,
                           T* work);
// dw += ..., db += ... (bias may be null for no bias).
template <class T>
void conv1d_backward_params(int n, int len, const ConvShape& s, const T* x, const T* dy, T* dw, T* db, T* work);

// ---- ConvTranspose1d: x [n, cin, len] -> y [n, cout, transpose_len(len)].
template <class T>
void conv_transpose1d_forward(int n, int len, const ConvShape& s, const T* x, const T* w, const T* b, T* y,
                              T* work);
template <class T>
void conv_transpose1d_backward_input(int n, int len, const ConvShape& s, const T* dy, const T* w, T* dx,
                                     bool accumulate, T* work);
template <class T>
void conv_transpose1d_backward_params(int n, int len, const ConvShape& s, const T* x, const T* dy, T* dw, T* db,
                                      T* work);

// ---- BatchNorm1d over [n, c, l] (l = 1 for [n, c] input), per channel over n·l values,
// eps 1e-5, momentum 0.1 as torch.nn.BatchNorm1d.
inline constexpr double kBatchNormEps = 1e-5;
inline constexpr double kBatchNormMomentum = 0.1;
// Training form: normalises with the batch's mean and biased variance; stores xhat [n, c, l]
// and rstd [c] for the backward pass; updates the running statistics (unbiased variance)
// when running_mean/running_var are not null. Needs n·l >= 2.
template <class T>
void batchnorm_train_forward(int n, int c, int l, const T* x, const T* gamma, const T* beta, T* xhat, T* rstd,
                             T* y, T* running_mean, T* running_var);
template <class T>
void batchnorm_train_backward_input(int n, int c, int l, const T* dy, const T* gamma, const T* xhat,
                                    const T* rstd, T* dx);
// Inference form: normalises with the running statistics; xhat may be null.
template <class T>
void batchnorm_eval_forward(int n, int c, int l, const T* x, const T* gamma, const T* beta, const T* running_mean,
                            const T* running_var, T* xhat, T* y);
template <class T>
void batchnorm_eval_backward_input(int n, int c, int l, const T* dy, const T* gamma, const T* running_var, T* dx);
// Both forms: dgamma += Σ dy·xhat, dbeta += Σ dy per channel.
template <class T>
void batchnorm_backward_params(int n, int c, int l, const T* dy, const T* xhat, T* dgamma, T* dbeta);

// ---- LeakyReLU: y = x for x > 0, slope·x otherwise (slope >= 0); dx = dy·(y > 0 ? 1 : slope).
// In place is allowed (y == x, dx == dy).
template <class T>
void leaky_relu_forward(size_t count, double slope, const T* x, T* y);
template <class T>
void leaky_relu_backward(size_t count, double slope, const T* y, const T* dy, T* dx);

// ---- The GENEA autoencoder loss on [batch, frames, dim]: per sample, the mean |pred − target|
// plus the mean |Δpred − Δtarget| of frame differences, summed over the batch. Writes dL/dpred
// when dpred is not null (sign(0) = 0, as PyTorch). Needs frames >= 2.
template <class T>
double l1_motion_loss(int batch, int frames, int dim, const T* pred, const T* target, T* dpred);

}  // namespace transgesture::nn
