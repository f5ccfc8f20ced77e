// `transgesture stream --model M [--rate 16000] [--format jsonl|bvh-frames] [--lookahead K] [--threads 1|2]`:
// raw s16le mono PCM on stdin -> one line per frame on stdout, written and flushed as soon as it
// is ready; the tail is flushed at end of input and a latency summary goes to stderr.
// `--vmc HOST[:PORT]` also sends each frame as VMC protocol (OSC) to an avatar application,
// paced to the frame rate.
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "registry.hpp"
#include "retarget/vmc.hpp"
#include "server/frame_format.hpp"
#include "transgesture/error.hpp"
#include "transgesture/transgesture.hpp"

namespace {
using namespace transgesture;
using Clock = std::chrono::steady_clock;

struct Options {
  std::string model, format = "jsonl", precision = "fp32", vmc, vmc_map;
  int rate = 16000, window = 13, order = 3, lookahead = -1, threads = 1;
  bool no_smoothing = false;
};

// One output line for frame k (values: the full BVH frame); jsonl is the server's json frame.
void print_frame(const Generator& gen, const server::FrameFormatter& fmt, const std::string& format, int64_t k,
                 const double* v, std::string& line) {
  char num[64];
  line.clear();
  if (format == "bvh-frames") {
    for (int c = 0; c < gen.NumChannels(); ++c) {
      std::snprintf(num, sizeof num, c ? " %.6f" : "%.6f", v[c]);
      line += num;
    }
  } else {
    fmt.Json(k, v, line);
  }
  line += '\n';
  std::fwrite(line.data(), 1, line.size(), stdout);
}

// --vmc: frame k goes out no earlier than k frame times after frame 0, so a file (or any
// input faster than real time) plays at the frame rate; live audio is already that slow.
class VmcOut {
 public:
  VmcOut(const Options& o, const Generator& gen) : fps_(gen.FrameRate()) {
    if (o.vmc.empty()) return;
    const Skeleton& sk = gen.GetSkeleton();
    HumanoidMap map = humanoid_map(sk, o.vmc_map, "--vmc-map");
    sender_ = std::make_unique<VmcSender>(parse_vmc_endpoint(o.vmc), sk, nullptr, std::move(map));
  }
  void Send(int64_t k, const double* frame) {
    if (!sender_) return;
    if (k == 0) start_ = Clock::now();
    const std::chrono::duration<double> due(k / fps_);
    std::this_thread::sleep_until(start_ + std::chrono::duration_cast<Clock::duration>(due));
    sender_->Send(frame, k / fps_);
  }

 private:
  double fps_;
  std::unique_ptr<VmcSender> sender_;
  Clock::time_point start_;
};

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, size_t(p * double(v.size())))];
}

void run(const Options& o) {
  if (o.format != "jsonl" && o.format != "bvh-frames") fail("--format", "'" + o.format + "' is not jsonl or bvh-frames");
  GeneratorOptions go;
  go.precision = parse_precision(o.precision);
  go.smoothing = !o.no_smoothing;
  go.smoothing_window = o.window;
  go.smoothing_order = o.order;
  const Generator gen = Generator::Load(o.model, go);
  VmcOut vmc(o, gen);
  Stream s = gen.CreateStream(StreamOptions{o.lookahead, o.threads});
  const server::FrameFormatter fmt(gen);
  std::vector<unsigned char> bytes(4096 + 1);
  std::vector<float> samples(bytes.size() / 2);
  std::vector<double> frame(gen.NumChannels());
  std::vector<double> step_us, delay_ms;  // per Decode call with output; read -> written
  std::string line;
  size_t carry = 0;
  int64_t total_samples = 0;
  auto emit = [&](Clock::time_point read_at) {
    bool any = false;
    while (s.GetFrames(1, frame.data())) {
      print_frame(gen, fmt, o.format, s.NextFrame() - 1, frame.data(), line);
      vmc.Send(s.NextFrame() - 1, frame.data());
      any = true;
    }
    if (any) {
      std::fflush(stdout);
      delay_ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - read_at).count());
    }
  };
  for (;;) {
    const ssize_t r = ::read(0, bytes.data() + carry, bytes.size() - 1 - carry);
    if (r < 0 && errno == EINTR) continue;
    if (r < 0) fail("stdin", std::strerror(errno));
    if (r == 0) break;
    const auto t0 = Clock::now();
    const size_t have = carry + size_t(r), n = have / 2;
    for (size_t i = 0; i < n; ++i) {
      int16_t v;
      std::memcpy(&v, bytes.data() + 2 * i, 2);
      samples[i] = float(v) / 32768.f;
    }
    carry = have % 2;
    if (carry) bytes[0] = bytes[have - 1];
    s.AcceptWaveform(o.rate, samples.data(), n);
    total_samples += int64_t(n);
    const int64_t before = s.NumFramesReady();
    const auto c0 = Clock::now();
    s.Decode();
    const int64_t made = s.NumFramesReady() - before;
    if (made > 0) step_us.push_back(std::chrono::duration<double, std::micro>(Clock::now() - c0).count() / double(made));
    emit(t0);
  }
  const auto t0 = Clock::now();
  s.InputFinished();
  s.Decode();
  emit(t0);
  std::fprintf(stderr,
               "stream: %lld frames from %.2f s of audio at %d Hz; algorithmic latency %.1f ms (MFCC half window "
               "%.1f ms + smoothing look-ahead %.1f ms%s); compute per frame median %.1f us; read-to-write delay "
               "median %.2f ms, p99 %.2f ms\n",
               (long long)s.NextFrame(), double(total_samples) / o.rate, o.rate, 1e3 * s.LookaheadSeconds(),
               1e3 * gen.FeatureLookahead() / gen.SampleRate(), 1e3 * s.Lookahead() / gen.FrameRate(),
               o.rate == gen.SampleRate() ? "" : ", plus the resampler's delay", percentile(step_us, 0.5), percentile(delay_ms, 0.5),
               percentile(delay_ms, 0.99));
}

transgesture::cli::Register reg([](CLI::App& app) {
  auto* c = app.add_subcommand("stream", "Live: raw s16le mono PCM on stdin -> one pose line per frame on stdout");
  auto opt = std::make_shared<Options>();
  c->add_option("--model,-m", opt->model, "Model file (.safetensors)")->required();
  c->add_option("--rate,-r", opt->rate, "Sample rate of the PCM input")->check(CLI::Range(1000, 384000));
  c->add_option("--format,-f", opt->format,
                "jsonl: {\"frame\", \"time\", \"rotations\": {joint: [deg in channel order]}}; bvh-frames: BVH "
                "MOTION lines for the model's skeleton");
  c->add_option("--smoothing-window", opt->window, "Savitzky-Golay window (odd)");
  c->add_option("--smoothing-order", opt->order, "Savitzky-Golay polynomial order");
  c->add_flag("--no-smoothing", opt->no_smoothing, "No smoothing (latency 12.5 ms instead of 212.5 ms)");
  c->add_option("--lookahead", opt->lookahead,
                "Smoothing look-ahead in frames, 0 (causal) to (window-1)/2 (the default, centred)")
      ->check(CLI::Range(0, 50000));
  c->add_option("--precision", opt->precision, "Weight storage: fp32 | fp16 | int16 | int8");
  c->add_option("--threads", opt->threads,
                "1, or 2: the audio encoder on a second core, the prediction network on this one (same frames, "
                "less compute per frame, one more busy core)")
      ->check(CLI::Range(1, 2));
  c->add_option("--vmc", opt->vmc,
                "Also send each frame to HOST[:PORT] (default port 39539) as VMC protocol (humanoid bones, Unity "
                "frame), paced to the frame rate: VSeeFace, Warudo, EVMC4U, VMC4UE (docs/retarget.md)")
      ->check([](const std::string& s) {
        try {
          parse_vmc_endpoint(s);
          return std::string();
        } catch (const Error& e) {
          return std::string(e.what());
        }
      });
  c->add_option("--vmc-map", opt->vmc_map, "Humanoid map of the model's skeleton (JSON; default: built in)")
      ->needs("--vmc");
  c->callback([opt] { run(*opt); });
});
}  // namespace
