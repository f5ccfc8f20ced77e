// Audio I/O through libsndfile's virtual I/O (files are decoded from memory, and WAVs are
// encoded to memory so that write_file_atomic can put them in place), resampling via libsoxr.
#include "transgesture/audio.hpp"

#include <sndfile.h>
#include <soxr.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>

#include "transgesture/error.hpp"
#include "util/fileio.hpp"

namespace transgesture {
namespace {

// A growable in-memory file for libsndfile's virtual I/O.
struct MemFile {
  std::string data;
  sf_count_t pos = 0;
  bool writable = false;
};

sf_count_t vio_len(void* u) { return static_cast<sf_count_t>(static_cast<MemFile*>(u)->data.size()); }
sf_count_t vio_seek(sf_count_t off, int whence, void* u) {
  auto* f = static_cast<MemFile*>(u);
  sf_count_t base = whence == SEEK_SET ? 0 : whence == SEEK_CUR ? f->pos : static_cast<sf_count_t>(f->data.size());
  sf_count_t p = base + off;
  if (p < 0) return -1;
  f->pos = p;
  return p;
}
sf_count_t vio_read(void* dst, sf_count_t n, void* u) {
  auto* f = static_cast<MemFile*>(u);
  const sf_count_t size = static_cast<sf_count_t>(f->data.size());
  if (n <= 0 || f->pos >= size) return 0;
  const sf_count_t k = std::min(n, size - f->pos);
  std::memcpy(dst, f->data.data() + f->pos, static_cast<size_t>(k));
  f->pos += k;
  return k;
}
sf_count_t vio_write(const void* src, sf_count_t n, void* u) {
  auto* f = static_cast<MemFile*>(u);
  if (!f->writable || n < 0) return 0;
  const size_t end = static_cast<size_t>(f->pos + n);
  if (end > f->data.size()) f->data.resize(end);
  std::memcpy(f->data.data() + f->pos, src, static_cast<size_t>(n));
  f->pos += n;
  return n;
}
sf_count_t vio_tell(void* u) { return static_cast<MemFile*>(u)->pos; }

SF_VIRTUAL_IO vio_table() { return SF_VIRTUAL_IO{vio_len, vio_seek, vio_read, vio_write, vio_tell}; }

struct SndCloser {
  void operator()(SNDFILE* s) const { sf_close(s); }
};
using SndPtr = std::unique_ptr<SNDFILE, SndCloser>;

// Reads all frames in chunks (never trusting the header's frame count for the allocation)
// and averages the channels.
std::vector<float> read_mono(SNDFILE* snd, int channels, const std::string& name) {
  constexpr sf_count_t kChunk = 4096;
  std::vector<float> buf(static_cast<size_t>(kChunk * channels));
  std::vector<float> mono;
  for (;;) {
    const sf_count_t got = sf_readf_float(snd, buf.data(), kChunk);
    if (got < 0) fail(name, "read error");
    for (sf_count_t i = 0; i < got; ++i) {
      double sum = 0.0;
      for (int c = 0; c < channels; ++c) sum += buf[static_cast<size_t>(i * channels + c)];
      mono.push_back(static_cast<float>(sum / channels));
    }
    if (got < kChunk) break;
  }
  if (sf_error(snd) != SF_ERR_NO_ERROR) fail(name, std::string("decode error: ") + sf_strerror(snd));
  return mono;
}

// libsndfile quietly shortens a WAV/AIFF whose data chunk runs past the end of the file and
// only notes "data : <declared> (should be <actual>)" in its log. Placeholder sizes of
// streamed files (0, or >= 2^31 - 64 KiB) are not truncation.
void check_truncation(SNDFILE* snd, const std::string& name) {
  char log[8192] = {0};
  sf_command(snd, SFC_GET_LOG_INFO, log, sizeof log);
  const std::string text(log);
  for (size_t pos = text.find("data : "); pos != std::string::npos; pos = text.find("data : ", pos + 1)) {
    if (pos != 0 && text[pos - 1] != '\n') continue;
    const std::string line = text.substr(pos, text.find('\n', pos) - pos);
    long long declared = 0, actual = 0;
    if (std::sscanf(line.c_str(), "data : %lld (should be %lld)", &declared, &actual) != 2) continue;
    if (declared > actual && declared > 0 && declared < 0x7FFF0000LL)
      fail(name, "truncated: the data chunk declares " + std::to_string(declared) + " bytes but the file holds " +
                     std::to_string(actual));
  }
}

}  // namespace

Audio decode_audio(const std::string& bytes, const std::string& name) {
  if (bytes.empty()) fail(name, "empty file (0 bytes), expected audio");
  MemFile file{bytes, 0, false};
  SF_VIRTUAL_IO vio = vio_table();
  SF_INFO info{};
  SndPtr snd(sf_open_virtual(&vio, SFM_READ, &info, &file));
  if (!snd) fail(name, std::string("not a readable audio file (corrupt, truncated header or not audio): ") + sf_strerror(nullptr));
  if (info.channels < 1) fail(name, "audio header has no channels");
  if (info.samplerate < 1) fail(name, "audio header has an invalid sample rate " + std::to_string(info.samplerate));
  check_truncation(snd.get(), name);
  Audio audio;
  audio.sample_rate = info.samplerate;
  audio.samples = read_mono(snd.get(), info.channels, name);
  if (audio.samples.empty()) fail(name, "audio has zero samples");
  if (info.frames > 0 && static_cast<sf_count_t>(audio.samples.size()) < info.frames)
    fail(name, "truncated: header promises " + std::to_string(info.frames) + " frames, only " +
                   std::to_string(audio.samples.size()) + " could be read");
  for (size_t i = 0; i < audio.samples.size(); ++i)
    if (!std::isfinite(audio.samples[i]))
      fail(name, "sample " + std::to_string(i) + " is NaN or infinite");
  return audio;
}

Audio read_audio(const std::filesystem::path& path) { return decode_audio(read_file(path), path.string()); }

std::string encode_wav(const Audio& audio) {
  const std::string name = "WAV encoder";
  if (audio.sample_rate < 1) fail(name, "sample_rate must be positive, got " + std::to_string(audio.sample_rate));
  MemFile file;
  file.writable = true;
  SF_VIRTUAL_IO vio = vio_table();
  SF_INFO info{};
  info.samplerate = audio.sample_rate;
  info.channels = 1;
  info.format = SF_FORMAT_WAV | SF_FORMAT_PCM_16;
  SndPtr snd(sf_open_virtual(&vio, SFM_WRITE, &info, &file));
  if (!snd) fail(name, std::string("cannot create WAV: ") + sf_strerror(nullptr));
  std::vector<short> pcm(audio.samples.size());
  for (size_t i = 0; i < pcm.size(); ++i) {
    const float x = audio.samples[i];
    const double v = std::isfinite(x) ? std::nearbyint(static_cast<double>(x) * 32768.0) : 0.0;
    pcm[i] = static_cast<short>(std::clamp(v, -32768.0, 32767.0));
  }
  if (sf_writef_short(snd.get(), pcm.data(), static_cast<sf_count_t>(pcm.size())) != static_cast<sf_count_t>(pcm.size()))
    fail(name, std::string("write failed: ") + sf_strerror(snd.get()));
  snd.reset();  // closing finalises the header
  return file.data;
}

void write_wav(const std::filesystem::path& path, const Audio& audio) {
  std::string bytes;
  try {
    bytes = encode_wav(audio);
  } catch (const Error& e) {
    fail(path.string(), e.what());
  }
  write_file_atomic(path, bytes);
}

// ---------------------------------------------------------------- resampling

struct Resampler::Impl {
  soxr_t soxr = nullptr;
  std::vector<float> scratch;
  ~Impl() {
    if (soxr) soxr_delete(soxr);
  }
};

namespace {
void check_rate(int rate, const char* which) {
  if (rate < 1 || rate > 1000000) fail("Resampler", std::string(which) + " rate must be in [1, 1000000] Hz, got " + std::to_string(rate));
}
}  // namespace

Resampler::Resampler(int from_rate, int to_rate) : from_(from_rate), to_(to_rate), impl_(std::make_unique<Impl>()) {
  check_rate(from_rate, "input");
  check_rate(to_rate, "output");
  Reset();
}

Resampler::~Resampler() = default;

void Resampler::Reset() {
  if (impl_->soxr) soxr_delete(impl_->soxr);
  impl_->soxr = nullptr;
  if (from_ == to_) return;
  soxr_error_t err = nullptr;
  const soxr_io_spec_t io = soxr_io_spec(SOXR_FLOAT32_I, SOXR_FLOAT32_I);
  const soxr_quality_spec_t q = soxr_quality_spec(SOXR_HQ, 0);
  const soxr_runtime_spec_t rt = soxr_runtime_spec(1);  // one thread: deterministic and one core
  impl_->soxr = soxr_create(from_, to_, 1, &err, &io, &q, &rt);
  if (err || !impl_->soxr) fail("Resampler", std::string("libsoxr: ") + (err ? err : "create failed"));
}

void Resampler::Process(const float* in, size_t n, std::vector<float>& out) {
  if (from_ == to_) {
    out.insert(out.end(), in, in + n);
    return;
  }
  if (!impl_->soxr) fail("Resampler", "process() after finish(); call reset() first");
  if (n == 0) return;  // soxr reads a null/empty input as end-of-stream
  auto& buf = impl_->scratch;
  if (buf.size() < 4096) buf.resize(4096);
  size_t consumed = 0;
  // Loop until all input is taken and soxr has nothing more to give for it.
  for (;;) {
    size_t idone = 0, odone = 0;
    soxr_error_t err = soxr_process(impl_->soxr, in + consumed, n - consumed, &idone, buf.data(), buf.size(), &odone);
    if (err) fail("Resampler", std::string("libsoxr: ") + err);
    consumed += idone;
    out.insert(out.end(), buf.data(), buf.data() + odone);
    if (consumed >= n && odone < buf.size()) break;
  }
}

void Resampler::Finish(std::vector<float>& out) {
  if (from_ == to_) return;
  if (!impl_->soxr) fail("Resampler", "finish() called twice; call reset() first");
  auto& buf = impl_->scratch;
  if (buf.size() < 4096) buf.resize(4096);
  for (;;) {
    size_t odone = 0;
    soxr_error_t err = soxr_process(impl_->soxr, nullptr, 0, nullptr, buf.data(), buf.size(), &odone);
    if (err) fail("Resampler", std::string("libsoxr: ") + err);
    out.insert(out.end(), buf.data(), buf.data() + odone);
    if (odone == 0) break;
  }
  soxr_delete(impl_->soxr);
  impl_->soxr = nullptr;
}

std::vector<float> resample(const std::vector<float>& samples, int from_rate, int to_rate) {
  if (from_rate == to_rate) return samples;
  Resampler r(from_rate, to_rate);
  std::vector<float> out;
  out.reserve(static_cast<size_t>(static_cast<double>(samples.size()) * to_rate / from_rate) + 16);
  r.Process(samples.data(), samples.size(), out);
  r.Finish(out);
  return out;
}

}  // namespace transgesture
