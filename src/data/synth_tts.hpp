// Text-to-speech voices for the synthetic corpus (flite's clustergen voices, espeak-ng) and
// the timed linguistic structure each engine reports for a sentence: words, syllables with
// their vowel onsets, lexical stress and pitch accents, and the pauses between phrases.
// Both engines are optional at build time (TG_HAVE_FLITE, TG_HAVE_ESPEAK). espeak-ng keeps
// global state (one more mutex guards it), flite voices are registered once and each
// sentence carries its own prosody features; both draw noise from the C library's rand(), so
// tts_speak holds one lock over both engines and seeds rand() from the request (voice, text):
// the same sentence gives the same samples in any thread (nothing else here calls rand()).
// Model: docs/synth.md.
#pragma once
#include <string>
#include <vector>

namespace transgesture {

class SynthRng;

enum class TtsEngine { flite, espeak };

struct TtsVoice {
  TtsEngine engine = TtsEngine::flite;
  std::string name;     // flite: slt | rms | awb; espeak-ng: a voice name such as en-us+m3
  bool female = false;
  double f0_hz = 120;   // nominal median pitch (metadata only)
};

// Per-sentence prosody, relative to the voice's defaults.
struct TtsProsody {
  double rate = 1.0;    // speaking rate factor (> 1 faster), 0.6..1.6
  double pitch = 1.0;   // f0 factor, 0.8..1.25
  double range = 1.0;   // pitch range factor (espeak-ng only), 0.3..1.6
};

// One word of a sentence to speak, with the lexicon's stress (espeak-ng reports no stress).
struct TtsWordSpec {
  std::string text;     // lower-case letters (and an apostrophe) only
  int syllables = 1;
  int stress = 0;       // index of the stressed syllable, -1: an unstressed function word
  bool comma_after = false;
};
// The sentence's text: words separated by spaces, commas, a full stop or a question mark.
std::string tts_text(const std::vector<TtsWordSpec>& words, bool question);

struct TtsSyllable {
  double start = 0, vowel_start = 0, end = 0;  // s from the sentence's first sample
  bool stressed = false, accented = false;
};
struct TtsWord {
  double start = 0, end = 0;
  std::string text;
};
struct TtsSpoken {
  int sample_rate = 16000;
  std::vector<float> samples;               // mono, [-1, 1]
  std::vector<TtsWord> words;               // in time order
  std::vector<TtsSyllable> syllables;       // in time order
  std::vector<std::pair<double, double>> phrases;  // spoken stretches [start, end) between pauses
};

bool tts_available(TtsEngine engine);
// The voices of the named engines ("flite", "espeak"), interleaved so that consecutive
// speakers alternate engines; Error naming an unknown or unavailable engine.
std::vector<TtsVoice> tts_voices(const std::vector<std::string>& engines);
// Speaks one sentence; Error when the engine fails or reports no words. Deterministic.
TtsSpoken tts_speak(const TtsVoice& voice, const std::vector<TtsWordSpec>& words, const TtsProsody& prosody,
                    bool question = false);

// A conversational sentence from the lexicon and templates of synth_sentences.cpp (4-16
// words); `question` tells whether it ends with a question mark.
std::vector<TtsWordSpec> make_sentence(SynthRng& rng, bool& question);

// Pauses longer than this inside a sentence end a phrase (s).
constexpr double kTtsPhrasePause = 0.12;

// Phrases from an engine's segments in time order: the sounding stretches between pauses
// longer than kTtsPhrasePause, appended to `phrases` (both engines report segments so).
class TtsPhraseSplitter {
 public:
  explicit TtsPhraseSplitter(std::vector<std::pair<double, double>>& phrases) : phrases_(phrases) {}
  void Add(double start, double end, bool pause);
  void Finish();

 private:
  std::vector<std::pair<double, double>>& phrases_;
  double start_ = -1, last_end_ = 0;
};

}  // namespace transgesture
