// Synthetic corpus: takes from independent seeded streams, written in the GENEA 2022 layout.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "audio/words.hpp"
#include "data/synth.hpp"
#include "data/synth_tts.hpp"
#include "transgesture/error.hpp"
#include "util/fileio.hpp"
#include "util/parallel.hpp"
#include "util/progress.hpp"

namespace transgesture {

void SynthConfig::Validate() const {
  auto bad = [](const char* field, const std::string& what) { fail(std::string("SynthConfig.") + field, what); };
  if (trn_takes < 0 || trn_takes > 999) bad("trn_takes", "must be in [0, 999]");
  if (val_takes < 0 || val_takes > 999) bad("val_takes", "must be in [0, 999]");
  if (tst_takes < 0 || tst_takes > 999) bad("tst_takes", "must be in [0, 999]");
  if (trn_takes + val_takes + tst_takes == 0) bad("trn_takes", "no takes requested");
  if (!(take_minutes >= 0.05 && take_minutes <= 20)) bad("take_minutes", "must be in [0.05, 20]");
  if (num_speakers < 1 || num_speakers > 64) bad("num_speakers", "must be in [1, 64]");
  if (sample_rate < 16000 || sample_rate > 192000) bad("sample_rate", "must be in [16000, 192000]");
  if (!(fps >= 10 && fps <= 240)) bad("fps", "must be in [10, 240]");
  if (threads < 0 || threads > 256) bad("threads", "must be in [0, 256]");
  if (!(listening >= 0 && listening <= 1)) bad("listening", "must be in [0, 1]");
  if (!(emphasis_db >= 0 && emphasis_db <= 12)) bad("emphasis_db", "must be in [0, 12] dB");
  if (emphasis_db > 0 && voices.empty()) bad("emphasis_db", "applies to TTS voices only (voices flite or espeak)");
  if (!voices.empty()) tts_voices(voices);  // names and availability of the engines
}

uint64_t synth_take_seed(uint64_t corpus_seed, const std::string& split, int index) {
  uint64_t h = corpus_seed;
  for (char c : split) h = mix_seed(h, static_cast<unsigned char>(c));
  return mix_seed(h, static_cast<uint64_t>(index));
}

std::string synth_take_name(const std::string& split, int index) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "_2022_v1_%03d", index);
  return split + buf;
}

SynthTake synth_take(const SynthConfig& config, int index, uint64_t seed) {
  config.Validate();
  if (index < 0) fail("synth_take", "negative take index");
  SynthTake take;
  take.speaker = make_speaker(index % config.num_speakers, config.seed);
  // Whole frames, and audio exactly as long as the motion.
  const int frames = static_cast<int>(std::floor(config.take_minutes * 60 * config.fps));
  SynthRng script_rng(mix_seed(seed, 1)), audio_rng(mix_seed(seed, 2)), motion_rng(mix_seed(seed, 3));
  if (config.voices.empty()) {
    take.script = plan_speech(take.speaker, frames / config.fps, script_rng, config.listening);
    take.audio = render_speech(take.script, take.speaker, config.sample_rate, audio_rng);
  } else {  // speaker i speaks with voice i of the interleaved table
    const std::vector<TtsVoice> voices = tts_voices(config.voices);
    const TtsVoice& v = voices[size_t(take.speaker.id) % voices.size()];
    take.voice = std::string(v.engine == TtsEngine::flite ? "flite:" : "espeak:") + v.name;
    take.speaker.f0_hz = v.f0_hz;
    take.script = plan_voice_take(take.speaker, v, frames / config.fps, config.sample_rate, config.listening,
                                  config.emphasis_db, script_rng, audio_rng, take.audio);
  }
  take.motion = synth_gesture(take.script, take.speaker, frames, config.fps, motion_rng);
  return take;
}

namespace {

struct Job {
  std::string split;
  int index;
};

double listening_seconds(const SynthScript& s) {
  double sum = 0;
  for (const auto& [a, b] : s.listening) sum += b - a;
  return sum;
}

std::string word_tsv(const SynthScript& s) {
  std::vector<WordTiming> words;
  for (const SynthWord& w : s.words) words.push_back({w.start, w.end, w.text});
  return format_word_tsv(words);
}

std::string metadata_row(const std::string& name, const SynthTake& t) {
  std::ostringstream os;
  os << name << ',' << t.speaker.id << ',' << (t.speaker.right_handed ? "right" : "left") << ','
     << std::lround(t.speaker.f0_hz) << ',' << t.audio.Duration() << ',' << t.script.utterances.size()
     << ',' << t.script.syllables.size() << ',' << t.script.words.size() << ',' << listening_seconds(t.script) << ','
     << t.voice << '\n';
  return os.str();
}

void write_metadata(const std::filesystem::path& dir, const std::vector<Job>& jobs,
                    const std::vector<std::string>& rows, const std::string& split) {
  std::string csv = "prefix,speaker_id,dominant_hand,f0_hz,duration_s,utterances,syllables,words,listening_s,voice\n";
  for (size_t i = 0; i < jobs.size(); ++i)
    if (jobs[i].split == split) csv += rows[i];
  write_file_atomic(dir / (split + "_metadata.csv"), csv);
}

}  // namespace

void write_synth_corpus(const std::filesystem::path& dir, const SynthConfig& config, bool show_progress) {
  config.Validate();
  namespace fs = std::filesystem;
  std::vector<Job> jobs;
  for (auto [split, n] : {std::pair<const char*, int>{"trn", config.trn_takes}, {"val", config.val_takes},
                          {"tst", config.tst_takes}}) {
    std::error_code ec;
    for (const char* sub : {"wav", "bvh", "tsv"}) {
      if (std::string(split) == "tst" && std::string(sub) == "bvh") continue;  // GENEA tst has no motion
      fs::create_directories(dir / split / sub, ec);
      if (ec) fail((dir / split / sub).string(), "cannot create directory: " + ec.message());
    }
    for (int i = 0; i < n; ++i) jobs.push_back({split, i});
  }
  std::vector<std::string> rows(jobs.size());
  Progress progress("synth", jobs.size(), "takes");
  progress.quiet = !show_progress;
  parallel_for(jobs.size(), config.threads, [&](size_t j) {
    const Job& job = jobs[j];
    const std::string name = synth_take_name(job.split, job.index);
    SynthTake take = synth_take(config, job.index, synth_take_seed(config.seed, job.split, job.index));
    write_wav(dir / job.split / "wav" / (name + ".wav"), take.audio);
    if (job.split != "tst") write_bvh(dir / job.split / "bvh" / (name + ".bvh"), take.motion);
    write_file_atomic(dir / job.split / "tsv" / (name + ".tsv"), word_tsv(take.script));
    rows[j] = metadata_row(name, take);
    progress.advance();
  });
  progress.finish();
  for (const char* split : {"trn", "val", "tst"}) write_metadata(dir, jobs, rows, split);
}

}  // namespace transgesture
