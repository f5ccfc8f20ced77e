// Synthetic speech-and-gesture corpus in the GENEA 2022 layout: speech-like audio (pulse
// train through formant resonators, fricative noise, utterances and pauses) and BVH motion on
// the GENEA 2022 skeleton that depends causally on the audio's events (beats at stressed
// syllables, nods at pitch accents, rest pose in pauses) plus a sway the audio does not
// explain. Deterministic for a seed. Model: docs/synth.md.
#pragma once
#include <cstdint>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "transgesture/audio.hpp"
#include "transgesture/bvh.hpp"

namespace transgesture {

struct SynthConfig {
  int trn_takes = 8;
  int val_takes = 2;
  int tst_takes = 2;
  double take_minutes = 1.0;  // length of every take, in [0.05, 20]
  uint64_t seed = 2022;
  int num_speakers = 4;       // take i of a split is spoken by speaker i % num_speakers
  int sample_rate = 44100;
  double fps = 30.0;
  int threads = 0;            // takes rendered in parallel; 0 = hardware concurrency
  double listening = 0.25;    // chance that a pause is a listening stretch (4-12 s, arms at rest)
  double emphasis_db = 0;     // TTS voices: stressed vowels raised by this many dB, [0, 12] (docs/synth.md)
  // TTS engines speaking the takes ("flite", "espeak"; speakers alternate between their
  // voices); empty: the pulse-train synthesiser (render_speech).
  std::vector<std::string> voices;
  void Validate() const;      // throws Error naming the bad field
};

// Seeded randomness with distributions of our own: std::mt19937_64 is fully specified by
// the standard, std's distributions are not, so these keep the corpus identical everywhere.
class SynthRng {
 public:
  explicit SynthRng(uint64_t seed) : engine_(seed) {}
  double uniform();                      // [0, 1)
  double uniform(double lo, double hi);  // [lo, hi)
  double normal();                       // standard normal (Box-Muller)
  bool chance(double p) { return uniform() < p; }
  int below(int n);                      // [0, n)

 private:
  std::mt19937_64 engine_;
  double spare_ = 0;
  bool has_spare_ = false;
};

// Mixes seeds (splitmix64) so takes, speakers and streams get independent generators.
uint64_t mix_seed(uint64_t a, uint64_t b);

// One speaker's voice and gesture style; the same speaker id gives the same style in every
// take and split (derived from the corpus seed).
struct SynthSpeaker {
  int id = 0;
  double f0_hz = 120;            // median pitch
  double pitch_range_st = 3;     // accent height in semitones
  double formant_scale = 1.0;    // vocal tract length factor
  double syllable_rate = 4.5;    // syllables per second
  double stress_prob = 0.3;
  bool right_handed = true;      // dominant hand beats at every stress, the other sometimes
  double beat_gain_dominant = 1.0, beat_gain_other = 0.6;  // beat height factors
  double other_hand_prob = 0.6;  // chance the non-dominant hand joins a beat
  double lag_dominant = 0.12, lag_other = 0.18, lag_head = 0.15;  // s after the vowel onset
  double beat_duration = 0.4;    // s
  double nod_deg = 6;
  double ready_elbow_dominant = 70, ready_elbow_other = 55;  // degrees while speaking
};
SynthSpeaker make_speaker(int id, uint64_t corpus_seed);

// The speech "score" the audio is rendered from and the gestures are driven by.
struct SynthSyllable {
  double onset = 0;        // s; the fricative (if any) starts here
  double vowel_onset = 0;  // s; voicing starts here
  double end = 0;          // s
  bool stressed = false;
  bool accent = false;     // stressed with a pitch accent (drives head nods)
  double loudness = 1;     // linear amplitude of the vowel, ~0.5..2.2
  double pitch_st = 0;     // accent height in semitones above the utterance's contour
  int vowel = 0;           // index into the vowel formant table
  int fricative = -1;      // index into the fricative table, -1 = none
};
struct SynthUtterance {
  double start = 0, end = 0;  // s
  double gesture_scale = 1;   // per-utterance expressiveness (not inferable from audio)
};
// A word: a stressed syllable (or an utterance's first) and the unstressed ones after it,
// at most three; spelled from its syllables' fricatives and vowels ("sha", "ifo").
struct SynthWord {
  double start = 0, end = 0;  // s: first syllable's onset, last syllable's end
  std::string text;
};
struct SynthScript {
  double duration = 0;  // s
  std::vector<SynthUtterance> utterances;
  std::vector<SynthSyllable> syllables;  // in time order, each inside one utterance
  std::vector<SynthWord> words;          // in time order, grouping the syllables
  std::vector<std::pair<double, double>> listening;  // [start, end) s of the listening stretches
};

// `listening`: the chance that a pause is a listening stretch of 4-12 s instead of 0.3-2 s.
SynthScript plan_speech(const SynthSpeaker& speaker, double seconds, SynthRng& rng, double listening = 0);
// The words of a script (what plan_speech stores in `words`), deterministic.
std::vector<SynthWord> group_words(const SynthScript& script);
// Renders the script; length is round(duration * sample_rate) samples.
Audio render_speech(const SynthScript& script, const SynthSpeaker& speaker, int sample_rate,
                    SynthRng& rng);
// Gesture motion on the GENEA 2022 skeleton, `num_frames` frames at `fps`; frame f depends
// only on syllables whose vowel started before f / fps (minus the speaker's lags) and on the
// audio-independent sway drawn from `rng`.
Motion synth_gesture(const SynthScript& script, const SynthSpeaker& speaker, int num_frames,
                     double fps, SynthRng& rng);

// A take spoken by a TTS voice: conversational sentences (make_sentence) with pauses and
// listening stretches, placed one after another; the script's syllables, words and
// utterances (one per phrase) come from the engine's own timings, loudness is measured on the
// audio. `audio` receives round(seconds * sample_rate) samples.
struct TtsVoice;
SynthScript plan_voice_take(const SynthSpeaker& speaker, const TtsVoice& voice, double seconds, int sample_rate,
                            double listening, double emphasis_db, SynthRng& script_rng, SynthRng& audio_rng,
                            Audio& audio);

struct SynthTake {
  SynthSpeaker speaker;
  SynthScript script;
  Audio audio;    // sample_rate Hz mono
  Motion motion;  // fps, GENEA 2022 skeleton; same duration as the audio (within a frame)
  std::string voice = "pulse";  // the TTS voice, e.g. "flite:slt"
};
// Take number `index` (speaker index % num_speakers) drawn from `seed`.
SynthTake synth_take(const SynthConfig& config, int index, uint64_t seed);

// The split's take seed: independent streams per (corpus seed, split, index).
uint64_t synth_take_seed(uint64_t corpus_seed, const std::string& split, int index);
// Stem of a take, e.g. "trn_2022_v1_000".
std::string synth_take_name(const std::string& split, int index);

// Writes DIR/{trn,val}/{wav,bvh,tsv}/, DIR/tst/{wav,tsv}/ (tsv: GENEA word timings) and
// DIR/{trn,val,tst}_metadata.csv; takes render in parallel (same bytes for any thread
// count); `show_progress` draws a Progress bar.
void write_synth_corpus(const std::filesystem::path& dir, const SynthConfig& config,
                        bool show_progress = false);

}  // namespace transgesture
