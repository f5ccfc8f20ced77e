// `transgesture features speech IN --out OUT.npy`: per-frame speech activity (30 fps) of an
// audio file (voice-activity detector) or a GENEA word-timing tsv, as float32 [frames] 0/1.
#include <cstdio>
#include <string>

#include "audio/vad.hpp"
#include "audio/words.hpp"
#include "registry.hpp"
#include "transgesture/audio.hpp"
#include "util/npy.hpp"

namespace {
struct Options {
  std::string in, out;
  double seconds = 0;  // tsv: length of the take (0 = until the last word)
};

transgesture::cli::Register reg([](CLI::App& app) {
  auto* g = transgesture::cli::group(app, "features", "Extract features");
  auto* c = g->add_subcommand("speech", "Audio (VAD) or GENEA tsv (word timings) -> speech activity [frames] .npy at 30 fps");
  auto opt = std::make_shared<Options>();
  c->add_option("IN", opt->in, "Audio file, or a .tsv of word timings")->required();
  c->add_option("--out,-o", opt->out, "Output .npy file (float32 [frames], 1 = speech)")->required();
  c->add_option("--seconds", opt->seconds, "For a tsv: length of the take in seconds (default: to the last word)")
      ->check(CLI::Range(0.0, 1e6));
  c->callback([opt] {
    using namespace transgesture;
    const MfccConfig mfcc;
    std::vector<uint8_t> s;
    if (std::filesystem::path(opt->in).extension() == ".tsv") {
      const std::vector<WordTiming> words = read_word_tsv(opt->in);
      double end = opt->seconds;
      for (const WordTiming& w : words) end = opt->seconds > 0 ? end : std::max(end, w.end);
      s = speech_from_words(words, static_cast<int64_t>(end * mfcc.fps) + 1, mfcc.fps);
    } else {
      s = detect_speech(read_audio(opt->in), mfcc);
    }
    const std::vector<float> v(s.begin(), s.end());
    write_npy(opt->out, v.data(), v.size(), 0);
    std::printf("%s: %zu frames, %.1f %% speech -> %s\n", opt->in.c_str(), s.size(), 100 * speech_fraction(s, 0, s.size()),
                opt->out.c_str());
  });
});
}  // namespace
