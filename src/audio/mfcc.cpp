// MFCC extraction matching torchaudio 0.13 (see mfcc.hpp for the two deliberate differences).
// FFT: Eigen's unsupported FFT module (kissfft backend), in double precision.
#include "audio/mfcc_json.hpp"

#include <algorithm>
#include <cmath>
#include <complex>
#include <limits>
#include <nlohmann/json.hpp>
#include <unsupported/Eigen/FFT>

#include "transgesture/error.hpp"

namespace transgesture {
namespace {

constexpr double kAminDb = 1e-10;  // torchaudio's amin for power dB

double hz_to_mel(double hz) { return 2595.0 * std::log10(1.0 + hz / 700.0); }
double mel_to_hz(double mel) { return 700.0 * (std::pow(10.0, mel / 2595.0) - 1.0); }

// Maps any index onto [0, n) by reflecting about the first and last sample (no edge repeat).
int64_t reflect(int64_t i, int64_t n) {
  if (n == 1) return 0;
  const int64_t period = 2 * (n - 1);
  i %= period;
  if (i < 0) i += period;
  return i < n ? i : period - i;
}

// Ortho DCT-II as torchaudio.functional.create_dct: [n_mfcc][n_mels].
std::vector<double> dct_matrix(int n_mfcc, int n_mels) {
  std::vector<double> m(static_cast<size_t>(n_mfcc) * n_mels);
  const double pi = 3.14159265358979323846;
  for (int k = 0; k < n_mfcc; ++k)
    for (int n = 0; n < n_mels; ++n) {
      double v = std::cos(pi / n_mels * (n + 0.5) * k) * std::sqrt(2.0 / n_mels);
      if (k == 0) v /= std::sqrt(2.0);
      m[static_cast<size_t>(k) * n_mels + n] = v;
    }
  return m;
}

void apply_dct(const std::vector<double>& dct, int n_mfcc, int n_mels, const double* mel_db, float* out) {
  for (int k = 0; k < n_mfcc; ++k) {
    const double* row = dct.data() + static_cast<size_t>(k) * n_mels;
    double s = 0.0;
    for (int n = 0; n < n_mels; ++n) s += row[n] * mel_db[n];
    out[k] = static_cast<float>(s);
  }
}

void check(bool ok, const char* field, const std::string& what) {
  if (!ok) fail(std::string("MfccConfig.") + field, what);
}

}  // namespace

// ------------------------------------------------------------------------ config

void MfccConfig::Validate() const {
  check(sample_rate >= 1000 && sample_rate <= 384000, "sample_rate", "must be in [1000, 384000], got " + std::to_string(sample_rate));
  check(n_fft >= 2 && n_fft <= 65536, "n_fft", "must be in [2, 65536], got " + std::to_string(n_fft));
  check(win_length >= 1 && win_length <= n_fft, "win_length", "must be in [1, n_fft], got " + std::to_string(win_length));
  check(n_mels >= 1 && n_mels <= n_fft / 2 + 1, "n_mels", "must be in [1, n_fft/2+1], got " + std::to_string(n_mels));
  check(n_mfcc >= 1 && n_mfcc <= n_mels, "n_mfcc", "must be in [1, n_mels], got " + std::to_string(n_mfcc));
  check(fps >= 1 && fps <= sample_rate, "fps", "must be in [1, sample_rate], got " + std::to_string(fps));
  check(hop_samples >= 0 && hop_samples <= 10 * sample_rate, "hop_samples", "must be 0 (exact fps framing) or a positive hop, got " + std::to_string(hop_samples));
  check(std::isfinite(f_min) && f_min >= 0.0, "f_min", "must be >= 0");
  check(std::isfinite(f_max) && f_max > f_min && f_max <= sample_rate / 2, "f_max", "must be in (f_min, sample_rate/2]");
  check(std::isfinite(top_db) && top_db > 0.0, "top_db", "must be positive");
}

int64_t MfccConfig::FrameCentre(int64_t k) const {
  if (hop_samples > 0) return k * hop_samples;
  // round(k * sr / fps), halves rounded up, in exact integer arithmetic.
  return (2 * k * sample_rate + fps) / (2 * static_cast<int64_t>(fps));
}

int64_t MfccConfig::NumFrames(int64_t n_samples) const {
  if (n_samples <= 0) return 0;
  const int64_t last_centre = n_samples + 2 * (n_fft / 2) - n_fft;
  if (last_centre < 0) return 0;
  if (hop_samples > 0) return 1 + last_centre / hop_samples;
  int64_t k = last_centre * fps / sample_rate;  // close to the answer; settle exactly
  while (FrameCentre(k + 1) <= last_centre) ++k;
  while (k > 0 && FrameCentre(k) > last_centre) --k;
  return k + 1;
}

void to_json(nlohmann::json& j, const MfccConfig& c) {
  j = nlohmann::json{{"sample_rate", c.sample_rate}, {"n_mfcc", c.n_mfcc}, {"n_mels", c.n_mels},
                     {"n_fft", c.n_fft}, {"win_length", c.win_length}, {"fps", c.fps},
                     {"hop_samples", c.hop_samples}, {"f_min", c.f_min}, {"f_max", c.f_max},
                     {"top_db", c.top_db}, {"causal_floor", c.causal_floor}};
}

void from_json(const nlohmann::json& j, MfccConfig& c) {
  if (!j.is_object()) fail("MfccConfig", "expected a JSON object");
  MfccConfig out;
  for (const auto& item : j.items()) {
    // Named copies: clang 14 cannot capture structured bindings in lambdas.
    const std::string key = item.key();
    const nlohmann::json& v = item.value();
    auto get_int = [&](int& dst) {
      if (!v.is_number_integer()) fail("MfccConfig." + key, "expected an integer");
      const auto x = v.get<int64_t>();
      if (x < std::numeric_limits<int>::min() || x > std::numeric_limits<int>::max()) fail("MfccConfig." + key, "out of range");
      dst = static_cast<int>(x);
    };
    auto get_num = [&](double& dst) {
      if (!v.is_number()) fail("MfccConfig." + key, "expected a number");
      dst = v.get<double>();
    };
    if (key == "sample_rate") get_int(out.sample_rate);
    else if (key == "n_mfcc") get_int(out.n_mfcc);
    else if (key == "n_mels") get_int(out.n_mels);
    else if (key == "n_fft") get_int(out.n_fft);
    else if (key == "win_length") get_int(out.win_length);
    else if (key == "fps") get_int(out.fps);
    else if (key == "hop_samples") get_int(out.hop_samples);
    else if (key == "f_min") get_num(out.f_min);
    else if (key == "f_max") get_num(out.f_max);
    else if (key == "top_db") get_num(out.top_db);
    else if (key == "causal_floor") {
      if (!v.is_boolean()) fail("MfccConfig.causal_floor", "expected true or false");
      out.causal_floor = v.get<bool>();
    } else {
      fail("MfccConfig." + key, "unknown key");
    }
  }
  out.Validate();
  c = out;
}

// ------------------------------------------------------------------------ per-frame core

// Everything one frame needs, allocated once: window, mel filters, DCT, FFT buffers. It keeps
// nothing from one frame to the next.
struct MfccExtractor::Core {
  MfccConfig config;
  int n_fft, n_bins, n_mels, n_mfcc;
  std::vector<double> window;            // n_fft, zero outside the centred win_length
  std::vector<int> fb_begin, fb_end;     // nonzero bin range of each mel filter
  std::vector<double> fb;                // [n_mels][n_bins]
  std::vector<double> dct;
  Eigen::FFT<double> fft;
  std::vector<double> frame;             // n_fft windowed samples
  std::vector<std::complex<double>> spec;
  std::vector<double> power, mel_db;

  explicit Core(const MfccConfig& c)
      : config(c), n_fft(c.n_fft), n_bins(c.n_fft / 2 + 1), n_mels(c.n_mels), n_mfcc(c.n_mfcc),
        window(static_cast<size_t>(c.n_fft), 0.0), fb_begin(c.n_mels), fb_end(c.n_mels),
        fb(static_cast<size_t>(c.n_mels) * (c.n_fft / 2 + 1), 0.0), dct(dct_matrix(c.n_mfcc, c.n_mels)),
        frame(static_cast<size_t>(c.n_fft)), spec(static_cast<size_t>(c.n_fft / 2 + 1)),
        power(static_cast<size_t>(c.n_fft / 2 + 1)), mel_db(static_cast<size_t>(c.n_mels)) {
    const double pi = 3.14159265358979323846;
    const int left = (c.n_fft - c.win_length) / 2;  // torch.stft centres a short window
    for (int i = 0; i < c.win_length; ++i) window[static_cast<size_t>(left + i)] = 0.5 - 0.5 * std::cos(2.0 * pi * i / c.win_length);
    build_filters(c);
    fft.SetFlag(Eigen::FFT<double>::HalfSpectrum);
    std::fill(frame.begin(), frame.end(), 0.0);
    fft.fwd(spec.data(), frame.data(), n_fft);  // builds the plan now, not in the hot path
  }

  // HTK triangles on bins linspace(0, sr // 2, n_bins), as torchaudio.functional.melscale_fbanks.
  void build_filters(const MfccConfig& c) {
    std::vector<double> pts(static_cast<size_t>(n_mels) + 2);
    const double m_min = hz_to_mel(c.f_min), m_max = hz_to_mel(c.f_max);
    for (int i = 0; i < n_mels + 2; ++i) pts[i] = mel_to_hz(m_min + (m_max - m_min) * i / (n_mels + 1));
    const double nyquist = c.sample_rate / 2;  // integer division, as torchaudio
    for (int m = 0; m < n_mels; ++m) {
      fb_begin[m] = n_bins;
      fb_end[m] = 0;
      for (int b = 0; b < n_bins; ++b) {
        const double f = n_bins > 1 ? nyquist * b / (n_bins - 1) : 0.0;
        const double down = (f - pts[m]) / (pts[m + 1] - pts[m]);
        const double up = (pts[m + 2] - f) / (pts[m + 2] - pts[m + 1]);
        const double w = std::max(0.0, std::min(down, up));
        fb[static_cast<size_t>(m) * n_bins + b] = w;
        if (w > 0.0) {
          fb_begin[m] = std::min(fb_begin[m], b);
          fb_end[m] = b + 1;
        }
      }
    }
  }

  // Windowed frame (already in `frame`) -> dB mel in `mel_db`. Allocates nothing.
  void log_mel() {
    for (int i = 0; i < n_fft; ++i) frame[i] *= window[i];
    fft.fwd(spec.data(), frame.data(), n_fft);
    for (int b = 0; b < n_bins; ++b) power[b] = std::norm(spec[b]);
    for (int m = 0; m < n_mels; ++m) {
      const double* w = fb.data() + static_cast<size_t>(m) * n_bins;
      double s = 0.0;
      for (int b = fb_begin[m]; b < fb_end[m]; ++b) s += w[b] * power[b];
      mel_db[m] = 10.0 * std::log10(std::max(s, kAminDb));
    }
  }
};

// ------------------------------------------------------------------------ extractor

namespace {
constexpr int64_t kPopBatchRows = 64;  // popped rows are erased in bulk once this many pile up
}  // namespace

// Every extractor a thread runs with the same settings shares one Core: a server's 800 streams
// with their own (42 KB of mel filters, FFT plans and buffers each) missed the cache every frame.
MfccExtractor::Core& MfccExtractor::core(const MfccConfig& c) {
  thread_local std::vector<std::unique_ptr<Core>> cores;
  for (auto& k : cores)
    if (k->config == c) return *k;
  if (cores.size() >= 8) cores.erase(cores.begin());
  cores.push_back(std::make_unique<Core>(c));
  return *cores.back();
}

MfccExtractor::MfccExtractor(const MfccConfig& config, Output output) : config_(config), output_(output) {
  config_.Validate();
  core(config_);  // built on this thread now, not at its first frame
  Reset();
  // Room for the popped rows PopFrames lets pile up (64) and a few live ones, so a stream
  // that pops as it goes never grows the store.
  frames_.reserve(static_cast<size_t>(kPopBatchRows * 2 * Dim()));
}

MfccExtractor::~MfccExtractor() = default;

void MfccExtractor::Reset() {
  resampler_.reset();
  input_rate_ = 0;
  resampled_.clear();
  buf_.clear();
  buf_start_ = total_ = next_frame_ = frames_first_ = popped_rows_ = 0;
  finished_ = false;
  running_max_db_ = -std::numeric_limits<double>::infinity();
  frames_.clear();
}

void MfccExtractor::AcceptWaveform(int sample_rate, const float* samples, size_t n) {
  const char* where = "MfccExtractor::AcceptWaveform";
  if (finished_) fail(where, "input after InputFinished(); call Reset() first");
  if (sample_rate < 1) fail(where, "sample rate must be positive, got " + std::to_string(sample_rate));
  if (input_rate_ == 0) {
    input_rate_ = sample_rate;
    if (sample_rate != config_.sample_rate) resampler_ = std::make_unique<Resampler>(sample_rate, config_.sample_rate);
  } else if (sample_rate != input_rate_) {
    fail(where, "sample rate changed from " + std::to_string(input_rate_) + " to " + std::to_string(sample_rate) + " Hz");
  }
  for (size_t i = 0; i < n; ++i)
    if (!std::isfinite(samples[i])) fail(where, "sample " + std::to_string(total_ + static_cast<int64_t>(i)) + " is NaN or infinite");
  if (resampler_) {
    resampled_.clear();
    resampler_->Process(samples, n, resampled_);
    append_samples(resampled_.data(), resampled_.size());
  } else {
    append_samples(samples, n);
  }
  compute_ready_frames();
}

void MfccExtractor::InputFinished() {
  if (finished_) return;
  if (resampler_) {
    resampled_.clear();
    resampler_->Finish(resampled_);
    append_samples(resampled_.data(), resampled_.size());
  }
  finished_ = true;
  compute_ready_frames();
}

void MfccExtractor::append_samples(const float* s, size_t n) {
  buf_.insert(buf_.end(), s, s + n);
  total_ += static_cast<int64_t>(n);
}

const float* MfccExtractor::Frame(int64_t i) const {
  if (i < frames_first_ || i >= NumFramesReady())
    fail("MfccExtractor::Frame", "frame " + std::to_string(i) + " is not available (have [" + std::to_string(frames_first_) +
                                     ", " + std::to_string(NumFramesReady()) + "))");
  return frames_.data() + static_cast<size_t>(popped_rows_ + i - frames_first_) * static_cast<size_t>(Dim());
}

void MfccExtractor::PopFrames(int64_t n) {
  if (n < 0 || n > num_rows()) fail("MfccExtractor::PopFrames", "cannot drop " + std::to_string(n) + " of " + std::to_string(num_rows()) + " available frames");
  frames_first_ += n;
  popped_rows_ += n;
  if (popped_rows_ >= kPopBatchRows && popped_rows_ >= num_rows()) {  // amortised: each row moves at most once
    frames_.erase(frames_.begin(), frames_.begin() + static_cast<std::ptrdiff_t>(popped_rows_ * Dim()));
    popped_rows_ = 0;
  }
}

void MfccExtractor::compute_ready_frames() {
  const int64_t half = config_.n_fft / 2;
  const int64_t last_centre = total_ + 2 * half - config_.n_fft;  // frames exist up to here
  for (;;) {
    const int64_t c = config_.FrameCentre(next_frame_);
    if (total_ == 0 || c > last_centre) break;
    // Largest index read without knowing the end: the window's last sample, or the
    // reflection of its first one.
    const int64_t need = std::max(c - half + config_.n_fft - 1, half - c);
    if (!finished_ && need >= total_) break;
    compute_frame(c);
    ++next_frame_;
  }
  compact();
}

void MfccExtractor::compute_frame(int64_t c) {
  Core& k = core(config_);
  const int64_t start = c - config_.n_fft / 2;
  if (start >= 0 && start + config_.n_fft <= total_) {
    const float* src = buf_.data() + (start - buf_start_);
    for (int i = 0; i < config_.n_fft; ++i) k.frame[i] = src[i];
  } else {
    for (int i = 0; i < config_.n_fft; ++i) k.frame[i] = buf_[static_cast<size_t>(reflect(start + i, total_) - buf_start_)];
  }
  k.log_mel();
  const size_t row = frames_.size();
  frames_.resize(row + static_cast<size_t>(Dim()));  // amortised growth of the frame store only
  float* out = frames_.data() + row;
  if (output_ == Output::kLogMel) {
    for (int m = 0; m < k.n_mels; ++m) out[m] = static_cast<float>(k.mel_db[m]);
    return;
  }
  if (config_.causal_floor) {
    for (int m = 0; m < k.n_mels; ++m) running_max_db_ = std::max(running_max_db_, k.mel_db[m]);
    const double floor_db = running_max_db_ - config_.top_db;
    for (int m = 0; m < k.n_mels; ++m) k.mel_db[m] = std::max(k.mel_db[m], floor_db);
  }
  apply_dct(k.dct, k.n_mfcc, k.n_mels, k.mel_db.data(), out);
}

// Drops samples no future frame can read (one extra kept for the end reflection).
void MfccExtractor::compact() {
  const int64_t keep_from = std::max<int64_t>(0, config_.FrameCentre(next_frame_) - config_.n_fft / 2 - 1);
  const int64_t drop = std::min<int64_t>(keep_from, total_) - buf_start_;
  if (drop > 0 && (drop >= 16384 || finished_)) {
    buf_.erase(buf_.begin(), buf_.begin() + static_cast<std::ptrdiff_t>(drop));
    buf_start_ += drop;
  }
}

// ------------------------------------------------------------------------ offline

namespace {
std::vector<float> run_to_end(const Audio& audio, const MfccConfig& config, MfccExtractor::Output output) {
  if (audio.sample_rate < 1) fail("compute_mfcc", "audio has no valid sample rate");
  MfccExtractor ex(config, output);
  ex.AcceptWaveform(audio.sample_rate, audio.samples.data(), audio.samples.size());
  ex.InputFinished();
  std::vector<float> out;
  out.reserve(static_cast<size_t>(ex.NumFramesReady() * ex.Dim()));
  for (int64_t i = 0; i < ex.NumFramesReady(); ++i) out.insert(out.end(), ex.Frame(i), ex.Frame(i) + ex.Dim());
  return out;
}
}  // namespace

std::vector<float> compute_log_mel(const Audio& audio, const MfccConfig& config) {
  return run_to_end(audio, config, MfccExtractor::Output::kLogMel);
}

std::vector<float> mfcc_from_log_mel(const std::vector<float>& log_mel, const MfccConfig& config, double floor_db) {
  config.Validate();
  const size_t nm = static_cast<size_t>(config.n_mels);
  if (log_mel.size() % nm != 0) fail("mfcc_from_log_mel", "input size is not a multiple of n_mels");
  const std::vector<double> dct = dct_matrix(config.n_mfcc, config.n_mels);
  const size_t rows = log_mel.size() / nm;
  std::vector<float> out(rows * static_cast<size_t>(config.n_mfcc));
  std::vector<double> row(nm);
  for (size_t r = 0; r < rows; ++r) {
    for (size_t m = 0; m < nm; ++m) row[m] = std::max(static_cast<double>(log_mel[r * nm + m]), floor_db);
    apply_dct(dct, config.n_mfcc, config.n_mels, row.data(), out.data() + r * static_cast<size_t>(config.n_mfcc));
  }
  return out;
}

std::vector<float> compute_mfcc(const Audio& audio, const MfccConfig& config) {
  if (config.causal_floor) return run_to_end(audio, config, MfccExtractor::Output::kMfcc);
  const std::vector<float> mel = compute_log_mel(audio, config);
  const float max_db = mel.empty() ? 0.0f : *std::max_element(mel.begin(), mel.end());
  return mfcc_from_log_mel(mel, config, static_cast<double>(max_db) - config.top_db);
}

}  // namespace transgesture
