// Synthetic speech: a script of utterances and syllables, rendered as a glottal pulse train
// through cascaded formant resonators plus filtered-noise fricatives and background noise.
// Model and parameter ranges: docs/synth.md.
#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>

#include "data/synth.hpp"
#include "transgesture/error.hpp"

namespace transgesture {

double SynthRng::uniform() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }
double SynthRng::uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
int SynthRng::below(int n) { return std::min(n - 1, static_cast<int>(uniform() * n)); }
double SynthRng::normal() {
  if (has_spare_) {  // Box-Muller makes two independent normals per pair of uniforms
    has_spare_ = false;
    return spare_;
  }
  const double u1 = 1.0 - uniform();  // (0, 1]: log stays finite
  const double u2 = uniform();
  const double r = std::sqrt(-2.0 * std::log(u1)), a = 2.0 * std::numbers::pi * u2;
  spare_ = r * std::sin(a);
  has_spare_ = true;
  return r * std::cos(a);
}

uint64_t mix_seed(uint64_t a, uint64_t b) {
  uint64_t z = a + 0x9e3779b97f4a7c15ULL * (b + 1);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

SynthSpeaker make_speaker(int id, uint64_t corpus_seed) {
  SynthRng rng(mix_seed(corpus_seed, 0x5be4ull + static_cast<uint64_t>(id)));
  SynthSpeaker s;
  s.id = id;
  const bool high_voice = id % 2 == 1;  // alternate low and high voices
  s.f0_hz = high_voice ? rng.uniform(165, 205) : rng.uniform(98, 135);
  s.formant_scale = high_voice ? rng.uniform(1.1, 1.2) : rng.uniform(0.93, 1.03);
  s.pitch_range_st = rng.uniform(2.5, 5.0);
  s.syllable_rate = rng.uniform(3.4, 5.6);
  s.stress_prob = rng.uniform(0.25, 0.4);
  s.right_handed = id % 4 != 2;  // most speakers right-handed, one in four left
  s.beat_gain_dominant = rng.uniform(0.85, 1.15);
  s.beat_gain_other = rng.uniform(0.4, 0.7);
  s.other_hand_prob = rng.uniform(0.45, 0.75);
  s.lag_dominant = rng.uniform(0.10, 0.16);
  s.lag_other = s.lag_dominant + rng.uniform(0.03, 0.08);
  s.lag_head = rng.uniform(0.12, 0.2);
  s.beat_duration = rng.uniform(0.35, 0.45);
  s.nod_deg = rng.uniform(4, 8);
  s.ready_elbow_dominant = rng.uniform(65, 80);
  s.ready_elbow_other = rng.uniform(45, 60);
  return s;
}

namespace {

constexpr int kVowels = 7, kFricatives = 3;
// F1..F3 (Hz) of /i e ae a o u schwa/ for an adult male voice; scaled per speaker.
constexpr std::array<std::array<double, 3>, kVowels> kVowelFormants{{{270, 2290, 3010},
                                                                     {530, 1840, 2480},
                                                                     {660, 1720, 2410},
                                                                     {730, 1090, 2440},
                                                                     {570, 840, 2410},
                                                                     {300, 870, 2240},
                                                                     {500, 1500, 2500}}};
constexpr std::array<double, 4> kFormantBandwidth{70, 100, 160, 250};
constexpr double kF4 = 3500;
// Fricative noise band centre and bandwidth (Hz): /s/, /sh/, /f/.
constexpr std::array<std::array<double, 2>, kFricatives> kFricativeBands{{{6200, 2000}, {3000, 1400}, {4800, 4000}}};

void plan_utterance(const SynthSpeaker& sp, SynthUtterance& u, SynthRng& rng,
                    std::vector<SynthSyllable>& out) {
  const double rate = sp.syllable_rate * rng.uniform(0.9, 1.1);
  double t = u.start;
  bool prev_stressed = false;
  for (int k = 0;; ++k) {
    SynthSyllable s;
    s.stressed = !prev_stressed && rng.chance(k == 0 ? 0.5 : sp.stress_prob);
    double d = rng.uniform(0.75, 1.25) / rate * (s.stressed ? 1.25 : 1.0);
    if (t + d > u.end && k > 0) break;
    s.onset = t;
    s.end = t + d;
    s.fricative = rng.chance(0.4) ? rng.below(kFricatives) : -1;
    s.vowel_onset = t + (s.fricative >= 0 ? std::min(0.35 * d, rng.uniform(0.05, 0.11)) : 0.0);
    s.loudness = s.stressed ? rng.uniform(1.5, 2.2) : rng.uniform(0.6, 1.1);
    s.accent = s.stressed && rng.chance(0.75);
    s.pitch_st = s.accent ? sp.pitch_range_st * rng.uniform(0.7, 1.3) : rng.uniform(-0.5, 0.5);
    s.vowel = rng.below(kVowels);
    out.push_back(s);
    prev_stressed = s.stressed;
    t = s.end;
  }
  u.end = out.back().end;
}

}  // namespace

SynthScript plan_speech(const SynthSpeaker& speaker, double seconds, SynthRng& rng, double listening) {
  if (!(seconds >= 2.0)) fail("plan_speech", "take shorter than 2 s");
  if (!(listening >= 0 && listening <= 1)) fail("plan_speech", "listening must be in [0, 1]");
  SynthScript script;
  script.duration = seconds;
  double t = rng.uniform(0.3, 1.0);
  while (t + 1.0 < seconds - 0.2) {
    SynthUtterance u;
    u.start = t;
    u.end = std::min(t + rng.uniform(1.0, 6.0), seconds - 0.2);
    u.gesture_scale = rng.uniform(0.7, 1.3);
    plan_utterance(speaker, u, rng, script.syllables);
    script.utterances.push_back(u);
    double pause = rng.uniform(0.3, 2.0);
    if (listening > 0 && rng.chance(listening)) {  // the other party talks; this speaker listens
      pause = rng.uniform(4.0, 12.0);
      script.listening.emplace_back(u.end, std::min(u.end + pause, seconds));
    }
    t = u.end + pause;
  }
  script.words = group_words(script);
  return script;
}

std::vector<SynthWord> group_words(const SynthScript& script) {
  static const char* const kVowelText[kVowels] = {"i", "e", "a", "ah", "o", "u", "uh"};
  static const char* const kFricText[kFricatives] = {"s", "sh", "f"};
  std::vector<SynthWord> words;
  size_t in_word = 0;
  double prev_end = -1;
  for (const SynthSyllable& s : script.syllables) {
    const bool new_utterance = s.onset > prev_end + 1e-9;  // syllables of an utterance are contiguous
    if (words.empty() || new_utterance || s.stressed || in_word == 3) {
      words.push_back({s.onset, s.end, ""});
      in_word = 0;
    }
    SynthWord& w = words.back();
    w.end = s.end;
    if (s.fricative >= 0) w.text += kFricText[s.fricative];
    w.text += kVowelText[s.vowel];
    ++in_word;
    prev_end = s.end;
  }
  return words;
}

namespace {

// Klatt-style two-pole resonator with unity gain at DC.
struct Resonator {
  double a = 1, b = 0, c = 0, y1 = 0, y2 = 0;
  void tune(double freq, double bw, double fs) {
    const double r = std::exp(-std::numbers::pi * bw / fs);
    c = -r * r;
    b = 2 * r * std::cos(2 * std::numbers::pi * freq / fs);
    a = 1 - b - c;
  }
  double operator()(double x) {
    const double y = a * x + b * y1 + c * y2;
    y2 = y1;
    y1 = y;
    return y;
  }
};

// Two-pole band-pass with zeros at DC and Nyquist, about unity gain at the centre.
struct BandPass {
  double g = 0, b = 0, c = 0, x1 = 0, x2 = 0, y1 = 0, y2 = 0;
  void tune(double freq, double bw, double fs) {
    const double r = std::exp(-std::numbers::pi * bw / fs);
    c = -r * r;
    b = 2 * r * std::cos(2 * std::numbers::pi * freq / fs);
    g = 0.5 * (1 - r * r);
  }
  double operator()(double x) {
    const double y = g * (x - x2) + b * y1 + c * y2;
    x2 = x1;
    x1 = x;
    y2 = y1;
    y1 = y;
    return y;
  }
};

// One period of the glottal flow (rising, closing, closed phases); phase in [0, 1).
double glottal_flow(double phase) {
  constexpr double open = 0.5, close = 0.6;  // quick closure: energy up to F3/F4
  if (phase < open) return 0.5 * (1 - std::cos(std::numbers::pi * phase / open));
  if (phase < close) return std::cos(0.5 * std::numbers::pi * (phase - open) / (close - open));
  return 0;
}

double smoothstep(double x) {
  x = std::clamp(x, 0.0, 1.0);
  return x * x * (3 - 2 * x);
}

// Per-sample controls of the source-filter model at time t.
struct Controls {
  double voice = 0, noise = 0, f0 = 0;
  std::array<double, 3> formants{500, 1500, 2500};
  int fricative = 0;
};

class ControlTrack {
 public:
  ControlTrack(const SynthScript& s, const SynthSpeaker& sp) : script_(s), speaker_(sp) {}

  // t must not decrease between calls.
  void at(double t, Controls& c) {
    const auto& syl = script_.syllables;
    while (k_ < syl.size() && syl[k_].end <= t) ++k_;
    while (u_ < script_.utterances.size() && script_.utterances[u_].end <= t) ++u_;
    c.voice = c.noise = 0;
    if (k_ >= syl.size() || syl[k_].onset > t) return;  // pause: keep last pitch/formants
    const SynthSyllable& s = syl[k_];
    if (t < s.vowel_onset) {
      const double edge = 0.012;
      c.noise = 0.8 * std::sqrt(s.loudness) * smoothstep((t - s.onset) / edge) *
                smoothstep((s.vowel_onset + 0.01 - t) / edge);
      c.fricative = std::max(0, s.fricative);
    }
    const double v = (t - s.vowel_onset) / (s.end - s.vowel_onset);
    if (v >= 0) {
      c.voice = s.loudness * smoothstep((t - s.vowel_onset) / 0.015) * smoothstep((s.end - t) / 0.035);
      const auto& from = kVowelFormants[k_ > 0 ? syl[k_ - 1].vowel : s.vowel];
      const auto& to = kVowelFormants[s.vowel];
      const double w = smoothstep(v / 0.3);  // coarticulation glide from the previous vowel
      for (int i = 0; i < 3; ++i) c.formants[i] = speaker_.formant_scale * (from[i] + w * (to[i] - from[i]));
    }
    c.f0 = pitch(t, s, std::max(0.0, v));
  }

 private:
  // Declining utterance contour, plus the syllable's accent as a smooth bump over its vowel.
  double pitch(double t, const SynthSyllable& s, double v) const {
    double decl = 0;
    if (u_ < script_.utterances.size()) {
      const SynthUtterance& u = script_.utterances[u_];
      decl = 1.5 - 3.0 * std::clamp((t - u.start) / (u.end - u.start), 0.0, 1.0);
    }
    const double st = decl + s.pitch_st * std::sin(std::numbers::pi * std::min(v, 1.0));
    return std::clamp(speaker_.f0_hz * std::exp2(st / 12.0), 90.0, 250.0);
  }

  const SynthScript& script_;
  const SynthSpeaker& speaker_;
  size_t k_ = 0, u_ = 0;
};

}  // namespace

Audio render_speech(const SynthScript& script, const SynthSpeaker& speaker, int sample_rate,
                    SynthRng& rng) {
  if (sample_rate < 16000) fail("render_speech", "sample_rate below 16000");
  const double fs = sample_rate;
  Audio audio;
  audio.sample_rate = sample_rate;
  audio.samples.assign(static_cast<size_t>(std::llround(script.duration * fs)), 0.0f);
  ControlTrack track(script, speaker);
  Controls c;
  c.f0 = speaker.f0_hz;
  std::array<Resonator, 4> vocal;
  BandPass fric;
  double phase = 0, prev_flow = 0, peak = 1e-9;
  constexpr int kControlEvery = 32;  // control rate: coefficients change slowly
  for (size_t n = 0; n < audio.samples.size(); ++n) {
    if (n % kControlEvery == 0) {
      track.at(static_cast<double>(n) / fs, c);
      for (int i = 0; i < 3; ++i) vocal[i].tune(c.formants[i], kFormantBandwidth[i], fs);
      vocal[3].tune(kF4 * speaker.formant_scale, kFormantBandwidth[3], fs);
      fric.tune(kFricativeBands[c.fricative][0], kFricativeBands[c.fricative][1], fs);
    }
    phase += c.f0 / fs;
    if (phase >= 1) phase -= 1;
    const double flow = glottal_flow(phase);
    // Lip radiation ~ derivative of the flow, scaled so its level does not grow with f0.
    double x = (flow - prev_flow) * fs / c.f0 * 0.1 + 0.01 * rng.normal();
    prev_flow = flow;
    for (auto& r : vocal) x = r(x);
    const double hiss = fric(rng.normal());
    const double y = c.voice * x + c.noise * hiss;
    audio.samples[n] = static_cast<float>(y);
    peak = std::max(peak, std::abs(y));
  }
  // Fixed peak level, then a faint low-passed background noise (room tone).
  const double gain = 0.6 / peak;
  double room = 0;
  for (float& s : audio.samples) {
    room = 0.9 * room + 0.1 * rng.normal();
    s = static_cast<float>(s * gain + 0.004 * room);
  }
  return audio;
}

}  // namespace transgesture
