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
  c.take_minutes = 0.5;
  c.listening = 0;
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
  const FrameMatrix p0 = joint_positions(bvh), p1 = joint_positions(back);
  EXPECT_LT((p0 - p1).cwiseAbs().maxCoeff(), 1e-3);
}

TEST(SynthFingers, CurlAtBeatsOpenOnRaises) {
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
    double beat = 0, raise = 0, rest = 0;
    int nb = 0, nr = 0, nrest = 0;
    for (const SynthSyllable& s : t.script.syllables)
      if (s.stressed && s.loudness > 1.8) beat += span(s.vowel_onset + t.speaker.lag_dominant + 0.2), ++nb;
    for (const SynthUtterance& u : t.script.utterances) {
      raise += span(u.start + t.speaker.lag_dominant + 0.15), ++nr;
      rest += span(u.start - 0.1), ++nrest;
    }
    ASSERT_GT(nb, 5);
    ASSERT_GT(nr, 3);
    EXPECT_LT(beat / nb, raise / nr - 0.5) << "take " << i << ": fingers should curl at strokes and open on raises";
    EXPECT_LT(rest / nrest, raise / nr) << "take " << i << ": relaxed half-curl at rest";
    // The fingers move: not the skeleton's rest values.
    double travel = 0;
    for (int f = 1; f < m.num_frames; ++f) travel += (p.block<1, 3>(f, 3 * tip) - p.block<1, 3>(f - 1, 3 * tip)).norm();
    EXPECT_GT(travel, 100);
  }
}
