// Retargeting the synthetic GENEA motion onto other skeletons (synth --skeleton).
#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <string>

#include "data/synth.hpp"
#include "data/synth_skeleton.hpp"
#include "motion/genea.hpp"
#include "motion/joint_sets.hpp"
#include "motion/skeleton.hpp"
#include "transgesture/error.hpp"

using namespace transgesture;
using Eigen::Vector3d;

namespace {
const std::string kData = TG_TEST_DATA;

const Motion& source() {
  static const Motion m = [] {
    SynthConfig c;
    c.take_minutes = 0.5;  // long enough that both hands gesture (utterances may use one hand)
    return synth_take(c, 1, 99).motion;
  }();
  return m;
}

// World position of joint j in every frame.
std::vector<Vector3d> track(const Motion& m, int j) {
  std::vector<Vector3d> out;
  ForwardKinematics fk(m.skeleton);
  for (int f = 0; f < m.num_frames; ++f) {
    fk.compute(m.Frame(f));
    out.push_back(fk.positions()[j]);
  }
  return out;
}

double angle(const Vector3d& a, const Vector3d& b) { return std::atan2(a.cross(b).norm(), a.dot(b)); }

// Upper-arm and forearm directions per frame, as the retargeting aligns them: the upper arm
// towards the forearm (GENEA's arm twist joint sits on the arm joint), the forearm towards
// the next joint (GENEA: the wrist twist).
struct Limb {
  std::vector<Vector3d> upper, fore;
};
Limb limb(const Motion& m, const SideRoles& s) {
  const auto a = track(m, s.arm), at = track(m, s.forearm);
  const auto f = track(m, s.forearm), ft = track(m, s.forearm_twist >= 0 ? s.forearm_twist : s.hand);
  Limb l;
  for (size_t i = 0; i < a.size(); ++i) {
    l.upper.push_back(at[i] - a[i]);
    l.fore.push_back(ft[i] - f[i]);
  }
  return l;
}

// Elbow angle per frame: independent of the skeleton's facing, units and rest pose, so it
// must carry over exactly.
std::vector<double> elbow(const Motion& m, const SideRoles& s) {
  const Limb l = limb(m, s);
  std::vector<double> out;
  for (size_t i = 0; i < l.upper.size(); ++i) out.push_back(angle(l.upper[i], l.fore[i]));
  return out;
}

void expect_same_elbows(const Motion& out) {
  const SkeletonRoles rs = skeleton_roles(source().skeleton), rt = skeleton_roles(out.skeleton);
  for (int side = 0; side < 2; ++side) {
    const auto want = elbow(source(), rs.side[side]), got = elbow(out, rt.side[side]);
    ASSERT_EQ(want.size(), got.size());
    double lo = 1e9, hi = -1e9;
    for (size_t i = 0; i < want.size(); ++i) {
      EXPECT_NEAR(got[i], want[i], 1e-6) << "frame " << i;
      lo = std::min(lo, want[i]);
      hi = std::max(hi, want[i]);
    }
    EXPECT_GT(hi - lo, 0.2) << "the source elbow should move";
  }
}

void expect_skeleton_kept(const Motion& out, const Motion& target) {
  ASSERT_EQ(out.skeleton.joints.size(), target.skeleton.joints.size());
  for (size_t j = 0; j < out.skeleton.joints.size(); ++j) {
    EXPECT_EQ(out.skeleton.joints[j].name, target.skeleton.joints[j].name);
    EXPECT_EQ(out.skeleton.joints[j].channels, target.skeleton.joints[j].channels);
    EXPECT_EQ(out.skeleton.joints[j].offset, target.skeleton.joints[j].offset);
  }
  EXPECT_EQ(out.frame_time, target.frame_time);
  EXPECT_EQ(out.num_frames, source().num_frames);
}
}  // namespace

TEST(SynthSkeleton, GeneaOntoGeneaKeepsEveryWorldPosition) {
  const Motion& g = genea2022_rest_motion();
  const Motion out = Retargeter(source().skeleton, g).apply(source());
  // Every joint but the file root above the hips (body_world), which carries the hips' sway here.
  const FrameMatrix a = joint_positions(source()), b = joint_positions(out);
  EXPECT_LT((a - b).rightCols(a.cols() - 3).cwiseAbs().maxCoeff(), 1e-6);
  EXPECT_GT((a - b).leftCols(3).cwiseAbs().maxCoeff(), 0.1);
}

TEST(SynthSkeleton, MixamoZyxApose) {
  // Z Y X channels; arms 45 degrees down at zero rotation, so the rest-pose correction matters.
  const Motion target = read_bvh(kData + "/mixamo_zyx.bvh");
  const Motion out = Retargeter(source().skeleton, target).apply(source());
  expect_skeleton_kept(out, target);
  expect_same_elbows(out);
  // Both face +Z with Y up: upper-arm directions agree in world space too, although the rest
  // poses differ by 45 degrees.
  const SkeletonRoles rs = skeleton_roles(source().skeleton), rt = skeleton_roles(out.skeleton);
  for (int side = 0; side < 2; ++side) {
    const Limb ls = limb(source(), rs.side[side]), lt = limb(out, rt.side[side]);
    for (size_t i = 0; i < ls.upper.size(); ++i) {
      EXPECT_LT(angle(ls.upper[i], lt.upper[i]), 1e-6) << i;
      EXPECT_LT(angle(ls.fore[i], lt.fore[i]), 1e-6) << i;
    }
  }
  // The head turns as the source's does (nods): the same world rotation since frame 0.
  ForwardKinematics fs(source().skeleton), ft(out.skeleton);
  fs.compute(source().Frame(0));
  ft.compute(out.Frame(0));
  const Eigen::Matrix3d s0 = fs.rotations()[rs.head], t0 = ft.rotations()[rt.head];
  for (int f = 0; f < out.num_frames; f += 7) {
    fs.compute(source().Frame(f));
    ft.compute(out.Frame(f));
    EXPECT_LT(rotation_distance(fs.rotations()[rs.head] * s0.transpose(), ft.rotations()[rt.head] * t0.transpose()), 1e-6);
  }
  // The hips sway moves the target root, scaled to its height, from its file position.
  const auto hips = track(out, 0);
  EXPECT_NEAR(hips[0].y(), 95.0, 5.0);
}

TEST(SynthSkeleton, BiovisionZxyAndWalkXyz) {
  const Motion bio = read_bvh(kData + "/mocapbank_19joints_zxy.bvh");
  const Motion a = Retargeter(source().skeleton, bio).apply(source());
  expect_skeleton_kept(a, bio);
  expect_same_elbows(a);
  const Motion walk = read_bvh(kData + "/walk_120fps.bvh");  // no neck; X Y Z order
  const Motion b = Retargeter(source().skeleton, walk).apply(source());
  expect_skeleton_kept(b, walk);
  expect_same_elbows(b);
}

TEST(SynthSkeleton, UnknownTargetIsAnError) {
  Motion m = read_bvh(kData + "/mixamo_zyx.bvh");
  for (Joint& j : m.skeleton.joints)  // "leftarm": no family
    std::transform(j.name.begin(), j.name.end(), j.name.begin(), [](unsigned char c) { return std::tolower(c); });
  try {
    Retargeter r(source().skeleton, m);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("not a known skeleton family"), std::string::npos) << e.what();
  }
}
