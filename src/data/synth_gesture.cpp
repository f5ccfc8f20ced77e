// Synthetic gestures driven causally by the speech script: per-arm "ready" activity from a
// critically damped second-order system following the utterances, beat bumps after stressed
// syllables, head nods after pitch accents, and an audio-independent slow body sway.
// Angles are written directly as GENEA Euler channels (Z X Y, degrees). docs/synth.md.
#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <string>

#include "data/synth.hpp"
#include "motion/genea.hpp"
#include "transgesture/error.hpp"

namespace transgesture {

namespace {

// A smooth bump (C1: zero slope at both ends) that starts at `start`.
struct Bump {
  double start, duration, amp;
};
double bump_value(const Bump& b, double t) {
  const double u = (t - b.start) / b.duration;
  if (u <= 0 || u >= 1) return 0;
  const double s = std::sin(std::numbers::pi * u);
  return b.amp * s * s;
}

// Sum of bumps at non-decreasing times t; bumps sorted by start.
class BumpTrack {
 public:
  explicit BumpTrack(std::vector<Bump> b) : bumps_(std::move(b)) {
    std::sort(bumps_.begin(), bumps_.end(), [](const Bump& x, const Bump& y) { return x.start < y.start; });
  }
  double at(double t) {
    while (first_ < bumps_.size() && bumps_[first_].start + bumps_[first_].duration <= t) ++first_;
    double v = 0;
    for (size_t i = first_; i < bumps_.size() && bumps_[i].start < t; ++i) v += bump_value(bumps_[i], t);
    return v;
  }

 private:
  std::vector<Bump> bumps_;
  size_t first_ = 0;
};

// x'' = w^2 (u - x) - 2 w x': follows a step without overshoot; x stays within the input's range.
// Rising (speech starts) is quicker than settling back to rest, as in real retractions.
struct CriticalDamper {
  double omega_up, omega_down, x = 0, v = 0;
  double step(double u, double dt) {
    constexpr int kSub = 8;
    const double h = dt / kSub;
    const double omega = u >= x ? omega_up : omega_down;
    for (int i = 0; i < kSub; ++i) {
      v += h * (omega * omega * (u - x) - 2 * omega * v);
      x += h * v;
    }
    return x;
  }
};

// A few slow sinusoids with random frequency and phase: smooth sway the audio cannot explain.
struct Sway {
  std::array<double, 3> freq{}, phase{}, amp{};
  Sway(SynthRng& rng, double amplitude) {
    for (int i = 0; i < 3; ++i) {
      freq[i] = rng.uniform(0.04, 0.3);
      phase[i] = rng.uniform(0, 2 * std::numbers::pi);
      amp[i] = amplitude * rng.uniform(0.25, 0.45);
    }
  }
  double at(double t) const {
    double v = 0;
    for (int i = 0; i < 3; ++i) v += amp[i] * std::sin(2 * std::numbers::pi * freq[i] * t + phase[i]);
    return v;
  }
};

// Soft limit: identity in the middle, saturating smoothly (tanh) within `knee` of each end.
double soft_limit(double x, double lo, double hi, double knee) {
  if (x > hi - knee) return hi - knee + knee * std::tanh((x - (hi - knee)) / knee);
  if (x < lo + knee) return lo + knee - knee * std::tanh(((lo + knee) - x) / knee);
  return x;
}

struct ArmDrive {
  BumpTrack beats;
  CriticalDamper ready;
  double ready_elbow;
  std::vector<double> ready_gain;  // per utterance (hand use)
};

std::vector<Bump> beat_bumps(const SynthScript& script, const SynthSpeaker& sp, bool dominant,
                             const std::vector<double>& utterance_gain, SynthRng& rng) {
  std::vector<Bump> out;
  const double gain = dominant ? sp.beat_gain_dominant : sp.beat_gain_other;
  const double lag = dominant ? sp.lag_dominant : sp.lag_other;
  size_t u = 0;
  for (const SynthSyllable& s : script.syllables) {
    while (u + 1 < script.utterances.size() && s.onset >= script.utterances[u + 1].start) ++u;
    const double use = utterance_gain.empty() ? 1.0 : utterance_gain[u];
    double amp = 0;
    if (s.stressed && (dominant || rng.chance(sp.other_hand_prob))) amp = gain * s.loudness / 1.85;
    else if (!s.stressed && dominant && rng.chance(0.5)) amp = 0.3 * gain * s.loudness;  // small beats
    if (amp <= 0) continue;
    const double jitter = rng.uniform(0.0, 0.04);
    out.push_back({s.vowel_onset + lag + jitter, sp.beat_duration * rng.uniform(0.85, 1.15),
                   use * amp * rng.uniform(0.85, 1.15)});
  }
  return out;
}

std::vector<Bump> nod_bumps(const SynthScript& script, const SynthSpeaker& sp, SynthRng& rng) {
  std::vector<Bump> out;
  for (const SynthSyllable& s : script.syllables)
    if (s.accent) out.push_back({s.vowel_onset + sp.lag_head, rng.uniform(0.3, 0.4), sp.nod_deg * s.loudness / 1.85});
  return out;
}

// The utterance's expressiveness while it is (causally known to be) running, else 0.
double speaking_input(const SynthScript& script, double t, double lag, size_t& u) {
  constexpr double kHold = 0.25;  // keep gesturing briefly after the voice stops
  while (u < script.utterances.size() && script.utterances[u].end + kHold <= t) ++u;
  if (u >= script.utterances.size() || script.utterances[u].start + lag > t) return 0;
  return script.utterances[u].gesture_scale;
}

// Which hands gesture in each utterance (asymmetry): both (50 %), only the dominant (35 %)
// or only the other hand (15 %); an idle hand is barely lifted and makes tiny beats.
struct HandUse {
  std::vector<double> ready_dom, ready_oth, beat_dom, beat_oth;  // per utterance
};
HandUse hand_use(const SynthScript& script, SynthRng& rng) {
  HandUse h;
  for (size_t u = 0; u < script.utterances.size(); ++u) {
    const double x = rng.uniform();
    const bool dom = x < 0.85, oth = x < 0.5 || x >= 0.85;
    h.ready_dom.push_back(dom ? 1.0 : 0.15);
    h.ready_oth.push_back(oth ? 1.0 : 0.15);
    h.beat_dom.push_back(dom ? 1.0 : 0.1);
    h.beat_oth.push_back(oth ? 1.0 : 0.1);
  }
  return h;
}

class Pose {
 public:
  Pose(const Skeleton& s, double* frame) : skel_(s), frame_(frame) {}
  void add(int joint, Channel c, double v) {
    const Joint& j = skel_.joints[joint];
    for (size_t i = 0; i < j.channels.size(); ++i)
      if (j.channels[i] == c) frame_[j.first_channel + i] += v;
  }

 private:
  const Skeleton& skel_;
  double* frame_;
};

// Finger curl in [0, 1]: relaxed half-curl at rest, curling at beat strokes, opening while
// the hand rises into the gesture space and a little while it is held there.
double finger_curl(double ready, double ready_speed, double beat) {
  const double raise = std::clamp(ready_speed / 1.5, 0.0, 1.0);
  return std::clamp(0.35 + 0.6 * std::clamp(beat, 0.0, 1.4) - 0.2 * ready - 0.5 * raise, 0.0, 1.0);
}

struct Finger {
  int joints[3];
  double scale;  // how far this finger curls relative to the middle finger
};

// Flexion of every finger segment (about the bone's Z axis: towards the palm, which faces
// down in the T-pose); the thumb bends less.
void pose_fingers(Pose& p, const std::vector<Finger>& fingers, double mirror, double curl) {
  constexpr double kSegmentDeg[3] = {40, 55, 35};
  for (const Finger& f : fingers)
    for (int k = 0; k < 3; ++k) p.add(f.joints[k], Channel::Zrotation, mirror * curl * f.scale * kSegmentDeg[k]);
}

std::vector<Finger> hand_fingers(const Skeleton& sk, const std::string& side) {
  std::vector<Finger> out;
  const std::pair<const char*, double> kFingers[] = {{"index", 0.8}, {"middle", 1.0}, {"ring", 1.1}, {"pinky", 1.2}};
  for (const auto& [name, scale] : kFingers) {
    Finger f{{0, 0, 0}, scale};
    for (int k = 0; k < 3; ++k) f.joints[k] = sk.Require(side + name + std::to_string(k + 1));
    out.push_back(f);
  }
  out.push_back({{sk.Require(side + "thumb1"), sk.Require(side + "thumb2"), sk.Require(side + "thumb3")}, 0.35});
  return out;
}

// Arm angles from the T-pose (arm along +-X); `mirror` = -1 for the left side.
void pose_arm(Pose& p, int arm, int forearm, double mirror, double ready, double beat, double ready_elbow) {
  beat = soft_limit(beat, -1, 1.4, 0.4);  // overlapping loud beats saturate
  const double hang = soft_limit(4 + 8 * ready + 3 * beat, 0, 45, 5);      // from vertical, outwards
  const double flex = soft_limit(5 + 20 * ready + 8 * beat, -10, 80, 8);  // forwards
  const double elbow = soft_limit(15 + (ready_elbow - 15) * ready + 20 * beat, 5, 130, 10);
  p.add(arm, Channel::Zrotation, mirror * (90 - hang));
  p.add(arm, Channel::Yrotation, mirror * flex);
  p.add(forearm, Channel::Yrotation, mirror * elbow);
}

}  // namespace

Motion synth_gesture(const SynthScript& script, const SynthSpeaker& sp, int num_frames, double fps,
                     SynthRng& rng) {
  if (num_frames < 1 || !(fps > 0)) fail("synth_gesture", "need num_frames >= 1 and fps > 0");
  Motion m = genea2022_rest_motion();
  const Skeleton& sk = m.skeleton;
  const int nc = sk.NumChannels();
  std::vector<double> rest(m.values.begin(), m.values.begin() + nc);
  m.frame_time = 1.0 / fps;
  m.num_frames = num_frames;
  m.values.resize(static_cast<size_t>(num_frames) * nc);

  // Independent streams per track, so a syllable's draws never depend on later syllables.
  const uint64_t base = static_cast<uint64_t>(rng.uniform() * 0x1.0p53);
  SynthRng dom_rng(mix_seed(base, 1)), oth_rng(mix_seed(base, 2)), nod_rng(mix_seed(base, 3)),
      sway_rng(mix_seed(base, 4));
  SynthRng use_rng(mix_seed(base, 5));
  const HandUse use = hand_use(script, use_rng);
  ArmDrive dom{BumpTrack(beat_bumps(script, sp, true, use.beat_dom, dom_rng)), {2 * std::numbers::pi * 0.9, 2 * std::numbers::pi * 0.45}, sp.ready_elbow_dominant, use.ready_dom};
  ArmDrive oth{BumpTrack(beat_bumps(script, sp, false, use.beat_oth, oth_rng)), {2 * std::numbers::pi * 0.7, 2 * std::numbers::pi * 0.4}, sp.ready_elbow_other, use.ready_oth};
  BumpTrack nods(nod_bumps(script, sp, nod_rng));
  CriticalDamper lean{2 * std::numbers::pi * 0.4, 2 * std::numbers::pi * 0.3};
  SynthRng& r = sway_rng;
  Sway root_yaw(r, 4), root_roll(r, 1.5), root_x(r, 1.5), root_z(r, 1.0), spine_pitch(r, 1.5), spine_roll(r, 1.0),
      chest_yaw(r, 2), neck_yaw(r, 3), head_pitch(r, 1.5), head_roll(r, 1);

  const int root = sk.Require("b_root"), spine1 = sk.Require("b_spine1"), spine3 = sk.Require("b_spine3");
  const int neck = sk.Require("b_neck0"), head = sk.Require("b_head");
  const int l_arm = sk.Require("b_l_arm"), l_fore = sk.Require("b_l_forearm");
  const int r_arm = sk.Require("b_r_arm"), r_fore = sk.Require("b_r_forearm");
  const std::vector<Finger> l_fingers = hand_fingers(sk, "b_l_"), r_fingers = hand_fingers(sk, "b_r_");
  CriticalDamper curl_l{2 * std::numbers::pi * 1.5, 2 * std::numbers::pi * 1.5, 0.35},
      curl_r{2 * std::numbers::pi * 1.5, 2 * std::numbers::pi * 1.5, 0.35};
  ArmDrive& left = sp.right_handed ? oth : dom;
  ArmDrive& right = sp.right_handed ? dom : oth;
  const double lag_left = sp.right_handed ? sp.lag_other : sp.lag_dominant;
  const double lag_right = sp.right_handed ? sp.lag_dominant : sp.lag_other;
  size_t ul = 0, ur = 0, uh = 0;
  for (int f = 0; f < num_frames; ++f) {
    const double t = f / fps;
    double* frame = m.Frame(f);
    std::copy(rest.begin(), rest.end(), frame);
    Pose p(sk, frame);
    const double in_l = speaking_input(script, t, lag_left, ul), in_r = speaking_input(script, t, lag_right, ur);
    const double ready_l = left.ready.step(in_l * (in_l > 0 ? left.ready_gain[ul] : 0), 1 / fps);
    const double ready_r = right.ready.step(in_r * (in_r > 0 ? right.ready_gain[ur] : 0), 1 / fps);
    const double speaking = lean.step(speaking_input(script, t, sp.lag_head, uh) > 0 ? 1.0 : 0.0, 1 / fps);
    const double beat_l = left.beats.at(t), beat_r = right.beats.at(t);
    pose_arm(p, l_arm, l_fore, -1, ready_l, beat_l, left.ready_elbow);
    pose_arm(p, r_arm, r_fore, +1, ready_r, beat_r, right.ready_elbow);
    // A quick follower keeps the curl smooth when the ready activity starts rising.
    pose_fingers(p, l_fingers, -1, curl_l.step(finger_curl(ready_l, left.ready.v, beat_l), 1 / fps));
    pose_fingers(p, r_fingers, +1, curl_r.step(finger_curl(ready_r, right.ready.v, beat_r), 1 / fps));
    const double nod = nods.at(t);
    p.add(root, Channel::Xposition, root_x.at(t));
    p.add(root, Channel::Zposition, root_z.at(t));
    p.add(root, Channel::Yrotation, root_yaw.at(t));
    p.add(root, Channel::Zrotation, root_roll.at(t));
    p.add(spine1, Channel::Xrotation, spine_pitch.at(t) + 2 * speaking);
    p.add(spine1, Channel::Zrotation, spine_roll.at(t));
    p.add(spine3, Channel::Yrotation, chest_yaw.at(t));
    p.add(neck, Channel::Xrotation, 0.4 * nod);
    p.add(neck, Channel::Yrotation, neck_yaw.at(t));
    p.add(head, Channel::Xrotation, nod + head_pitch.at(t) - 2 * speaking);
    p.add(head, Channel::Zrotation, head_roll.at(t));
  }
  return m;
}

}  // namespace transgesture
