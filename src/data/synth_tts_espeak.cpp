// espeak-ng: word and phoneme events of the synchronous API give the timings; lexical stress
// comes from the script's lexicon (the events carry none), pitch accents from a rule (the
// first and the last content word of each phrase, as in English prenuclear/nuclear accents).
#include <algorithm>
#include <cstring>
#include <mutex>

#include "data/synth_tts.hpp"
#include "transgesture/error.hpp"

#ifdef TG_HAVE_ESPEAK
#include <espeak-ng/speak_lib.h>
#endif

namespace transgesture {

#ifdef TG_HAVE_ESPEAK
namespace {

struct Phoneme {
  double start = 0;  // s
  std::string name;
};
struct Collected {
  std::vector<short> pcm;
  std::vector<std::pair<double, int>> words;  // start s, text position (1-based) and length below
  std::vector<int> word_lengths;
  std::vector<Phoneme> phonemes;
};

std::mutex espeak_mutex;        // espeak-ng is one global synthesiser
Collected* collecting = nullptr;  // guarded by espeak_mutex
int espeak_rate = 0;

int on_synth(short* wav, int n, espeak_EVENT* ev) {
  if (!collecting) return 1;
  if (wav && n > 0) collecting->pcm.insert(collecting->pcm.end(), wav, wav + n);
  for (; ev && ev->type != espeakEVENT_LIST_TERMINATED; ++ev) {
    const double t = ev->audio_position / 1000.0;
    if (ev->type == espeakEVENT_WORD) {
      collecting->words.emplace_back(t, ev->text_position);
      collecting->word_lengths.push_back(ev->length);
    } else if (ev->type == espeakEVENT_PHONEME) {
      char name[9] = {0};
      std::memcpy(name, ev->id.string, 8);
      collecting->phonemes.push_back({t, name});
    }
  }
  return 0;
}

void init_locked() {
  if (espeak_rate > 0) return;
  espeak_rate = espeak_Initialize(AUDIO_OUTPUT_SYNCHRONOUS, 0, nullptr,
                                  espeakINITIALIZE_PHONEME_EVENTS | espeakINITIALIZE_DONT_EXIT);
  if (espeak_rate <= 0) fail("espeak-ng", "initialisation failed (is espeak-ng-data installed?)");
  espeak_SetSynthCallback(on_synth);
}

bool is_pause(const std::string& p) { return !p.empty() && p[0] == '_'; }
bool is_vowel(const std::string& p) { return !p.empty() && std::strchr("aeiouAEIOUV@03", p[0]) != nullptr; }

Collected run_locked(const TtsVoice& voice, const std::string& text, const TtsProsody& pr) {
  init_locked();
  if (espeak_SetVoiceByName(voice.name.c_str()) != EE_OK) fail("espeak-ng", "unknown voice '" + voice.name + "'");
  espeak_SetParameter(espeakRATE, std::clamp(int(175 * pr.rate + 0.5), 80, 450), 0);
  espeak_SetParameter(espeakPITCH, std::clamp(int(50 + 100 * (pr.pitch - 1) + 0.5), 0, 100), 0);
  espeak_SetParameter(espeakRANGE, std::clamp(int(50 * pr.range + 0.5), 0, 100), 0);
  Collected c;
  collecting = &c;
  const espeak_ERROR e = espeak_Synth(text.c_str(), text.size() + 1, 0, POS_CHARACTER, 0, espeakCHARS_UTF8,
                                      nullptr, nullptr);
  espeak_Synchronize();
  collecting = nullptr;
  if (e != EE_OK) fail("espeak-ng", voice.name + ": synthesis failed for \"" + text + "\"");
  return c;
}

// Syllables of one word from its phonemes [a, b): a vowel each, with one onset consonant.
void word_syllables(const std::vector<Phoneme>& ph, size_t a, size_t b, double w_start, double w_end,
                    const TtsWordSpec* spec, std::vector<TtsSyllable>& out) {
  std::vector<size_t> vowels;
  for (size_t i = a; i < b; ++i)
    if (is_vowel(ph[i].name)) vowels.push_back(i);
  if (vowels.empty()) vowels.push_back(a);  // a syllabic consonant: the word is one syllable
  int stress = spec ? spec->stress : 0;
  if (spec && spec->stress >= 0 && spec->syllables != int(vowels.size())) stress = 0;
  const size_t first = out.size();
  for (size_t k = 0; k < vowels.size(); ++k) {
    TtsSyllable s;
    const size_t v = vowels[k];
    s.vowel_start = ph[v].start;
    s.start = k == 0 ? w_start : (v > a && !is_vowel(ph[v - 1].name) && v - 1 > vowels[k - 1] ? ph[v - 1].start : ph[v].start);
    s.stressed = int(k) == stress;
    out.push_back(s);
  }
  for (size_t k = first; k < out.size(); ++k) out[k].end = k + 1 < out.size() ? out[k + 1].start : w_end;
}

}  // namespace

TtsSpoken espeak_speak(const TtsVoice& voice, const std::string& text, const std::vector<TtsWordSpec>& specs,
                       const TtsProsody& prosody) {
  Collected c;
  TtsSpoken out;
  {
    std::lock_guard<std::mutex> lock(espeak_mutex);
    c = run_locked(voice, text, prosody);
    out.sample_rate = espeak_rate;
  }
  out.samples.resize(c.pcm.size());
  for (size_t i = 0; i < c.pcm.size(); ++i) out.samples[i] = float(c.pcm[i]) / 32768.0f;
  const double total = double(c.pcm.size()) / out.sample_rate;
  auto ph_end = [&](size_t i) { return i + 1 < c.phonemes.size() ? c.phonemes[i + 1].start : total; };
  const bool matched = c.words.size() == specs.size();
  size_t p = 0;
  for (size_t w = 0; w < c.words.size(); ++w) {
    const double next = w + 1 < c.words.size() ? c.words[w + 1].first : total;
    while (p < c.phonemes.size() && c.phonemes[p].start < c.words[w].first) ++p;
    size_t a = p, b = p;
    while (b < c.phonemes.size() && c.phonemes[b].start < next) ++b;
    while (a < b && is_pause(c.phonemes[a].name)) ++a;
    size_t last = b;
    while (last > a && is_pause(c.phonemes[last - 1].name)) --last;
    if (a == last) continue;  // no sound in this word
    TtsWord word;
    word.start = c.phonemes[a].start;
    word.end = ph_end(last - 1);
    const int pos = c.words[w].second - 1, len = c.word_lengths[w];
    word.text = pos >= 0 && pos + len <= int(text.size()) ? text.substr(size_t(pos), size_t(len)) : "?";
    word_syllables(c.phonemes, a, last, word.start, word.end, matched ? &specs[w] : nullptr, out.syllables);
    out.words.push_back(word);
    p = b;
  }
  // Phrases: sound between pauses longer than kTtsPhrasePause.
  TtsPhraseSplitter phrases(out.phrases);
  for (size_t i = 0; i < c.phonemes.size(); ++i) phrases.Add(c.phonemes[i].start, ph_end(i), is_pause(c.phonemes[i].name));
  phrases.Finish();
  // Accents: the stressed syllables of each phrase's first and last stressed words.
  for (const auto& [a, b] : out.phrases) {
    TtsSyllable *first = nullptr, *last = nullptr;
    for (TtsSyllable& s : out.syllables)
      if (s.stressed && s.start >= a - 1e-9 && s.end <= b + 1e-9) {
        if (!first) first = &s;
        last = &s;
      }
    if (first) first->accented = true;
    if (last) last->accented = true;
  }
  return out;
}
#else
TtsSpoken espeak_speak(const TtsVoice& voice, const std::string&, const std::vector<TtsWordSpec>&, const TtsProsody&) {
  fail("espeak-ng", voice.name + ": this build has no espeak-ng");
}
#endif

}  // namespace transgesture
