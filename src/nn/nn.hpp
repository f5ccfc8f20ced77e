// Neural-network kernels for the TransGesture engine: row-major batches of `n` rows, raw
// pointers, no allocation. Each layer has a forward, an input-gradient and a parameter-gradient
// function, so the trainer can run input gradients per time step inside a recurrence and
// accumulate parameter gradients afterwards with one big GEMM over all T*B rows.
// Templated on the scalar (float trains; double exercises the same code in gradient checks).
#pragma once
#include <cstddef>
#include <cstdint>
#include <vector>

namespace transgesture::nn {

// C[M,N] = alpha * op(A) * op(B) + beta * C, all row-major (OpenBLAS).
template <class T>
void gemm(bool trans_a, bool trans_b, int m, int n, int k, T alpha, const T* a, int lda,
          const T* b, int ldb, T beta, T* c, int ldc);

// Sets OpenBLAS's thread count (a process-wide setting).
void set_blas_threads(int n);

// ---- Linear: y[n,out] = x[n,in] W^T + b, W is [out,in] as in PyTorch.
template <class T>
void linear_forward(int n, int in, int out, const T* x, const T* w, const T* b, T* y);
// dx[n,in] = dy W (accumulate: dx += dy W).
template <class T>
void linear_backward_input(int n, int in, int out, const T* dy, const T* w, T* dx,
                           bool accumulate);
// dW += dy^T x, db += column sums of dy.
template <class T>
void linear_backward_params(int n, int in, int out, const T* x, const T* dy, T* dw, T* db);

// ---- LayerNorm over rows of width h (biased variance, eps 1e-5 as torch.nn.LayerNorm).
inline constexpr double kLayerNormEps = 1e-5;
// Stores xhat (normalised input) and rstd (1/sqrt(var+eps)) per row for the backward pass.
template <class T>
void layernorm_forward(int n, int h, const T* x, const T* gamma, const T* beta, T* xhat,
                       T* rstd, T* y);
template <class T>
void layernorm_backward_input(int n, int h, const T* dy, const T* gamma, const T* xhat,
                              const T* rstd, T* dx);
template <class T>
void layernorm_backward_params(int n, int h, const T* dy, const T* xhat, T* dgamma, T* dbeta);

// ---- GRU cell (torch.nn.GRU): gi = x W_ih^T + b_ih, gh = h W_hh^T + b_hh, both [n,3h] in gate
// order r, z, n. Writes gates [n,3h] = (r, z, n), ghn [n,h] = gh's n part, and hnew [n,h].
template <class T>
void gru_cell_forward(int n, int h, const T* gi, const T* gh, const T* hprev, T* gates, T* ghn,
                      T* hnew);
// From dhnew: dgi, dgh [n,3h] (pre-activation gradients) and dhprev = dhnew * z (the direct
// path; the caller adds dgh W_hh).
template <class T>
void gru_cell_backward(int n, int h, const T* dhnew, const T* hprev, const T* gates,
                       const T* ghn, T* dgi, T* dgh, T* dhprev);

// ---- tanh output: y = tanh(x); dx = dy * (1 - y^2).
template <class T>
void tanh_forward(size_t count, const T* x, T* y);
template <class T>
void tanh_backward(size_t count, const T* y, const T* dy, T* dx);

// ---- Losses on time-major predictions/targets [steps, batch, dim] (row (t*batch+b)*dim).
struct LossWeights {
  double vel = 1.0;   // lambda_1
  double mean = 2.0;  // lambda_2
  double var = 5.0;   // lambda_3
  void Validate() const;
};

// Unnormalised sums of squared errors of each term over the sequences given.
struct LossSums {
  double mse = 0, vel = 0, mean = 0, var = 0;
};

// The normalised terms: each is the mean over all its elements.
struct LossTerms {
  double total = 0, mse = 0, vel = 0, mean = 0, var = 0;
};

// Element counts that turn sums into means, for a full batch of `batch` sequences.
struct LossScale {
  double mse, vel, mean, var;
  static LossScale of(int batch, int steps, int dim);
};

// Sums of the four terms over `batch` sequences; if dpred is not null, writes
// dL/dpred (with L the weighted total normalised by `scale`) into it.
//   mse:  (yhat - y)^2 per element
//   vel:  ((yhat_t - yhat_{t-1}) - (y_t - y_{t-1}))^2, t >= 1
//   mean: (mean_t yhat - mean_t y)^2 per sequence and dim
//   var:  (var_t yhat - var_t y)^2, unbiased (steps - 1) variance over time
template <class T>
LossSums loss_forward_backward(int steps, int batch, int dim, const T* pred, const T* target,
                               const LossWeights& w, const LossScale& scale, T* dpred);

LossTerms finish_loss(const LossSums& s, const LossWeights& w, const LossScale& scale);

// ---- Adam exactly as torch.optim.Adam (no weight decay, no amsgrad).
struct AdamConfig {
  double lr = 1e-3, beta1 = 0.9, beta2 = 0.999, eps = 1e-8;
  void Validate() const;
};

struct AdamState {
  int64_t step = 0;
  std::vector<float> m, v;  // first and second moments, one per parameter element
};

// One update of `count` parameters from their gradients; resizes empty state.
template <class T>
void adam_step(const AdamConfig& cfg, AdamState& state, size_t count, T* params, const T* grads);

}  // namespace transgesture::nn
