// flite: the clustergen voices rms, slt and awb. Timings come from the utterance's relations
// (Segment end times, SylStructure, the syllables' stress and accent features).
#include <cstring>
#include <mutex>

#include "data/synth_tts.hpp"
#include "transgesture/error.hpp"

#ifdef TG_HAVE_FLITE
extern "C" {
#include <flite/flite.h>
cst_voice* register_cmu_us_rms(const char* voxdir);
cst_voice* register_cmu_us_slt(const char* voxdir);
cst_voice* register_cmu_us_awb(const char* voxdir);
}
#endif

namespace transgesture {

#ifdef TG_HAVE_FLITE
namespace {

struct FliteVoices {
  cst_voice *rms = nullptr, *slt = nullptr, *awb = nullptr;
};

// Registered once, then only read (each utterance carries its own prosody features).
const FliteVoices& flite_voices() {
  static std::once_flag once;
  static FliteVoices v;
  std::call_once(once, [] {
    flite_init();
    v.rms = register_cmu_us_rms(nullptr);
    v.slt = register_cmu_us_slt(nullptr);
    v.awb = register_cmu_us_awb(nullptr);
  });
  return v;
}

cst_voice* find_voice(const std::string& name) {
  const FliteVoices& v = flite_voices();
  cst_voice* voice = name == "rms" ? v.rms : name == "slt" ? v.slt : name == "awb" ? v.awb : nullptr;
  if (!voice) fail("flite", "unknown or unregistered voice '" + name + "' (rms, slt, awb)");
  return voice;
}

bool is_pause(const cst_item* seg) { return std::strcmp(item_feat_string(seg, "name"), "pau") == 0; }
double seg_start(const cst_item* seg) {
  const cst_item* p = item_prev(seg);
  return p ? item_feat_float(p, "end") : 0.0;
}

void read_syllables(cst_utterance* u, TtsSpoken& out) {
  for (cst_item* syl = relation_head(utt_relation(u, "Syllable")); syl; syl = item_next(syl)) {
    const cst_item* first = item_daughter(item_as(syl, "SylStructure"));
    if (!first) continue;
    TtsSyllable s;
    const cst_item* seg = item_as(first, "Segment");
    s.start = seg_start(seg);
    s.vowel_start = s.start;
    bool found_vowel = false;
    for (const cst_item* d = first; d; d = item_next(d)) {
      const cst_item* sg = item_as(d, "Segment");
      if (!found_vowel && std::strcmp(ffeature_string(sg, "ph_vc"), "+") == 0) {
        s.vowel_start = seg_start(sg);
        found_vowel = true;
      }
      s.end = item_feat_float(sg, "end");
    }
    const bool content = std::strcmp(ffeature_string(syl, "R:SylStructure.parent.gpos"), "content") == 0;
    s.stressed = content && ffeature_int(syl, "stress") > 0;
    s.accented = s.stressed && std::strcmp(ffeature_string(syl, "accented"), "1") == 0;
    out.syllables.push_back(s);
  }
}

void read_words(cst_utterance* u, TtsSpoken& out) {
  for (cst_item* w = relation_head(utt_relation(u, "Word")); w; w = item_next(w)) {
    const cst_item* syl = item_daughter(item_as(w, "SylStructure"));
    if (!syl) continue;
    TtsWord word;
    word.text = item_feat_string(w, "name");
    word.start = seg_start(item_as(item_daughter(syl), "Segment"));
    for (; syl; syl = item_next(syl)) word.end = item_feat_float(item_as(item_last_daughter(syl), "Segment"), "end");
    out.words.push_back(word);
  }
}

void read_phrases(cst_utterance* u, TtsSpoken& out) {
  TtsPhraseSplitter phrases(out.phrases);
  for (cst_item* seg = relation_head(utt_relation(u, "Segment")); seg; seg = item_next(seg))
    phrases.Add(seg_start(seg), item_feat_float(seg, "end"), is_pause(seg));
  phrases.Finish();
}

}  // namespace

TtsSpoken flite_speak(const TtsVoice& voice, const std::string& text, const std::vector<TtsWordSpec>&,
                      const TtsProsody& prosody) {
  cst_voice* v = find_voice(voice.name);
  cst_utterance* u = new_utterance();
  utt_set_input_text(u, text.c_str());
  utt_init(u, v);
  feat_set_float(u->features, "duration_stretch", static_cast<float>(1.0 / prosody.rate));
  feat_set_float(u->features, "f0_shift", static_cast<float>(prosody.pitch));
  if (!utt_synth(u)) {
    delete_utterance(u);
    fail("flite", voice.name + ": synthesis failed for \"" + text + "\"");
  }
  TtsSpoken out;
  const cst_wave* w = utt_wave(u);
  out.sample_rate = w->sample_rate;
  out.samples.resize(size_t(w->num_samples));
  for (int i = 0; i < w->num_samples; ++i) out.samples[size_t(i)] = float(w->samples[i]) / 32768.0f;
  read_syllables(u, out);
  read_words(u, out);
  read_phrases(u, out);
  delete_utterance(u);
  return out;
}
#else
TtsSpoken flite_speak(const TtsVoice& voice, const std::string&, const std::vector<TtsWordSpec>&, const TtsProsody&) {
  fail("flite", voice.name + ": this build has no flite");
}
#endif

}  // namespace transgesture
