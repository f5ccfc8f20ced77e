// Internals of the inference library: the packed network (kernels.cpp), the per-session and
// per-batch buffers (stream.cpp), and Access, the library's own way to a Generator's model.
#pragma once
#include <atomic>
#include <cstdint>
#include <memory>
#include <new>
#include <vector>

#include "model/model_file.hpp"
#include "motion/savgol.hpp"
#include "motion/skeleton.hpp"
#include "transgesture/mfcc.hpp"
#include "transgesture/transgesture.hpp"
#include "util/spin_worker.hpp"

namespace transgesture::detail {

// Packed weights are stored in blocks of kBlock rows (the last padded with zero rows).
constexpr int kBlock = 16;

// Storage on 64-byte boundaries: the kernels' 64-byte weight loads then never straddle two
// cache lines (malloc's 16-byte alignment made some layers stream ~1.5x slower).
template <class T>
struct CacheAligned {
  using value_type = T;
  static constexpr std::align_val_t kAlign{64};
  CacheAligned() = default;
  template <class U>
  CacheAligned(const CacheAligned<U>&) {}
  T* allocate(size_t n) { return static_cast<T*>(::operator new(n * sizeof(T), kAlign)); }
  void deallocate(T* p, size_t) { ::operator delete(p, kAlign); }
  friend bool operator==(CacheAligned, CacheAligned) { return true; }
};
template <class T>
using AlignedVector = std::vector<T, CacheAligned<T>>;

// y[b, r] = dot(W[r], x[b]) + bias[r]: one chain of FMAs over k in order per row (kernels.cpp
// says exactly), the same whatever the batch, so batched and solo steps agree bitwise.
// W is stored as fp32, fp16, int16 or int8 (with a per-row scale), in blocks [in][kBlock]:
// weight (r, k) at index(r, k). scale (1 for fp32 and fp16) and bias are padded to whole
// blocks. apply() runs the best kernel for this CPU (kernels.cpp, chosen at run time).
struct PackedLinear {
  int in = 0, out = 0;
  Precision precision = Precision::fp32;
  AlignedVector<float> w32;
  std::vector<float> scale, bias;
  AlignedVector<uint16_t> w16;
  AlignedVector<int16_t> wi16;
  AlignedVector<int8_t> w8;
  PackedLinear() = default;
  PackedLinear(const float* w, const float* b, int out, int in, Precision p);
  int blocks() const { return (out + kBlock - 1) / kBlock; }
  static size_t index(int in, int r, int k) { return (size_t(r / kBlock) * in + k) * kBlock + r % kBlock; }
  size_t index(int r, int k) const { return index(in, r, k); }
  // x [B, in] (row stride ldx), y [B, out] (row stride ldy); scratch of at least
  // scratch_floats(in, B) floats (a batch's row blocks decoded to fp32).
  void apply(int batch, const float* x, int ldx, float* y, int ldy, float* scratch) const;
  // Rows [r0, r1) of y only (r0 a multiple of kRowAlign, whole blocks): each row's arithmetic
  // is the same as in apply(), so two threads that share a product by rows get it bitwise.
  void apply_rows(int r0, int r1, int batch, const float* x, int ldx, float* y, int ldy, float* scratch) const;
  static constexpr int kRowAlign = kBlock;
  static size_t scratch_floats(int in, int batch) { return batch > 1 ? size_t(4 * kBlock) * in : 0; }
  size_t bytes() const;
};

struct PackedNet {
  int in = 0, h = 0, layers = 0;
  PackedLinear fc_in, fc_out;
  std::vector<PackedLinear> wih, whh;
  std::vector<float> ln_in_g, ln_in_b, ln_gru_g, ln_gru_b, ln_out_g, ln_out_b;
};

struct PackedModel {
  PackedNet enc, pre;
  PackedLinear joint;
  int h = 0, d = 0;
  size_t bytes() const;
};

PackedModel pack_model(const ModelBundle& m, Precision p);

// fp32 -> IEEE binary16 bits, round to nearest even (the fp16 weights).
uint16_t f16_from_f32(float f);
// The GRU cell after its two products: gi, gh [batch, 3h] (gate order r, z, n; gi is
// overwritten), hs [batch, h] in and out. On the dispatched SIMD target (kernels.cpp).
void gru_cell(int batch, int h, float* gi, const float* gh, float* hs);
// Name of the SIMD target the kernels run on (e.g. "AVX2", "AVX3", "NEON", "EMU128").
const char* dispatched_target();

// Scratch of one network's step on up to `cap` streams.
struct NetScratch {
  NetScratch(const PackedModel& m, int cap);
  std::vector<float> a, u, gi, gh, scratch;  // [cap, H] twice, [cap, 3H] twice, scratch_floats(widest in, cap)
};

struct BatchBuffers;
// StreamOptions::threads = 2: the audio encoder's step runs on a worker thread (created with
// the stream) while the caller runs the prediction network; they join for the joint network.
// The caller also has the joint network and the frame's post-processing, so the worker first
// takes rows [split, 3H) (the n gate's) of the prediction net's last recurrent product, whh h,
// which needs only the previous state: the two threads then have about as much work each.
struct EncoderThread {
  explicit EncoderThread(const PackedModel& m);
  NetScratch s;               // the worker's own (one stream)
  const PackedModel* model = nullptr;
  BatchBuffers* b = nullptr;  // the job: the encoder over b's x_enc, h_enc -> e_enc
  int split = 0;              // first row of the prediction net's last whh the worker computes
  AlignedVector<float> gh_pre;  // [3H]: that product (rows [0, split) written by the caller)
  std::atomic<bool> gh_ready{false};  // the worker's rows are in gh_pre
  SpinWorker worker;          // last: joined before the rest goes
};

// Two threads share each product of a step by rows: a persistent worker takes rows
// [split, out), the caller [0, split), with one hand-off per product and no system call.
// Rows are computed as in one thread, so results are bitwise the same. Each core then streams
// half of every layer, but the hand-offs cost more than that gains: a stream uses its encoder
// thread and generate() its encoder a batch ahead (EncodeAhead) instead; benchmarks compare.
class RowSplit {
 public:
  RowSplit(const PackedModel& m, int cap);  // products of up to `cap` rows of input
  void apply(const PackedLinear& L, int batch, const float* x, int ldx, float* y, int ldy, float* scratch);

 private:
  static void run(void* self);
  const PackedLinear* L_ = nullptr;
  int split_ = 0, batch_ = 0, ldx_ = 0, ldy_ = 0;
  const float* x_ = nullptr;
  float* y_ = nullptr;
  std::vector<float> scratch_;  // the worker's: scratch_floats(widest stride, cap)
  SpinWorker worker_;           // last: joined before the rest goes
};

// Scratch of one batched step on up to `cap` streams.
struct BatchBuffers {
  BatchBuffers(const PackedModel& m, int cap, int threads = 1);  // threads: 1 or 2
  ~BatchBuffers();
  int cap;
  std::vector<Stream*> active;
  // Per net: input [cap, in]; GRU states [layers][cap, H]; e [cap, H].
  std::vector<float> x_enc, x_pre, e_enc, e_pre, out;
  NetScratch s;
  std::vector<std::vector<float>> h_enc, h_pre;
  std::unique_ptr<EncoderThread> enc_thread;  // threads = 2 only
  // Offline: the encoder outputs [B, H] computed beforehand (encode_frames); then the step
  // runs only the prediction and joint networks (x_enc and h_enc are left as they are).
  const float* e_enc_given = nullptr;
  RowSplit* rows = nullptr;  // when set, every product of the step is shared with its worker
};

// One batched step: reads x_enc/x_pre and h_enc/h_pre, writes them and out [B, D]. With an
// enc_thread the encoder runs there; the arithmetic is the same, so are the outputs (bitwise).
void packed_step(const PackedModel& m, BatchBuffers& b, int batch);

// The audio encoder over up to `cap` frames of one clip at once: the input projections as
// matrix products over all frames, only the recurrence stepping. Keeps the GRU state across
// calls. Each frame's arithmetic is the streaming step's, so outputs equal streaming.
struct EncoderBuffers {
  EncoderBuffers(const PackedModel& m, int cap);
  int cap;
  std::vector<float> p0, p1, gi, gh, scratch;  // [cap, H] twice, [cap, 3H], [3H], 4 rows
  std::vector<std::vector<float>> h;           // [layers][H]
};
// x [T, enc.in] standardised features -> e [T, H], T <= cap; rows: see RowSplit.
void encode_frames(const PackedModel& m, EncoderBuffers& eb, int T, const float* x, float* e,
                   RowSplit* rows = nullptr);

struct GeneratorImpl {
  ModelBundle bundle;
  GeneratorOptions options;
  PackedModel packed;
  Motion skeleton;                  // skeleton + template frame (root rotations zeroed)
  std::vector<double> template_values;
  std::vector<int> joints;
  std::vector<ChannelLayout> layouts;
  std::vector<float> in_mean, in_inv_std;
  int channels = 0, d = 0, in = 0;
};

// Output queue entry storage: parallel rings of bvh / raw / expmap rows.
struct FrameQueue {
  std::vector<double> bvh, expm;
  std::vector<float> raw;
  size_t cap = 0, head = 0, size = 0;
  int c = 0, d = 0;
  void init(int channels, int dims, size_t capacity);
  void grow();
  void clear() { head = size = 0; }
};

struct StreamBuffers {
  StreamBuffers(const GeneratorImpl& g, int lookahead);  // lookahead: 0..max, validated
  MfccExtractor mfcc;
  SavgolStream savgol;
  int64_t next_input = 0;   // next MFCC frame to step
  int64_t emitted = 0;      // frames produced (queued or taken)
  int64_t taken = 0;
  bool flushed = false;
  std::vector<float> h_enc, h_pre, y_prev;  // [layers*H] each, [D]
  std::vector<float> raw_ring;              // [ring, D], frame t at slot t % ring
  int ring = 0;
  std::vector<double> den, smooth, last_bvh;
  FrameQueue queue;
};

struct EncodeBatched;  // generate.cpp
struct EncodeAhead;    // generate.cpp

// For tests and benchmarks: a Generator from a model in memory, and read access
// to what it was built from.
struct Access {
  static Generator make(ModelBundle bundle, const GeneratorOptions& options = {});
  static const GeneratorImpl& impl(const Generator& g) { return *g.impl_; }
  static const ModelBundle& model(const Generator& g) { return g.impl_->bundle; }
  // Generator::Step and Stream::Decode: one batched network step per chunk of streams.
  static int step(const GeneratorImpl& g, std::span<Stream* const> streams, BatchBuffers& b);
  // A stream's own batch of one (Decode's; with its encoder thread if threads = 2).
  static BatchBuffers& solo(Stream& s) { return *s.solo_; }
  // Offline: steps every pending frame of `s`, the encoder batched over them (generate.cpp).
  static void decode_batched(const GeneratorImpl& g, Stream& s, EncodeBatched& a, BatchBuffers& b);
  // The same on two threads: the worker encodes the frames that came in while the caller
  // steps the frames encoded before (generate.cpp).
  static void decode_ahead(const GeneratorImpl& g, Stream& s, EncodeAhead& ea, BatchBuffers& b);
};

}  // namespace transgesture::detail
