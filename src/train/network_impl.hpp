// Internals of the TransGesture model: the flat parameter layout and the per-network trace
// (activations of T steps x B rows, time-major) with its forward/backward stages.
#pragma once
#include <vector>

#include "nn/packed.hpp"
#include "train/network.hpp"

namespace transgesture::detail {

// One network's weights packed for the per-step products (forward "f": y = x W^T, backward
// "b": dx = dy W). The encoder needs only the recurrent ones.
template <class T>
struct NetPacks {
  nn::PackedMatrix<T> fc_in_f, fc_in_b, fc_out_f, fc_out_b;
  std::vector<nn::PackedMatrix<T>> wih_f, wih_b, whh_f, whh_b;
  void pack(const T* p, const NetOffsets& o, int in, int h, int layers, bool all, bool backward);
};

// All packed weights of the model, rebuilt from the parameters at each training call.
template <class T>
struct Packs {
  NetPacks<T> enc, pre;
  nn::PackedMatrix<T> joint_f, joint_b;
  void pack(const ModelConfig& c, const Layout& L, const T* p, bool stepwise_pre, bool backward);
};

// Activations of one network over `steps` x `batch` rows (row t*batch + b), and, if
// `train`, the buffers of its backward pass.
template <class T>
struct NetTrace {
  NetTrace(int in, int hidden, int layers, int batch, int steps, bool train);
  int in, h, layers, batch, steps;
  const NetPacks<T>* pk = nullptr;  // if set, per-step products use the packed kernel
  std::vector<T> x, a, xhat_in, rstd_in, u, gh, xhat_g, rstd_g, v, xhat_o, rstd_o, e;
  std::vector<std::vector<T>> gi, gates, ghn, hs;  // per layer; hs has steps+1 slots
  // backward
  std::vector<T> dc, dv, du, da, dx;
  std::vector<std::vector<T>> dhout, dgi, dgh, carry;

  T* row(std::vector<T>& buf, int t, int width) { return buf.data() + size_t(t) * batch * width; }
  T* layer_in(int l, int t) { return l == 0 ? row(u, t, h) : row(hs[l - 1], t + 1, h); }
  T* layer_din(int l, int t) { return l == 0 ? row(du, t, h) : row(dhout[l - 1], t, h); }

  // Forward stages on steps [t0, t0+nt) (all non-recurrent) or one recurrent step.
  void forward_in(const T* p, const NetOffsets& o, int t0, int nt);
  void forward_proj(const T* p, const NetOffsets& o, int l, int t0, int nt);
  void forward_recur(const T* p, const NetOffsets& o, int l, int t);
  void forward_out(const T* p, const NetOffsets& o, int t0, int nt);
  void forward_sequence(const T* p, const NetOffsets& o);
  void forward_step(const T* p, const NetOffsets& o, int t);

  // Backward from de (gradient w.r.t. e, same row layout); need_dx fills dx.
  void begin_backward();
  void backward_out(const T* p, const NetOffsets& o, const T* de, int t0, int nt);
  void backward_recur(const T* p, const NetOffsets& o, int l, int t);
  void backward_proj(const T* p, const NetOffsets& o, int l, int t0, int nt);
  void backward_in(const T* p, const NetOffsets& o, int t0, int nt, bool need_dx);
  void backward_sequence(const T* p, const NetOffsets& o, const T* de, bool need_dx);
  void backward_step(const T* p, const NetOffsets& o, const T* de, int t, bool need_dx);
  // Adds all parameter gradients (one GEMM per weight over all rows) into g.
  void backward_params(const NetOffsets& o, const T* de, T* g);
};

// Per-worker training state for a slice of the batch.
template <class T>
struct Worker {
  Worker(const ModelConfig& c, int batch, int steps);
  int batch, steps;
  NetTrace<T> enc, pre;
  std::vector<T> s, yhat, y, dyhat, dout, ds, grad;
  std::vector<uint8_t> mask;
  const Packs<T>* packs = nullptr;  // shared, read-only during a call
};

// Inference buffers for B streams, one step.
template <class T>
struct StepBuffers {
  StepBuffers(const ModelConfig& c, int batch);
  NetTrace<T> enc, pre;
  std::vector<T> s, out;
};

}  // namespace transgesture::detail
