// Synthetic corpus: determinism, GENEA layout, parsable files, and motion that is a causal,
// asymmetric, plausible function of the speech. Positions come from a small FK written
// here (independent of the library's skeleton code).
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <numeric>
#include <set>
#include <string>

#include "data/synth.hpp"
#include "motion/genea.hpp"
#include "motion/skeleton.hpp"
#include "transgesture/error.hpp"
#include "util/fileio.hpp"
#include "support/temp_dir.hpp"

namespace fs = std::filesystem;
using namespace transgesture;

namespace {

using Vec = std::array<double, 3>;
using Mat = std::array<double, 9>;

Mat mul(const Mat& a, const Mat& b) {
  Mat c{};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      for (int k = 0; k < 3; ++k) c[3 * i + j] += a[3 * i + k] * b[3 * k + j];
  return c;
}
Vec rotate(const Mat& m, const Vec& v) {
  return {m[0] * v[0] + m[1] * v[1] + m[2] * v[2], m[3] * v[0] + m[4] * v[1] + m[5] * v[2],
          m[6] * v[0] + m[7] * v[1] + m[8] * v[2]};
}
Mat axis_rotation(Channel c, double deg) {
  const double a = deg * M_PI / 180, co = std::cos(a), s = std::sin(a);
  if (c == Channel::Xrotation) return {1, 0, 0, 0, co, -s, 0, s, co};
  if (c == Channel::Yrotation) return {co, 0, s, 0, 1, 0, -s, 0, co};
  return {co, -s, 0, s, co, 0, 0, 0, 1};
}

// World positions of every joint: rotations multiply in channel order, position channels
// replace the offset (the GENEA files store offsets in them).
std::vector<Vec> fk(const Skeleton& sk, const double* frame) {
  std::vector<Vec> pos(sk.joints.size());
  std::vector<Mat> rot(sk.joints.size());
  for (size_t j = 0; j < sk.joints.size(); ++j) {
    const Joint& jt = sk.joints[j];
    Vec t = jt.offset;
    Mat r{1, 0, 0, 0, 1, 0, 0, 0, 1};
    for (size_t c = 0; c < jt.channels.size(); ++c) {
      const double v = frame[jt.first_channel + c];
      if (is_rotation(jt.channels[c])) r = mul(r, axis_rotation(jt.channels[c], v));
      else t[static_cast<int>(jt.channels[c])] = v;
    }
    if (jt.parent < 0) {
      pos[j] = t;
      rot[j] = r;
    } else {
      const Vec d = rotate(rot[jt.parent], t);
      for (int i = 0; i < 3; ++i) pos[j][i] = pos[jt.parent][i] + d[i];
      rot[j] = mul(rot[jt.parent], r);
    }
  }
  return pos;
}

double dist(const Vec& a, const Vec& b) { return std::hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]); }

double correlation(const std::vector<double>& x, const std::vector<double>& y) {
  const double n = x.size();
  const double mx = std::accumulate(x.begin(), x.end(), 0.0) / n, my = std::accumulate(y.begin(), y.end(), 0.0) / n;
  double sxy = 0, sxx = 0, syy = 0;
  for (size_t i = 0; i < x.size(); ++i) {
    sxy += (x[i] - mx) * (y[i] - my);
    sxx += (x[i] - mx) * (x[i] - mx);
    syy += (y[i] - my) * (y[i] - my);
  }
  return sxy / std::sqrt(sxx * syy);
}

SynthConfig tiny_config() {
  SynthConfig c;
  c.trn_takes = 2;
  c.val_takes = 1;
  c.tst_takes = 1;
  c.take_minutes = 0.2;
  c.seed = 11;
  return c;
}

fs::path fresh_dir(const std::string& name) {
  fs::path d = transgesture::test::scratch_root("tg_test_synth") / name;
  fs::remove_all(d);
  fs::create_directories(d.parent_path());
  return d;
}

std::set<std::string> listing(const fs::path& dir) {
  std::set<std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    out.insert(fs::relative(e.path(), dir).generic_string() + (e.is_directory() ? "/" : ""));
  return out;
}

// Per-take analysis shared by the motion tests: a handful of one-minute takes, in memory.
struct Analysed {
  SynthTake take;
  std::vector<std::vector<Vec>> pos;  // [frame][joint]
};
const std::vector<Analysed>& corpus() {
  static const std::vector<Analysed> takes = [] {
    SynthConfig c;
    std::vector<Analysed> out;
    for (int i = 0; i < 4; ++i) {
      Analysed a{synth_take(c, i, synth_take_seed(c.seed, "trn", i)), {}};
      for (int f = 0; f < a.take.motion.num_frames; ++f) a.pos.push_back(fk(a.take.motion.skeleton, a.take.motion.Frame(f)));
      out.push_back(std::move(a));
    }
    return out;
  }();
  return takes;
}

}  // namespace

TEST(SynthConfig, DefaultsValidAndBadFieldsNamed) {
  EXPECT_NO_THROW(SynthConfig{}.Validate());
  auto expect_field = [](SynthConfig c, const std::string& field) {
    try {
      c.Validate();
      ADD_FAILURE() << "no error for " << field;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  };
  SynthConfig c;
  c.take_minutes = 0;
  expect_field(c, "take_minutes");
  c = {};
  c.trn_takes = -1;
  expect_field(c, "trn_takes");
  c = {};
  c.num_speakers = 0;
  expect_field(c, "num_speakers");
  c = {};
  c.fps = 0;
  expect_field(c, "fps");
  c = {};
  c.sample_rate = 8000;
  expect_field(c, "sample_rate");
}

TEST(SynthRng, UniformAndNormalHaveTheRightMoments) {
  SynthRng a(5), b(5);
  double sum = 0, sq = 0, usum = 0;
  const int n = 200000;
  for (int i = 0; i < n; ++i) {
    const double u = a.uniform();
    ASSERT_GE(u, 0.0);
    ASSERT_LT(u, 1.0);
    ASSERT_EQ(u, b.uniform());  // same seed, same stream
    usum += u;
    const double z = a.normal();
    b.normal();
    sum += z;
    sq += z * z;
  }
  EXPECT_NEAR(usum / n, 0.5, 0.005);
  EXPECT_NEAR(sum / n, 0.0, 0.01);
  EXPECT_NEAR(sq / n, 1.0, 0.02);
  EXPECT_NE(SynthRng(1).uniform(), SynthRng(2).uniform());
}

TEST(SynthCorpus, LayoutIsExactlyGenea) {
  const fs::path d = fresh_dir("layout");
  write_synth_corpus(d, tiny_config());
  const std::set<std::string> expected{
      "trn/", "trn/wav/", "trn/bvh/", "trn/tsv/", "val/", "val/wav/", "val/bvh/", "val/tsv/", "tst/", "tst/wav/",
      "tst/tsv/", "trn/wav/trn_2022_v1_000.wav", "trn/wav/trn_2022_v1_001.wav", "trn/bvh/trn_2022_v1_000.bvh",
      "trn/bvh/trn_2022_v1_001.bvh", "val/wav/val_2022_v1_000.wav", "val/bvh/val_2022_v1_000.bvh",
      "tst/wav/tst_2022_v1_000.wav", "trn/tsv/trn_2022_v1_000.tsv", "trn/tsv/trn_2022_v1_001.tsv",
      "val/tsv/val_2022_v1_000.tsv", "tst/tsv/tst_2022_v1_000.tsv", "trn_metadata.csv", "val_metadata.csv",
      "tst_metadata.csv"};
  EXPECT_EQ(listing(d), expected);
  const std::string meta = read_file(d / "trn_metadata.csv");
  EXPECT_EQ(meta.rfind("prefix,speaker_id,", 0), 0u);
  EXPECT_NE(meta.find("\ntrn_2022_v1_001,1,"), std::string::npos);
  fs::remove_all(d);
}

TEST(SynthCorpus, SameSeedSameBytesAnyThreadCount) {
  const fs::path a = fresh_dir("a"), b = fresh_dir("b"), c = fresh_dir("c");
  SynthConfig cfg = tiny_config();
  cfg.threads = 1;
  write_synth_corpus(a, cfg);
  cfg.threads = 3;
  write_synth_corpus(b, cfg);
  cfg.seed = 12;
  write_synth_corpus(c, cfg);
  size_t files = 0;
  for (const std::string& rel : listing(a)) {
    if (rel.back() == '/') continue;
    ++files;
    EXPECT_EQ(read_file(a / rel), read_file(b / rel)) << rel;
    if (rel.find("metadata") == std::string::npos) {
      EXPECT_NE(read_file(a / rel), read_file(c / rel)) << rel;
    }
  }
  EXPECT_EQ(files, 14u);  // wav, bvh and tsv of each take + 3 metadata files
  for (const auto& d : {a, b, c}) fs::remove_all(d);
}

TEST(SynthCorpus, FilesParseWithMatchingDurations) {
  const fs::path d = fresh_dir("parse");
  SynthConfig cfg = tiny_config();
  write_synth_corpus(d, cfg);
  const Motion& rest = genea2022_rest_motion();
  for (const char* split : {"trn", "val"}) {
    for (int i = 0; i < (std::string(split) == "trn" ? 2 : 1); ++i) {
      const std::string name = synth_take_name(split, i);
      const Audio audio = read_audio(d / split / "wav" / (name + ".wav"));
      const Motion m = read_bvh(d / split / "bvh" / (name + ".bvh"));
      EXPECT_EQ(audio.sample_rate, 44100);
      EXPECT_NEAR(m.frame_time, 1.0 / 30, 1e-9);
      EXPECT_EQ(m.num_frames, 360);  // 0.2 min at 30 fps
      EXPECT_NEAR(audio.Duration(), m.num_frames * m.frame_time, 1e-6);
      int animated = 0;
      ASSERT_EQ(m.skeleton.joints.size(), rest.skeleton.joints.size());
      for (const Joint& j : m.skeleton.joints) {
        if (j.end_site) continue;
        ++animated;
        EXPECT_EQ(j.channels.size(), 6u) << j.name;
      }
      EXPECT_EQ(animated, 83);
      // Legs and face keep their rest values in every frame (fingers move: test_synth_fingers).
      for (const char* name : {"b_l_leg", "b_r_foot", "b_jaw", "body_world"}) {
        const Joint& j = m.skeleton.joints[m.skeleton.Require(name)];
        for (int f = 0; f < m.num_frames; f += 37)
          for (size_t c = 0; c < 6; ++c)
            EXPECT_NEAR(m.Frame(f)[j.first_channel + c], rest.Frame(0)[j.first_channel + c], 1e-6) << name;
      }
    }
  }
  const Audio tst = read_audio(d / "tst/wav/tst_2022_v1_000.wav");
  EXPECT_NEAR(tst.Duration(), 12.0, 1e-6);
  fs::remove_all(d);
}

TEST(SynthSpeech, ScriptFollowsTheSpeechModel) {
  SynthConfig cfg;
  for (int i = 0; i < 4; ++i) {
    const SynthTake t = synth_take(cfg, i, synth_take_seed(cfg.seed, "trn", i));
    const auto& us = t.script.utterances;
    ASSERT_GE(us.size(), 6u);
    size_t syllables_in_utts = 0;
    for (size_t u = 0; u < us.size(); ++u) {
      EXPECT_GE(us[u].end - us[u].start, 0.5);
      EXPECT_LE(us[u].end - us[u].start, 6.0);
      if (u > 0) {
        const double pause = us[u].start - us[u - 1].end;
        bool listening = false;  // the 4-12 s listening stretches are listed in the script
        for (const auto& [a, b] : t.script.listening) listening |= std::abs(a - us[u - 1].end) < 1e-9;
        EXPECT_GE(pause, listening ? 4.0 - 1e-9 : 0.3 - 1e-9);
        EXPECT_LE(pause, listening ? 12.0 : 2.0);
      }
      for (const auto& s : t.script.syllables) syllables_in_utts += s.onset >= us[u].start && s.end <= us[u].end + 1e-9;
    }
    EXPECT_EQ(syllables_in_utts, t.script.syllables.size());
    double speech = 0;
    for (const auto& u : us) speech += u.end - u.start;
    const double rate = t.script.syllables.size() / speech;
    EXPECT_GE(rate, 3.0);
    EXPECT_LE(rate, 6.0);
    // Pauses are much quieter than syllable nuclei, and the signal never clips.
    const auto& x = t.audio.samples;
    auto rms = [&](double a, double b) {
      double s = 0;
      size_t n0 = a * 44100, n1 = b * 44100;
      for (size_t n = n0; n < n1; ++n) s += x[n] * x[n];
      return std::sqrt(s / (n1 - n0));
    };
    const double pause = rms(us[0].end + 0.1, us[1].start - 0.05);
    double vowel = 0;
    for (const auto& s : t.script.syllables) vowel += rms(s.vowel_onset + 0.03, s.end - 0.04) / t.script.syllables.size();
    EXPECT_GT(vowel / pause, 20.0);  // > 26 dB
    EXPECT_GT(pause, 0.0);           // a little background noise
    for (float v : x) ASSERT_LE(std::abs(v), 1.0f);
  }
}

TEST(SynthGesture, WristSpeedFollowsRecentAudioEnergy) {
  // Correlate each frame's wrist speed with the audio energy 0.13-0.27 s earlier (the
  // generator's causal lag; without a lag the correlation is lower, see docs/synth.md).
  std::vector<double> energy, energy_now, speed;
  for (const Analysed& a : corpus()) {
    const auto& sk = a.take.motion.skeleton;
    const int lw = sk.Require("b_l_wrist"), rw = sk.Require("b_r_wrist");
    const auto& x = a.take.audio.samples;
    const size_t hop = 44100 / 30;
    std::vector<double> frame_rms(a.pos.size());
    for (size_t f = 0; f < a.pos.size(); ++f) {
      double s = 0;
      for (size_t n = f * hop; n < (f + 1) * hop && n < x.size(); ++n) s += x[n] * x[n];
      frame_rms[f] = std::sqrt(s / hop);
    }
    for (size_t f = 10; f < a.pos.size(); ++f) {
      double e = 0;
      for (size_t k = f - 8; k <= f - 4; ++k) e += frame_rms[k] / 5;
      energy.push_back(e);
      energy_now.push_back(frame_rms[f]);
      speed.push_back(dist(a.pos[f][lw], a.pos[f - 1][lw]) + dist(a.pos[f][rw], a.pos[f - 1][rw]));
    }
  }
  const double r = correlation(energy, speed);
  const double r_now = correlation(energy_now, speed);
  RecordProperty("correlation_lagged", std::to_string(r));
  RecordProperty("correlation_now", std::to_string(r_now));
  EXPECT_GT(r, 0.25) << "correlation " << r;  // measured 0.44 (default seed, 4 one-minute takes)
  // Gestures follow the audio with a lag: the current frame's energy explains less.
  EXPECT_GT(r, r_now + 0.1) << r << " vs " << r_now;
}

TEST(SynthGesture, TestFkAgreesWithLibraryFk) {
  // The positions these tests reason about match the library's forward kinematics.
  const Analysed& a = corpus()[1];
  const FrameMatrix lib = joint_positions(a.take.motion);
  for (int f = 0; f < a.take.motion.num_frames; f += 97)
    for (size_t j = 0; j < a.pos[f].size(); ++j)
      for (int i = 0; i < 3; ++i) ASSERT_NEAR(lib(f, 3 * j + i), a.pos[f][j][i], 1e-9) << "frame " << f << " joint " << j;
}

TEST(SynthGesture, ArmsRestInPausesAndGestureInFrontWhileSpeaking) {
  for (const Analysed& a : corpus()) {
    const auto& sk = a.take.motion.skeleton;
    const int lw = sk.Require("b_l_wrist"), rw = sk.Require("b_r_wrist"), ls = sk.Require("b_l_arm"),
              rs = sk.Require("b_r_arm"), root = sk.Require("b_root"), lh = sk.Require("b_l_upleg");
    const auto& us = a.take.script.utterances;
    int pause_frames = 0, speech_frames = 0;
    double front = 0;
    for (size_t f = 0; f < a.pos.size(); ++f) {
      const double t = f / 30.0;
      const auto& p = a.pos[f];
      bool in_pause = t < us.front().start - 0.05, late_in_utt = false;
      for (size_t u = 0; u < us.size(); ++u) {
        const double next = u + 1 < us.size() ? us[u + 1].start : a.take.script.duration;
        in_pause |= t > us[u].end + 1.2 && t < next;
        late_in_utt |= t > us[u].start + 1.0 && t < us[u].end;
      }
      if (in_pause) {
        ++pause_frames;
        for (auto [w, s] : {std::pair{lw, ls}, std::pair{rw, rs}}) {
          EXPECT_LT(p[w][1], p[s][1] - 40) << "wrist not well below shoulder at t=" << t;
          EXPECT_NEAR(p[w][1], p[lh][1], 10) << "wrist not at hip height at t=" << t;
          const double side = std::abs(p[w][0] - p[root][0]);
          EXPECT_GT(side, 14) << t;  // beside the hips, not in front of the belly
          EXPECT_LT(side, 32) << t;  // not spread out like a T-pose
        }
      }
      if (late_in_utt) {
        ++speech_frames;
        front += std::max(p[lw][2] - p[ls][2], p[rw][2] - p[rs][2]);
      }
    }
    EXPECT_GT(pause_frames, 20);
    ASSERT_GT(speech_frames, 100);
    EXPECT_GT(front / speech_frames, 20) << "dominant hand should be well in front while speaking";
  }
}

TEST(SynthGesture, HeadNodsAfterPitchAccents) {
  for (const Analysed& a : corpus()) {
    const Motion& m = a.take.motion;
    const int hx = m.skeleton.joints[m.skeleton.Require("b_head")].first_channel + 4;  // Xrotation
    // Head pitch change from just before an accent's vowel to a quarter second after it,
    // for accents versus unstressed syllables.
    double accent_rise = 0, plain_rise = 0;
    int n_accent = 0, n_plain = 0;
    for (const SynthSyllable& s : a.take.script.syllables) {
      const int f0 = static_cast<int>(s.vowel_onset * 30), f1 = f0 + 10;
      if (f1 >= m.num_frames) continue;
      const double rise = m.Frame(f1)[hx] - m.Frame(f0)[hx];
      if (s.accent) accent_rise += rise, ++n_accent;
      if (!s.stressed) plain_rise += rise, ++n_plain;
    }
    ASSERT_GT(n_accent, 10);
    EXPECT_GT(accent_rise / n_accent, 2.0 + plain_rise / n_plain) << "degrees of forward head pitch";
  }
}

TEST(SynthCorpus, UnwritableOutputIsAnError) {
  const fs::path d = fresh_dir("blocked");
  write_file_atomic(d.string() + ".file", std::string("x"));
  try {
    write_synth_corpus(d.string() + ".file", tiny_config());
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(".file"), std::string::npos) << e.what();
  }
  fs::remove(d.string() + ".file");
}

TEST(SynthGesture, LeftAndRightDiffer) {
  for (const Analysed& a : corpus()) {
    const Motion& m = a.take.motion;
    const auto& sk = m.skeleton;
    const int lf = sk.joints[sk.Require("b_l_forearm")].first_channel + 5;  // Yrotation
    const int rf = sk.joints[sk.Require("b_r_forearm")].first_channel + 5;
    std::vector<double> l, r;
    double diff = 0;
    for (int f = 0; f < m.num_frames; ++f) {
      l.push_back(-m.Frame(f)[lf]);  // mirrored: same flexion has opposite sign
      r.push_back(m.Frame(f)[rf]);
      diff += std::abs(l.back() - r.back()) / m.num_frames;
    }
    EXPECT_GT(diff, 3.0) << "mean |left - right| elbow flexion, degrees";
    EXPECT_LT(correlation(l, r), 0.98);
  }
}

TEST(SynthGesture, SmoothAndWithinJointLimits) {
  for (const Analysed& a : corpus()) {
    const Motion& m = a.take.motion;
    const int nc = m.skeleton.NumChannels();
    for (const Joint& j : m.skeleton.joints) {
      for (size_t c = 0; c < j.channels.size(); ++c) {
        if (!is_rotation(j.channels[c])) continue;
        const bool arm = j.name.find("_arm") != std::string::npos || j.name.find("forearm") != std::string::npos;
        bool finger = false;
        for (const char* f : {"thumb", "index", "middle", "ring", "pinky"}) finger |= j.name.find(f) != std::string::npos;
        const double limit = arm ? 135 : finger ? 90 : 25;  // arm bones swing, fingers curl, the trunk and head only lean
        for (int f = 0; f < m.num_frames; ++f) {
          const double v = m.Frame(f)[j.first_channel + c];
          ASSERT_LE(std::abs(v), limit) << j.name << " " << channel_name(j.channels[c]) << " frame " << f;
          if (f > 0) {
            // No jumps: below 12 degrees per frame (360 deg/s: a brisk beat while the hand rises).
            ASSERT_LT(std::abs(v - m.values[(f - 1) * nc + j.first_channel + c]), 12.0) << j.name << " frame " << f;
          }
        }
      }
    }
    // Elbows only flex forwards (towards +Z), never hyperextend, and stay below 130 degrees.
    const auto& sk = m.skeleton;
    for (int f = 0; f < m.num_frames; ++f) {
      const double l = -m.Frame(f)[sk.joints[sk.Require("b_l_forearm")].first_channel + 5];
      const double r = m.Frame(f)[sk.joints[sk.Require("b_r_forearm")].first_channel + 5];
      ASSERT_GE(std::min(l, r), 5.0);
      ASSERT_LE(std::max(l, r), 130.0);
    }
  }
}

TEST(SynthGesture, DependsOnlyOnThePast) {
  // Cutting the script at T leaves every frame before T unchanged.
  const SynthTake& full = corpus()[0].take;
  const double cut = 20.0;
  SynthScript part = full.script;
  std::erase_if(part.syllables, [&](const SynthSyllable& s) { return s.onset >= cut; });
  std::erase_if(part.utterances, [&](const SynthUtterance& u) { return u.start >= cut; });
  for (auto& u : part.utterances) u.end = std::min(u.end, cut);
  for (auto& s : part.syllables) s.end = std::min(s.end, cut);
  SynthRng r1(99), r2(99);
  const Motion a = synth_gesture(full.script, full.speaker, full.motion.num_frames, 30, r1);
  const Motion b = synth_gesture(part, full.speaker, full.motion.num_frames, 30, r2);
  const int nc = a.skeleton.NumChannels();
  const int frames_before = static_cast<int>(cut * 30);
  for (int i = 0; i < frames_before * nc; ++i) ASSERT_EQ(a.values[i], b.values[i]) << "frame " << i / nc;
  bool later_differs = false;
  for (size_t i = frames_before * nc; i < a.values.size(); ++i) later_differs |= a.values[i] != b.values[i];
  EXPECT_TRUE(later_differs);
}

TEST(SynthCli, WritesCorpusAndRejectsBadArguments) {
  const fs::path d = fresh_dir("cli");
  const std::string cli = TG_CLI_PATH;
  const std::string ok = cli + " synth --out " + d.string() + " --trn 1 --val 1 --tst 1 --minutes 0.1 --quiet";
  ASSERT_EQ(std::system(ok.c_str()), 0);
  EXPECT_TRUE(fs::exists(d / "trn/wav/trn_2022_v1_000.wav"));
  EXPECT_TRUE(fs::exists(d / "val/bvh/val_2022_v1_000.bvh"));
  EXPECT_FALSE(fs::exists(d / "tst/bvh"));
  const fs::path err = d / "err.txt";
  const std::string bad = cli + " synth --out " + (d / "x").string() + " --minutes 0 2> " + err.string();
  EXPECT_NE(std::system(bad.c_str()), 0);
  EXPECT_NE(read_file(err).find("take_minutes"), std::string::npos);
  fs::remove_all(d);
}
