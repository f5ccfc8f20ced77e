// `transgesture features audio IN --out OUT.npy [--hop-samples N] [--global-floor]`:
// audio file -> float32 [frames, 13] MFCC in .npy (30 fps exact framing by default).
#include <cstdio>
#include <string>

#include "registry.hpp"
#include "transgesture/audio.hpp"
#include "transgesture/mfcc.hpp"
#include "util/npy.hpp"

namespace {
struct Options {
  std::string in, out;
  int hop_samples = 0;
  bool global_floor = false;
};

transgesture::cli::Register reg([](CLI::App& app) {
  auto* g = transgesture::cli::group(app, "features", "Extract features");
  auto* c = g->add_subcommand("audio", "Audio file (WAV/FLAC/OGG, any rate) -> MFCC [frames, 13] .npy at 30 fps");
  auto opt = std::make_shared<Options>();
  c->add_option("IN", opt->in, "Input audio file")->required();
  c->add_option("--out,-o", opt->out, "Output .npy file (float32 [frames, n_mfcc])")->required();
  c->add_option("--hop-samples", opt->hop_samples,
                "Fixed hop in samples at 16 kHz (torchaudio parity, e.g. 533); default 0 = exact 30 fps framing")
      ->check(CLI::Range(0, 160000));
  c->add_flag("--global-floor", opt->global_floor,
              "Use torchaudio's whole-clip 80 dB floor instead of the causal (running max) floor");
  c->callback([opt] {
    using namespace transgesture;
    const Audio audio = read_audio(opt->in);
    MfccConfig cfg;
    cfg.hop_samples = opt->hop_samples;
    cfg.causal_floor = !opt->global_floor;
    const std::vector<float> mfcc = compute_mfcc(audio, cfg);
    const size_t frames = mfcc.size() / static_cast<size_t>(cfg.n_mfcc);
    write_npy(opt->out, mfcc.data(), frames, static_cast<size_t>(cfg.n_mfcc));
    std::printf("%s: %zu frames x %d MFCC, duration %.3f s (%d Hz, %zu samples) -> %s\n", opt->in.c_str(), frames,
                cfg.n_mfcc, audio.Duration(), audio.sample_rate, audio.samples.size(), opt->out.c_str());
  });
});
}  // namespace
