// TTS voices: the voice table, the sentence text, and the engine-independent checks.
#include <algorithm>
#include <cstdint>
#include <cstdlib>
#include <mutex>

#include "data/synth_tts.hpp"
#include "transgesture/error.hpp"

namespace transgesture {

// Engine entry points (synth_tts_flite.cpp, synth_tts_espeak.cpp).
TtsSpoken flite_speak(const TtsVoice& voice, const std::string& text, const std::vector<TtsWordSpec>& words,
                      const TtsProsody& prosody);
TtsSpoken espeak_speak(const TtsVoice& voice, const std::string& text, const std::vector<TtsWordSpec>& words,
                       const TtsProsody& prosody);

bool tts_available(TtsEngine engine) {
#ifdef TG_HAVE_FLITE
  if (engine == TtsEngine::flite) return true;
#endif
#ifdef TG_HAVE_ESPEAK
  if (engine == TtsEngine::espeak) return true;
#endif
  (void)engine;
  return false;
}

std::vector<TtsVoice> tts_voices(const std::vector<std::string>& engines) {
  // flite's three clustergen US English voices; espeak-ng's English with voice variants.
  const std::vector<TtsVoice> flite = {{TtsEngine::flite, "rms", false, 105},
                                       {TtsEngine::flite, "slt", true, 175},
                                       {TtsEngine::flite, "awb", false, 125}};
  const std::vector<TtsVoice> espeak = {{TtsEngine::espeak, "en-us+m3", false, 115},
                                        {TtsEngine::espeak, "en-us+f2", true, 190},
                                        {TtsEngine::espeak, "en+m1", false, 110},
                                        {TtsEngine::espeak, "en+f4", true, 200}};
  std::vector<std::vector<TtsVoice>> lists;
  for (const std::string& e : engines) {
    const TtsEngine engine = e == "flite" ? TtsEngine::flite : TtsEngine::espeak;
    if (e != "flite" && e != "espeak") fail("voices", "unknown TTS engine '" + e + "' (flite, espeak)");
    if (!tts_available(engine)) fail("voices", "this build has no " + e + " (install its -dev package and re-configure)");
    lists.push_back(engine == TtsEngine::flite ? flite : espeak);
  }
  if (lists.empty()) fail("voices", "no TTS engine named");
  std::vector<TtsVoice> out;
  for (size_t k = 0;; ++k) {  // interleave: consecutive speakers alternate engines
    bool any = false;
    for (const auto& l : lists)
      if (k < l.size()) {
        out.push_back(l[k]);
        any = true;
      }
    if (!any) break;
  }
  return out;
}

void TtsPhraseSplitter::Add(double start, double end, bool pause) {
  if (!pause) {
    if (start_ < 0) start_ = start;
    last_end_ = end;
  } else if (start_ >= 0 && end - start > kTtsPhrasePause) {
    phrases_.emplace_back(start_, last_end_);
    start_ = -1;
  }
}

void TtsPhraseSplitter::Finish() {
  if (start_ >= 0) phrases_.emplace_back(start_, last_end_);
  start_ = -1;
}

std::string tts_text(const std::vector<TtsWordSpec>& words, bool question) {
  std::string text;
  for (size_t i = 0; i < words.size(); ++i) {
    text += words[i].text;
    if (words[i].comma_after && i + 1 < words.size()) text += ',';
    text += i + 1 < words.size() ? " " : (question ? "?" : ".");
  }
  return text;
}

TtsSpoken tts_speak(const TtsVoice& voice, const std::vector<TtsWordSpec>& words, const TtsProsody& prosody,
                    bool question) {
  if (words.empty()) fail("tts_speak", "no words");
  if (!(prosody.rate >= 0.6 && prosody.rate <= 1.6 && prosody.pitch >= 0.8 && prosody.pitch <= 1.25 &&
        prosody.range >= 0.3 && prosody.range <= 1.6))
    fail("tts_speak", "prosody out of range");
  if (!tts_available(voice.engine)) fail("tts_speak", "voice " + voice.name + ": engine not in this build");
  const std::string text = tts_text(words, question);
  // Both engines draw their excitation noise from the C library's rand(): one lock over both
  // and a seed from the request make every sentence the same bytes in any thread.
  static std::mutex tts_mutex;
  std::lock_guard<std::mutex> lock(tts_mutex);
  uint32_t h = 2166136261u;  // FNV-1a of voice and text
  for (char c : voice.name + "|" + text) h = (h ^ static_cast<unsigned char>(c)) * 16777619u;
  std::srand(h);
  TtsSpoken s = voice.engine == TtsEngine::flite ? flite_speak(voice, text, words, prosody)
                                                 : espeak_speak(voice, text, words, prosody);
  if (s.words.empty() || s.syllables.empty() || s.samples.empty())
    fail("tts_speak", voice.name + ": the engine reported no words for \"" + text + "\"");
  return s;
}

}  // namespace transgesture
