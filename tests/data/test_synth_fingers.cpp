// Finger motion of the synthetic corpus: it survives BVH -> exp-map features -> BVH with the
// upper-body-fingers joint set, and it follows the gestures (curled at beat strokes, open on
// raises).
#include <gtest/gtest.h>

#include <cmath>

#include "data/synth.hpp"
#include "motion/motion_features.hpp"
#include "motion/skeleton.hpp"
#include "transgesture/bvh.hpp"

using namespace transgesture;

namespace {

SynthTake finger_take(int index) {
  SynthConfig c;
  c.take_minutes = 1.5;
  c.listening = 0.5;
  return synth_take(c, index, 4242 + index);
}

}  // namespace

TEST(SynthFingers, RoundTripBvhFeaturesBvh) {
  const SynthTake t = finger_take(0);
  // Through the text format first, as prepare reads it.
  const Motion bvh = parse_bvh(format_bvh(t.motion), "take.bvh");
  const Skeleton& sk = bvh.skeleton;
  const std::vector<int> joints = resolve_joint_set(sk, "upper-body-fingers");
  ASSERT_EQ(joints.size(), 50u);
  const FrameMatrix e = motion_expmaps(bvh, joints);
  ASSERT_EQ(e.cols(), 150);
  const Motion back = parse_bvh(format_bvh(motion_from_expmaps(sk, template_frame(bvh, TemplatePose::RestFrame), joints, e,
                                                               bvh.frame_time)), "back.bvh");
  ASSERT_EQ(back.num_frames, bvh.num_frames);
  // Every finger channel comes back (the angles are small: no Euler ambiguity), and so do
  // the fingertip positions.
  double worst_deg = 0;
  int finger_joints = 0;
  for (int j : joints) {
    const Joint& jt = sk.joints[j];
    if (jt.name.find("thumb") == std::string::npos && jt.name.find("index") == std::string::npos &&
        jt.name.find("pinky") == std::string::npos && jt.name.find("middle") == std::string::npos &&
        jt.name.find("ring") == std::string::npos)
      continue;
    ++finger_joints;
    for (int f = 0; f < bvh.num_frames; ++f)
      for (size_t c = 0; c < jt.channels.size(); ++c)
        if (is_rotation(jt.channels[c]))
          worst_deg = std::max(worst_deg, std::abs(back.Frame(f)[jt.first_channel + c] - bvh.Frame(f)[jt.first_channel + c]));
  }
  EXPECT_EQ(finger_joints, 32);
  EXPECT_LT(worst_deg, 1e-3);  // the BVH text keeps 6 decimals
  // Fingertips in their wrist's frame (the root's sway is not in the joint set).
  ForwardKinematics fa(sk), fb(back.skeleton);
  double worst_cm = 0;
  for (int f = 0; f < bvh.num_frames; f += 7) {
    fa.compute(bvh.Frame(f));
    fb.compute(back.Frame(f));
    for (const char* side : {"b_l_", "b_r_"}) {
      const int w = sk.Require(std::string(side) + "wrist");
      for (const char* tip : {"thumb3", "index3", "middle3", "ring3", "pinky3"}) {
        const int t = sk.Require(std::string(side) + tip);
        const Eigen::Vector3d a = fa.rotations()[w].transpose() * (fa.positions()[t] - fa.positions()[w]);
        const Eigen::Vector3d b = fb.rotations()[w].transpose() * (fb.positions()[t] - fb.positions()[w]);
        worst_cm = std::max(worst_cm, (a - b).norm());
      }
    }
  }
  EXPECT_LT(worst_cm, 1e-3);
}

TEST(SynthFingers, CurlAtBeatsOpenOnRaises) {
  double beat = 0, raise = 0, rest = 0;  // summed over 4 takes
  int nb = 0, nr = 0, nrest = 0;
  for (int i = 0; i < 4; ++i) {
    const SynthTake t = finger_take(i);
    const Motion& m = t.motion;
    const FrameMatrix p = joint_positions(m);
    const bool right = t.speaker.right_handed;
    const int wrist = m.skeleton.Require(right ? "b_r_wrist" : "b_l_wrist");
    const int tip = m.skeleton.Require(right ? "b_r_middle3" : "b_l_middle3");
    auto span = [&](double time) {  // wrist to middle-finger tip: shorter = more curled
      const int f = std::clamp(static_cast<int>(std::lround(time * 30)), 0, m.num_frames - 1);
      return (p.block<1, 3>(f, 3 * tip) - p.block<1, 3>(f, 3 * wrist)).norm();
    };
    for (const SynthSyllable& s : t.script.syllables)
      if (s.stressed && s.loudness > 1.8) beat += span(s.vowel_onset + t.speaker.lag_dominant + 0.3), ++nb;
    const auto& us = t.script.utterances;
    for (size_t u = 0; u < us.size(); ++u) {
      const double pause = u ? us[u].start - us[u - 1].end : us[u].start;
      if (pause < 1.5) continue;  // hands start from rest only after a long pause
      rest += span(us[u].start - 0.1), ++nrest;
      bool early_beat = false;  // a beat would curl the fingers while the hand rises
      for (const SynthSyllable& s : t.script.syllables) early_beat |= s.stressed && s.onset >= us[u].start && s.onset < us[u].start + 0.6;
      if (!early_beat) raise += span(us[u].start + t.speaker.lag_dominant + 0.45), ++nr;
    }
    // The fingers move: not the skeleton's rest values.
    double travel = 0;
    for (int f = 1; f < m.num_frames; ++f) travel += (p.block<1, 3>(f, 3 * tip) - p.block<1, 3>(f - 1, 3 * tip)).norm();
    EXPECT_GT(travel, 100) << "take " << i;
  }
  ASSERT_GT(nb, 20);
  ASSERT_GE(nr, 4);
  ASSERT_GT(nrest, 8);
  beat /= nb, raise /= nr, rest /= nrest;
  EXPECT_LT(beat, rest - 0.3) << "fingers curl at beat strokes";
  EXPECT_GT(raise, rest + 0.3) << "fingers open on raises";
}
