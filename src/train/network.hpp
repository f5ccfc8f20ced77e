// The TransGesture network (RNN-Transducer style, paper section 2.2):
//   audio encoder    x_t      -> Linear(in,H) -> LN -> GRU(H,H,L) -> LN -> Linear(H,H) -> LN -> e_t
//   prediction net   yhat_t-1 -> the same shape (in = D)                                   -> p_t
//   joint            yhat_t = tanh(Linear(H,D)(e_t + p_t)),  yhat_-1 = 0 (the mean pose)
// Parameters are float32 (Model<float>) in one flat array in PyTorch's names and shapes;
// Model<double> is the same code in double for finite-difference checks.
//
// Training (forward_backward): inputs x [B,T,in] already standardised, targets y [B,T,D]
// normalised. Everything that does not depend on the recurrence runs as one GEMM over all
// T*B frames; per time step only the recurrent products run. The batch is split over
// `threads` workers (each single-threaded BLAS), whose gradients are summed in a fixed order:
// same seed and thread count give the same model.
//
// Feedback at step t (t >= 1) for sequence b: mask[t*B + b] = 1 feeds the ground truth
// y_{t-1}, 0 feeds the network's own yhat_{t-1} (gradients flow through it). Modes:
//   model     all 0;  teacher  all 1;
//   scheduled each (step, sequence) independently 1 with probability p, drawn from the caller's
//             RNG in t-major order (the trainer anneals p).
#pragma once
#include <cstdint>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "model/config.hpp"
#include "nn/nn.hpp"

namespace transgesture {

enum class Feedback { model, teacher, scheduled };
Feedback parse_feedback(const std::string& s);  // "model" | "teacher" | "scheduled"
std::string to_string(Feedback f);

// 1 = ground truth fed at (t, b); see the header comment. p is used by `scheduled` only.
std::vector<uint8_t> make_feedback_mask(Feedback f, int batch, int steps, double p,
                                        std::mt19937_64& rng);

// One named parameter tensor: PyTorch name and shape ([out, in] for weights).
template <class T>
struct ParamRef {
  std::string name;
  std::vector<int> shape;
  size_t size;  // number of elements
  T* data;
  T* grad;
};

// Caller-owned state of B independent streams: every GRU layer's state of both networks and
// the previous output. reset() returns them to the start of a sequence (zeros).
template <class T>
struct StreamState {
  StreamState(const ModelConfig& c, int batch);
  void reset();
  int batch;
  std::vector<T> enc_h, pre_h;  // [layers, B, H] each
  std::vector<T> y_prev;        // [B, D]
};

namespace detail {
template <class T>
struct StepBuffers;
template <class T>
struct Worker;
struct Layout;
template <class T>
struct Packs;
}  // namespace detail

// Preallocated scratch for Model::step on B streams; step() never allocates.
template <class T>
class StepWorkspace {
 public:
  StepWorkspace(const ModelConfig& c, int batch);
  ~StepWorkspace();
  StepWorkspace(StepWorkspace&&) noexcept;
  int batch() const;
  detail::StepBuffers<T>& buffers() { return *buf_; }

 private:
  std::unique_ptr<detail::StepBuffers<T>> buf_;
};

template <class T>
class Model {
 public:
  explicit Model(const ModelConfig& cfg);
  ~Model();
  Model(Model&&) noexcept;
  Model& operator=(Model&&) noexcept;

  const ModelConfig& config() const { return cfg_; }
  // PyTorch default initialisation from a seeded RNG (parameters in canonical order).
  void init(uint64_t seed);

  // All parameters in canonical order (enc.*, pre.*, joint.*), pointing into flat storage.
  std::vector<ParamRef<T>> params();
  size_t num_params() const { return data_.size(); }
  T* data() { return data_.data(); }
  const T* data() const { return data_.data(); }
  T* grad() { return grad_.data(); }
  void zero_grad();

  // workers: batch split over this many threads (each with 1 BLAS thread); with one worker,
  // BLAS itself uses blas_threads. Set before training; sets OpenBLAS's global thread count.
  void set_threads(int workers, int blas_threads = 1);
  int threads() const { return workers_n_; }

  // Forward + backward on a batch; ADDS the gradient of the total loss to grad().
  nn::LossTerms forward_backward(const T* x, const T* y, int batch, int steps, Feedback f,
                                 const nn::LossWeights& w, double p, std::mt19937_64& rng);
  // The same with an explicit feedback mask [steps * batch]. An all-ones mask uses the
  // sequence-parallel teacher path unless `stepwise` (tests compare both).
  nn::LossTerms forward_backward_masked(const T* x, const T* y, int batch, int steps,
                                        const uint8_t* mask, const nn::LossWeights& w,
                                        bool stepwise = false);
  // Loss without gradients (validation). If pred is given it receives yhat [B,T,D].
  nn::LossTerms loss_only(const T* x, const T* y, int batch, int steps, const uint8_t* mask,
                          const nn::LossWeights& w, T* pred = nullptr);

  // Free-running inference on one sequence: x [T,in] -> yhat [T,D], from yhat_-1 = 0.
  std::vector<T> run(const T* x, int steps) const;
  // Advances B streams by one frame: x [B,in] -> y [B,D]; updates state. No allocation.
  void step(const T* x, StreamState<T>& state, StepWorkspace<T>& ws, T* y) const;

 private:
  nn::LossTerms evaluate(const T* x, const T* y, int batch, int steps, const uint8_t* mask,
                         const nn::LossWeights& w, bool stepwise, bool backward, T* pred);
  ModelConfig cfg_;
  std::unique_ptr<detail::Layout> layout_;
  std::vector<T> data_, grad_;
  int workers_n_ = 1;
  std::vector<std::unique_ptr<detail::Worker<T>>> workers_;
  std::unique_ptr<detail::Packs<T>> packs_;  // weights packed for the per-step products
};

extern template class Model<float>;
extern template class Model<double>;

}  // namespace transgesture
