// Takes spoken by TTS voices: sentences placed with pauses and listening stretches; the
// gesture script (utterances, syllables, words) comes from the engines' timings.
#include <algorithm>
#include <cmath>
#include <numbers>

#include "data/synth.hpp"
#include "data/synth_tts.hpp"
#include "transgesture/error.hpp"

namespace transgesture {

namespace {

// The speaker's habitual prosody for a voice (drawn per speaker, so stable across takes).
struct VoiceStyle {
  double rate = 1, pitch = 1, range = 1;
};
VoiceStyle voice_style(const SynthSpeaker& sp) {
  SynthRng rng(mix_seed(0x766f696365ull, uint64_t(sp.id) * 7919 + uint64_t(sp.syllable_rate * 1000)));
  return {rng.uniform(0.85, 1.2), rng.uniform(0.9, 1.1), rng.uniform(0.6, 1.4)};
}

double rms(const std::vector<float>& x, double a, double b, int fs) {
  const size_t i0 = size_t(std::max(0.0, a * fs)), i1 = std::min(x.size(), size_t(std::max(0.0, b * fs)));
  double s = 0;
  for (size_t i = i0; i < i1; ++i) s += double(x[i]) * x[i];
  return i1 > i0 ? std::sqrt(s / double(i1 - i0)) : 0.0;
}

// Loudness of every syllable from the audio: its vowel's RMS over the take's median,
// times 1.85 (stressed) or 0.85 (unstressed), as the pulse corpus's ranges.
void measure_loudness(SynthScript& script, const std::vector<float>& x, int fs) {
  std::vector<double> r;
  for (const SynthSyllable& s : script.syllables) r.push_back(rms(x, s.vowel_onset, s.end, fs));
  if (r.empty()) return;
  std::vector<double> sorted = r;
  std::nth_element(sorted.begin(), sorted.begin() + long(sorted.size() / 2), sorted.end());
  const double median = std::max(1e-6, sorted[sorted.size() / 2]);
  for (size_t k = 0; k < r.size(); ++k) {
    SynthSyllable& s = script.syllables[k];
    s.loudness = std::clamp((s.stressed ? 1.85 : 0.85) * r[k] / median, 0.4, 2.4);
  }
}

// Lively speech marks its stressed syllables by loudness as well as pitch; the TTS voices do
// so only faintly, and the 13 MFCCs hardly see pitch. So the stressed vowels of `x` (which
// starts at `t0` s of the sentence) can be raised by `db`, with 10 ms ramps: the beat
// strokes that follow them (synth_gesture) become audible in the features.
void emphasise(std::vector<float>& x, const std::vector<TtsSyllable>& syllables, double t0, int fs, double db) {
  if (db <= 0) return;
  const double g = std::pow(10.0, db / 20) - 1, ramp = 0.010 * fs;
  for (const TtsSyllable& s : syllables) {
    if (!s.stressed) continue;
    const double a = (s.vowel_start - t0) * fs, b = (s.end - t0) * fs;
    const long i0 = std::max(0L, long(a - ramp)), i1 = std::min(long(x.size()), long(b + ramp));
    for (long i = i0; i < i1; ++i) {
      const double u = std::clamp(std::min(double(i) - (a - ramp), (b + ramp) - double(i)) / ramp, 0.0, 1.0);
      x[size_t(i)] *= float(1 + g * 0.5 * (1 - std::cos(std::numbers::pi * u)));
    }
  }
}

// Places one spoken sentence at `t` (its first phrase's start); returns its length in s.
double place(const TtsSpoken& sp, double t, double gain, double emphasis_db, int fs, std::vector<float>& buf,
             SynthScript& script, SynthRng& rng) {
  const double lead = std::max(0.0, sp.phrases.front().first - 0.03);
  const double tail = std::min(double(sp.samples.size()) / sp.sample_rate, sp.phrases.back().second + 0.06);
  const size_t a = size_t(lead * sp.sample_rate), b = size_t(tail * sp.sample_rate);
  std::vector<float> part(sp.samples.begin() + long(a), sp.samples.begin() + long(b));
  emphasise(part, sp.syllables, double(a) / sp.sample_rate, sp.sample_rate, emphasis_db);
  if (sp.sample_rate != fs) part = resample(part, sp.sample_rate, fs);
  float peak = 1e-6f;
  for (float v : part) peak = std::max(peak, std::abs(v));
  const size_t at = size_t(std::llround(t * fs));
  for (size_t i = 0; i < part.size() && at + i < buf.size(); ++i) buf[at + i] += float(gain / peak) * part[i];
  const double shift = t - double(a) / sp.sample_rate;
  for (const auto& [p0, p1] : sp.phrases) script.utterances.push_back({p0 + shift, p1 + shift, rng.uniform(0.7, 1.3)});
  for (const TtsSyllable& s : sp.syllables) {
    SynthSyllable y;
    y.onset = s.start + shift;
    y.vowel_onset = std::max(y.onset, s.vowel_start + shift);
    y.end = std::max(y.vowel_onset + 0.01, s.end + shift);
    y.stressed = s.stressed;
    y.accent = s.accented;
    script.syllables.push_back(y);
  }
  for (const TtsWord& w : sp.words) script.words.push_back({w.start + shift, w.end + shift, w.text});
  return double(b - a) / sp.sample_rate;
}

}  // namespace

SynthScript plan_voice_take(const SynthSpeaker& speaker, const TtsVoice& voice, double seconds, int sample_rate,
                            double listening, double emphasis_db, SynthRng& script_rng, SynthRng& audio_rng,
                            Audio& audio) {
  if (!(seconds >= 2.0)) fail("plan_voice_take", "take shorter than 2 s");
  const VoiceStyle style = voice_style(speaker);
  SynthScript script;
  script.duration = seconds;
  audio.sample_rate = sample_rate;
  audio.samples.assign(size_t(std::llround(seconds * sample_rate)), 0.0f);
  double t = script_rng.uniform(0.3, 1.0);
  // A short take gets more tries at its first sentence (from near its start), so that takes of
  // a few seconds still speak.
  for (int tries = 0; t + 1.0 < seconds - 0.2 && tries < (script.syllables.empty() ? 24 : 3);) {
    bool question = false;
    const std::vector<TtsWordSpec> words = make_sentence(script_rng, question);
    const TtsProsody pr{std::clamp(style.rate * script_rng.uniform(0.92, 1.08), 0.6, 1.6),
                        std::clamp(style.pitch * script_rng.uniform(0.96, 1.04), 0.8, 1.25),
                        std::clamp(style.range * script_rng.uniform(0.85, 1.15), 0.3, 1.6)};
    const double gain = 0.6 * script_rng.uniform(0.6, 1.0);  // sentence peak level
    const TtsSpoken sp = tts_speak(voice, words, pr, question);
    const double len = sp.phrases.back().second + 0.06 - std::max(0.0, sp.phrases.front().first - 0.03);
    if (t + len > seconds - 0.2) {  // does not fit: try a (likely shorter) other sentence
      ++tries;
      if (script.syllables.empty()) t = std::min(t, 0.2);
      continue;
    }
    place(sp, t, gain, emphasis_db, sample_rate, audio.samples, script, script_rng);
    tries = 0;
    const double end = script.utterances.back().end;
    double pause = script_rng.uniform(0.3, 2.0);
    if (listening > 0 && script_rng.chance(listening)) {  // the other party talks; this speaker listens
      pause = script_rng.uniform(4.0, 12.0);
      script.listening.emplace_back(end, std::min(end + pause, seconds));
    }
    t = end + pause;
  }
  if (script.syllables.empty())
    fail("plan_voice_take", voice.name + ": no sentence fits in a take of " + std::to_string(seconds) +
                                " s (use longer takes, or --voices pulse)");
  measure_loudness(script, audio.samples, sample_rate);
  double room = 0;  // faint low-passed room tone, as the pulse corpus
  for (float& s : audio.samples) {
    room = 0.9 * room + 0.1 * audio_rng.normal();
    s = std::clamp(s + float(0.004 * room), -1.0f, 1.0f);
  }
  return script;
}

}  // namespace transgesture
