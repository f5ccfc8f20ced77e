// Joint sets by skeleton family: GENEA 2022, Mixamo-style (BEAT, ZEGGS, "mixamorig:"),
// CMU-style and Biovision-style names; unknown skeletons; the third-party captures parse.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "motion/joint_sets.hpp"
#include "motion/skeleton.hpp"
#include "transgesture/error.hpp"

using namespace transgesture;

namespace {
const std::string kData = TG_TEST_DATA;

// A skeleton from "name<parent" pairs (parent by name, "" for the root), 3 rotations each.
Skeleton make(const std::vector<std::pair<std::string, std::string>>& joints, const std::string& prefix = "") {
  Skeleton s;
  int ch = 0;
  for (const auto& [name, parent] : joints) {
    Joint j;
    j.name = prefix + name;
    j.parent = parent.empty() ? -1 : s.Require(prefix + parent);
    j.offset = {1, 1, 0};
    j.channels = {Channel::Zrotation, Channel::Yrotation, Channel::Xrotation};
    j.first_channel = ch;
    ch += 3;
    s.joints.push_back(j);
  }
  return s;
}

std::vector<std::pair<std::string, std::string>> arm_chain(const std::string& side, const std::string& chest,
                                                           const std::vector<std::string>& names) {
  std::vector<std::pair<std::string, std::string>> out;
  std::string parent = chest;
  for (const std::string& n : names) {
    out.emplace_back(side + n, parent);
    parent = side + n;
  }
  return out;
}

// As in BEAT: Spine..Spine3, Neck, Neck1, Head, finger chains with metacarpals (HandIndex).
Skeleton beat_like(const std::string& prefix = "") {
  std::vector<std::pair<std::string, std::string>> j = {{"Hips", ""},   {"Spine", "Hips"},   {"Spine1", "Spine"},
                                                        {"Spine2", "Spine1"}, {"Spine3", "Spine2"}, {"Neck", "Spine3"},
                                                        {"Neck1", "Neck"},    {"Head", "Neck1"},   {"HeadEnd", "Head"}};
  for (const std::string side : {"Right", "Left"}) {
    for (auto& p : arm_chain(side, "Spine3", {"Shoulder", "Arm", "ForeArm", "Hand"})) j.push_back(p);
    for (const std::string f : {"Middle", "Ring", "Pinky", "Index", "Thumb"}) {
      std::string parent = side + "Hand";
      if (f != "Thumb" && f != "Middle") { j.emplace_back(side + "Hand" + f, parent); parent = side + "Hand" + f; }
      for (int k = 1; k <= 4; ++k) {
        j.emplace_back(side + "Hand" + f + std::to_string(k), parent);
        parent = side + "Hand" + f + std::to_string(k);
      }
    }
  }
  for (const std::string side : {"Right", "Left"})
    for (auto& p : arm_chain(side, "Hips", {"UpLeg", "Leg", "Foot", "ForeFoot", "ToeBase"})) j.push_back(p);
  return make(j, prefix);
}

std::vector<std::string> names(const Skeleton& s, const std::string& set) {
  std::vector<std::string> out;
  for (int i : resolve_joint_set(s, set)) out.push_back(s.joints[i].name);
  return out;
}

std::string error_of(const Skeleton& s, const std::string& set) {
  try {
    resolve_joint_set(s, set);
  } catch (const Error& e) {
    return e.what();
  }
  return "no error";
}
}  // namespace

TEST(JointSets, MixamoStyleAsInBeat) {
  const Skeleton s = beat_like();
  EXPECT_EQ(skeleton_roles(s).family, "Mixamo-style");
  const std::vector<std::string> want = {"Spine", "Spine1", "Spine2", "Spine3", "LeftShoulder", "LeftArm", "LeftForeArm",
                                         "LeftHand", "RightShoulder", "RightArm", "RightForeArm", "RightHand", "Neck",
                                         "Neck1", "Head"};
  EXPECT_EQ(names(s, "upper-body"), want);
  // Fingers: per hand thumb 1-3, then index, middle, ring, pinky with their metacarpals where
  // the skeleton has them (BEAT: HandIndex, HandRing, HandPinky); tips (4) are not rotated.
  const std::vector<std::string> f = names(s, "upper-body-fingers");
  ASSERT_EQ(f.size(), want.size() + 2 * (3 + 4 + 3 + 4 + 4));
  EXPECT_EQ(f[want.size()], "LeftHandThumb1");
  EXPECT_EQ(f[want.size() + 3], "LeftHandIndex");
  EXPECT_EQ(f[want.size() + 4], "LeftHandIndex1");
  EXPECT_EQ(f.back(), "RightHandPinky3");
  const std::vector<std::string> full = names(s, "full-body");
  EXPECT_EQ(std::vector<std::string>(full.begin(), full.begin() + 5),
            (std::vector<std::string>{"Hips", "LeftUpLeg", "LeftLeg", "RightUpLeg", "RightLeg"}));
  EXPECT_EQ(full.size(), want.size() + 5);
}

TEST(JointSets, MixamoPrefixAndFewerSpineJoints) {
  const Skeleton s = beat_like("mixamorig:");
  const SkeletonRoles r = skeleton_roles(s);
  EXPECT_EQ(r.prefix, "mixamorig:");
  EXPECT_EQ(names(s, "upper-body").front(), "mixamorig:Spine");
  EXPECT_EQ(names(s, "upper-body").back(), "mixamorig:Head");
  // The PyMO walk: Mixamo names, one spine joint, no neck, only a thumb per hand.
  const Skeleton w = read_bvh(kData + "/walk_120fps.bvh").skeleton;
  EXPECT_EQ(names(w, "upper-body"),
            (std::vector<std::string>{"Spine", "LeftShoulder", "LeftArm", "LeftForeArm", "LeftHand", "RightShoulder",
                                      "RightArm", "RightForeArm", "RightHand", "Head"}));
  const std::vector<std::string> f = names(w, "upper-body-fingers");
  EXPECT_EQ(std::vector<std::string>(f.end() - 2, f.end()), (std::vector<std::string>{"LeftHandThumb1", "RightHandThumb1"}));
}

TEST(JointSets, CmuStyle) {
  std::vector<std::pair<std::string, std::string>> j = {{"Hips", ""}, {"LowerBack", "Hips"}, {"Spine", "LowerBack"},
                                                        {"Spine1", "Spine"}, {"Neck", "Spine1"}, {"Neck1", "Neck"},
                                                        {"Head", "Neck1"}};
  for (const std::string side : {"Left", "Right"}) {
    for (auto& p : arm_chain(side, "Spine1", {"Shoulder", "Arm", "ForeArm", "Hand", "FingerBase"})) j.push_back(p);
    j.emplace_back(side + "HandIndex1", side + "FingerBase");
    j.emplace_back(side.substr(0, 1) + "Thumb", side + "Hand");
    j.emplace_back(side.substr(0, 1) + "HipJoint", "Hips");
    for (auto& p : arm_chain(side, side.substr(0, 1) + "HipJoint", {"UpLeg", "Leg", "Foot", "ToeBase"})) j.push_back(p);
  }
  const Skeleton s = make(j);
  EXPECT_EQ(skeleton_roles(s).family, "CMU-style");
  EXPECT_EQ(names(s, "upper-body"),
            (std::vector<std::string>{"LowerBack", "Spine", "Spine1", "LeftShoulder", "LeftArm", "LeftForeArm", "LeftHand",
                                      "RightShoulder", "RightArm", "RightForeArm", "RightHand", "Neck", "Neck1", "Head"}));
  const std::vector<std::string> f = names(s, "upper-body-fingers");
  EXPECT_EQ(std::vector<std::string>(f.end() - 6, f.end()),
            (std::vector<std::string>{"LThumb", "LeftFingerBase", "LeftHandIndex1", "RThumb", "RightFingerBase",
                                      "RightHandIndex1"}));
  EXPECT_EQ(names(s, "full-body").size(), 14u + 5);
}

TEST(JointSets, BiovisionStyleCaptureWithCrlfAndTabs) {
  // The MocapBank capture: CRLF line endings, a tab after "Frames:", Z X Y rotations.
  const Motion m = read_bvh(kData + "/mocapbank_19joints_zxy.bvh");
  EXPECT_EQ(m.num_frames, 455);
  EXPECT_NEAR(m.frame_time, 0.033333, 1e-12);
  int joints = 0;
  for (const Joint& j : m.skeleton.joints) joints += !j.end_site;
  EXPECT_EQ(joints, 19);
  EXPECT_EQ(channel_layout(m.skeleton.joints[1]).order, (EulerOrder{2, 0, 1}));
  EXPECT_EQ(skeleton_roles(m.skeleton).family, "Biovision-style");
  EXPECT_EQ(names(m.skeleton, "upper-body"),
            (std::vector<std::string>{"Chest", "Chest2", "LeftCollar", "LeftShoulder", "LeftElbow", "LeftWrist",
                                      "RightCollar", "RightShoulder", "RightElbow", "RightWrist", "Neck", "Head"}));
  EXPECT_EQ(names(m.skeleton, "full-body").size(), 12u + 5);
  const std::string e = error_of(m.skeleton, "upper-body-fingers");
  EXPECT_NE(e.find("no finger joints on the left hand"), std::string::npos) << e;
}

TEST(JointSets, GeneaOrderIsUnchanged) {
  const Skeleton s = read_bvh(std::string(TG_SOURCE_DIR) + "/src/motion/genea2022.bvh").skeleton;
  EXPECT_EQ(skeleton_roles(s).family, "GENEA 2022");
  for (const std::string set : {"upper-body", "upper-body-fingers", "full-body"})
    EXPECT_EQ(names(s, set), named_joint_set(set)) << set;
}

TEST(JointSets, UnknownSkeletonListsItsJointsAndPointsToAFile) {
  const Skeleton s = make({{"pelvis", ""}, {"torso", "pelvis"}, {"skull", "torso"}, {"l_upperarm", "torso"}});
  const std::string e = error_of(s, "upper-body");
  for (const char* want : {"joint set upper-body", "not a known skeleton family", "pelvis, torso, skull, l_upperarm",
                           "--joints FILE"})
    EXPECT_NE(e.find(want), std::string::npos) << want << " in: " << e;
  EXPECT_EQ(resolve_joint_set(s, "all").size(), 4u);  // "all" needs no family
  // A known family with a required joint missing names it.
  Skeleton m = beat_like();
  m.joints[m.Require("LeftForeArm")].name = "LeftForeArmX";
  EXPECT_NE(error_of(m, "upper-body").find("not a known skeleton family"), std::string::npos);
  Skeleton h = beat_like();
  h.joints[h.Require("Head")].name = "Skull";
  EXPECT_NE(error_of(h, "upper-body").find("no joint named 'Head'"), std::string::npos) << error_of(h, "upper-body");
}
