// `transgesture response`: how a model responds to speech it never trained on (issue 18).
// For each clip, clean and with microphone effects applied at test time: the correlation of
// the generated hand height with the clip's loudness and of the wrist speed with its
// syllable envelope, each against the clip's own audio and against another clip's
// (matched vs mismatched), and beat consistency with its own vs another clip's onsets. With
// --corpus, also the MFCC distribution of a training corpus against the clips'
// (per-coefficient mean and std, Fréchet distance). Definitions: docs/evaluation.md.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "audio/onsets.hpp"
#include "data/synth.hpp"
#include "eval/beats.hpp"
#include "eval/frechet.hpp"
#include "model/model_file.hpp"
#include "motion/skeleton.hpp"
#include "registry.hpp"
#include "train/augment.hpp"
#include "transgesture/error.hpp"
#include "transgesture/transgesture.hpp"
#include "util/fileio.hpp"
#include "util/parallel.hpp"

namespace {
namespace fs = std::filesystem;
using namespace transgesture;
using nlohmann::json;

struct Args {
  std::string model, corpus, json;
  std::vector<std::string> audio, bvh;
  uint64_t seed = 18;
  double segment = 0;  // cut each clip (and its --bvh motion) into pieces of this many seconds
};

// Mean over a centred window of w frames.
std::vector<double> smooth(const std::vector<double>& x, int w) {
  std::vector<double> y(x.size(), 0.0);
  for (size_t i = 0; i < x.size(); ++i) {
    const size_t a = i >= size_t(w / 2) ? i - size_t(w / 2) : 0, b = std::min(x.size(), i + size_t(w / 2) + 1);
    for (size_t k = a; k < b; ++k) y[i] += x[k] / double(b - a);
  }
  return y;
}

// Correlation of a[t] with b[t + lag] over their common frames.
double correlation(const std::vector<double>& a, const std::vector<double>& b, int lag) {
  const long n = long(std::min(a.size(), b.size())) - lag;
  if (n < 30) return 0;
  double ma = 0, mb = 0;
  for (long i = 0; i < n; ++i) ma += a[size_t(i)] / n, mb += b[size_t(i + lag)] / n;
  double sab = 0, saa = 0, sbb = 0;
  for (long i = 0; i < n; ++i) {
    const double u = a[size_t(i)] - ma, v = b[size_t(i + lag)] - mb;
    sab += u * v, saa += u * u, sbb += v * v;
  }
  return saa > 0 && sbb > 0 ? sab / std::sqrt(saa * sbb) : 0.0;
}
double best_lag(const std::vector<double>& audio, const std::vector<double>& motion, int max_lag) {
  double best = -1;
  for (int lag = 0; lag <= max_lag; ++lag) best = std::max(best, correlation(audio, motion, lag));
  return best;
}

struct AudioSide {
  std::vector<double> loudness, syllables, onsets;  // per frame (1 s mean RMS, 0.33 s mean flux); s
};
struct MotionSide {
  std::vector<double> height, speed;  // both wrists: summed height (cm), 0.33 s mean speed (cm/s)
  FrameMatrix positions;
};

AudioSide audio_side(const Audio& a, const MfccConfig& mc) {
  AudioSide s;
  const std::vector<float> mel = compute_log_mel(a, mc);
  const std::vector<double> flux = spectral_flux(mel, mc.n_mels, mc.top_db);
  const size_t frames = flux.size();
  std::vector<double> rms(frames, 0.0);
  const double hop = double(a.sample_rate) / mc.fps;
  for (size_t f = 0; f < frames; ++f) {
    const size_t b = size_t(double(f) * hop), e = std::min(a.samples.size(), size_t(double(f + 1) * hop));
    double sq = 0;
    for (size_t i = b; i < e; ++i) sq += double(a.samples[i]) * a.samples[i];
    rms[f] = e > b ? std::sqrt(sq / double(e - b)) : 0.0;
  }
  s.loudness = smooth(rms, mc.fps);
  s.syllables = smooth(flux, mc.fps / 3);
  for (int64_t k : detect_onsets(a, mc)) s.onsets.push_back(double(k) / mc.fps);
  return s;
}

MotionSide motion_side(const Motion& m) {
  MotionSide s;
  s.positions = joint_positions(m);
  const double fps = m.FrameRate();
  s.height.assign(size_t(m.num_frames), 0.0);
  std::vector<double> speed(size_t(m.num_frames), 0.0);
  for (const char* name : {"b_l_wrist", "b_r_wrist"}) {
    const int j = m.skeleton.Require(name);
    const std::vector<double> v = joint_speed(s.positions, j, fps);
    for (int f = 0; f < m.num_frames; ++f) s.height[size_t(f)] += s.positions(f, 3 * j + 1), speed[size_t(f)] += v[size_t(f)];
  }
  s.speed = smooth(speed, int(fps / 3));
  return s;
}

// Onsets of `on` that fall within the motion's duration.
double beats(const MotionSide& m, double fps, std::vector<double> on) {
  const double dur = double(m.positions.rows()) / fps;
  on.erase(std::remove_if(on.begin(), on.end(), [dur](double t) { return t >= dur; }), on.end());
  if (on.empty()) return 0;
  return beat_consistency(m.positions, fps, on, BeatConfig{});
}

// The measures of one condition over all clips: clip i's motion against its own audio and,
// mismatched, against every other clip's (their mean: a steadier estimate of the chance level
// than one partner clip). The motion is the model's, or with `truth` the given ground truth.
json measure(const Generator* gen, const MfccConfig& mc, const std::vector<Audio>& clips,
             const std::vector<std::string>& names, const std::vector<Motion>* truth) {
  std::vector<AudioSide> as(clips.size());
  std::vector<MotionSide> ms(clips.size());
  parallel_for(clips.size(), 0, [&](size_t i) {
    as[i] = audio_side(clips[i], mc);
    ms[i] = motion_side(truth ? (*truth)[i] : generate(*gen, clips[i], names[i]).motion);
  });
  const double fps = truth ? truth->front().FrameRate() : gen->FrameRate();
  json rows = json::array();
  double sums[6] = {0, 0, 0, 0, 0, 0};
  const double others = double(clips.size() - 1);
  for (size_t i = 0; i < clips.size(); ++i) {
    double v[6] = {best_lag(as[i].loudness, ms[i].height, int(1.5 * fps)), 0,
                   best_lag(as[i].syllables, ms[i].speed, int(0.5 * fps)), 0,
                   beats(ms[i], fps, as[i].onsets), 0};
    for (size_t o = 0; o < clips.size(); ++o) {
      if (o == i) continue;
      v[1] += best_lag(as[o].loudness, ms[i].height, int(1.5 * fps)) / others;
      v[3] += best_lag(as[o].syllables, ms[i].speed, int(0.5 * fps)) / others;
      v[5] += beats(ms[i], fps, as[o].onsets) / others;
    }
    rows.push_back({{"clip", names[i]}, {"height_own", v[0]}, {"height_mismatched", v[1]}, {"speed_own", v[2]},
                    {"speed_mismatched", v[3]}, {"beats_own", v[4]}, {"beats_shuffled", v[5]}});
    for (int k = 0; k < 6; ++k) sums[k] += v[k] / double(clips.size());
  }
  return {{"clips", rows},
          {"mean", {{"height_own", sums[0]}, {"height_mismatched", sums[1]}, {"speed_own", sums[2]},
                    {"speed_mismatched", sums[3]}, {"beats_own", sums[4]}, {"beats_shuffled", sums[5]}}}};
}

// Rows of every clip's MFCC frames, at the model's settings.
FrameMatrix mfcc_rows(const std::vector<Audio>& clips, const MfccConfig& mc) {
  std::vector<std::vector<float>> m(clips.size());
  parallel_for(clips.size(), 0, [&](size_t i) { m[i] = compute_mfcc(clips[i], mc); });
  size_t n = 0;
  for (const auto& x : m) n += x.size() / size_t(mc.n_mfcc);
  FrameMatrix rows(Eigen::Index(n), mc.n_mfcc);
  Eigen::Index r = 0;
  for (const auto& x : m) {
    for (size_t k = 0; k < x.size(); ++k) rows(r + Eigen::Index(k / size_t(mc.n_mfcc)), Eigen::Index(k % size_t(mc.n_mfcc))) = x[k];
    r += Eigen::Index(x.size() / size_t(mc.n_mfcc));
  }
  return rows;
}

json mfcc_stats(const FrameMatrix& rows) {
  json mean = json::array(), sd = json::array();
  for (Eigen::Index c = 0; c < rows.cols(); ++c) {
    const double mu = rows.col(c).mean();
    mean.push_back(mu);
    sd.push_back(std::sqrt((rows.col(c).array() - mu).square().mean()));
  }
  return {{"mean", mean}, {"std", sd}};
}

std::vector<Audio> read_clips(const std::vector<std::string>& paths, std::vector<std::string>& names) {
  std::vector<Audio> out;
  for (const std::string& p : paths) {
    out.push_back(read_audio(p));
    if (out.back().Duration() < 3) fail(p, "shorter than 3 s: too short for the response measures");
    names.push_back(fs::path(p).stem().string());
  }
  return out;
}

std::vector<Audio> augmented(const std::vector<Audio>& clips, const std::function<MicAugment(size_t)>& draw,
                             uint64_t seed) {
  std::vector<Audio> out(clips.size());
  parallel_for(clips.size(), 0, [&](size_t i) {
    Audio a;
    a.sample_rate = 16000;
    a.samples = clips[i].sample_rate == 16000 ? clips[i].samples : resample(clips[i].samples, clips[i].sample_rate, 16000);
    a.samples = apply_mic_augment(a.samples, 16000, draw(i), mix_seed(seed, i), clips[(i + 1) % clips.size()].samples);
    out[i] = std::move(a);
  });
  return out;
}

// Clips (and their motions, when given) cut into whole pieces of `seconds`; the tail is dropped.
void cut_segments(double seconds, std::vector<Audio>& clips, std::vector<std::string>& names, std::vector<Motion>& truth) {
  std::vector<Audio> c;
  std::vector<std::string> n;
  std::vector<Motion> t;
  for (size_t i = 0; i < clips.size(); ++i) {
    const size_t len = size_t(seconds * clips[i].sample_rate);
    for (size_t k = 0; (k + 1) * len <= clips[i].samples.size(); ++k) {
      Audio a{clips[i].sample_rate, {clips[i].samples.begin() + long(k * len), clips[i].samples.begin() + long((k + 1) * len)}};
      if (!truth.empty()) {
        const Motion& m = truth[i];
        const int nf = int(seconds * m.FrameRate()), first = int(k) * nf, nc = m.skeleton.NumChannels();
        if (first + nf > m.num_frames) break;
        Motion piece = m;
        piece.num_frames = nf;
        piece.values.assign(m.values.begin() + long(first) * nc, m.values.begin() + long(first + nf) * nc);
        t.push_back(std::move(piece));
      }
      c.push_back(std::move(a));
      n.push_back(names[i] + "@" + std::to_string(k));
    }
  }
  if (c.size() < 2) fail("response", "--segment leaves fewer than two pieces");
  clips = std::move(c), names = std::move(n), truth = std::move(t);
}

void print_condition(const char* name, const json& j) {
  const json& m = j.at("mean");
  std::printf("%-22s height own %.2f / other %.2f   speed own %.2f / other %.2f   beats own %.3f / shuffled %.3f\n",
              name, m.at("height_own").get<double>(), m.at("height_mismatched").get<double>(),
              m.at("speed_own").get<double>(), m.at("speed_mismatched").get<double>(), m.at("beats_own").get<double>(),
              m.at("beats_shuffled").get<double>());
}

void run(const Args& a) {
  if (a.audio.size() < 2 && a.segment <= 0) fail("response", "needs at least two clips (--audio A.wav B.wav ...) for the mismatched pairs");
  if (!a.bvh.empty() && a.bvh.size() != a.audio.size()) fail("response", "--bvh needs one BVH per --audio clip");
  const Generator gen = Generator::Load(a.model);
  const MfccConfig mc = load_model(a.model).mfcc;
  std::vector<std::string> names;
  std::vector<Audio> clips = read_clips(a.audio, names);
  std::vector<Motion> truth;
  for (const std::string& p : a.bvh) truth.push_back(read_bvh(p));
  if (a.segment > 0) cut_segments(a.segment, clips, names, truth);
  const std::vector<Motion>* t = truth.empty() ? nullptr : &truth;
  json out = {{"model", a.model}, {"seed", a.seed}, {"motion", t ? "ground truth (--bvh)" : "model"}};
  out["clean"] = measure(&gen, mc, clips, names, t);
  print_condition("clean", out["clean"]);
  out["mic"] = measure(&gen, mc, augmented(clips, [&](size_t i) { return draw_mic_augment(mix_seed(a.seed, i)); }, a.seed), names, t);
  print_condition("mic (random effects)", out["mic"]);
  const auto noise10 = [](size_t i) {
    MicAugment m;
    m.noise = i % 2 ? NoiseKind::street : NoiseKind::babble;
    m.snr_db = 10;
    return m;
  };
  out["noise_10db"] = measure(&gen, mc, augmented(clips, noise10, a.seed), names, t);
  print_condition("noise at 10 dB SNR", out["noise_10db"]);
  const FrameMatrix real = mfcc_rows(clips, mc);
  out["mfcc_clips"] = mfcc_stats(real);
  if (!a.corpus.empty()) {
    std::vector<std::string> paths;
    for (const auto& e : fs::directory_iterator(a.corpus))
      if (e.path().extension() == ".wav") paths.push_back(e.path().string());
    std::sort(paths.begin(), paths.end());
    if (paths.empty()) fail(a.corpus, "no .wav files");
    std::vector<Audio> corpus;
    for (const auto& p : paths) corpus.push_back(read_audio(p));
    const FrameMatrix rows = mfcc_rows(corpus, mc);
    out["mfcc_corpus"] = mfcc_stats(rows);
    out["mfcc_frechet"] = frechet_distance(rows, real);
    std::printf("MFCC Fréchet distance, corpus %s vs the clips: %.1f (c0 std %.1f vs %.1f)\n", a.corpus.c_str(),
                out["mfcc_frechet"].get<double>(), out["mfcc_corpus"]["std"][0].get<double>(),
                out["mfcc_clips"]["std"][0].get<double>());
  }
  if (!a.json.empty()) {
    write_file_atomic(a.json, out.dump(2) + "\n");
    std::printf("wrote %s\n", a.json.c_str());
  }
}

cli::Register reg([](CLI::App& app) {
  auto a = std::make_shared<Args>();
  CLI::App* c = app.add_subcommand("response", "How a model's gestures respond to speech it never trained on (own vs other audio)");
  c->add_option("--model", a->model, "Model file (train's model.safetensors)")->required()->check(CLI::ExistingFile);
  c->add_option("--audio", a->audio, "Two or more speech clips (>= 3 s each)")->required()->check(CLI::ExistingFile);
  c->add_option("--bvh", a->bvh, "Measure these motions (one per clip, e.g. a corpus's ground truth) instead of the model's")
      ->check(CLI::ExistingFile);
  c->add_option("--corpus", a->corpus, "A training corpus's wav folder: compare its MFCC distribution with the clips'")
      ->check(CLI::ExistingDirectory);
  c->add_option("--segment", a->segment, "Cut each clip (and --bvh motion) into pieces of this many seconds (>= 3)")
      ->check(CLI::Range(3.0, 1e6));
  c->add_option("--seed", a->seed, "Seed of the test-time microphone effects")->capture_default_str();
  c->add_option("--json", a->json, "Write every number to this JSON file");
  c->callback([a] { run(*a); });
});

}  // namespace
