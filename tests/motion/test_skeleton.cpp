#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "motion/skeleton.hpp"
#include "transgesture/error.hpp"
#include "util/fileio.hpp"
#include "support/temp_dir.hpp"

using namespace transgesture;
using Eigen::Vector3d;
namespace fs = std::filesystem;

namespace {
const std::string kData = TG_TEST_DATA;
const std::string kGenea = std::string(TG_SOURCE_DIR) + "/src/motion/genea2022.bvh";  // the embedded skeleton

// Root: 6 channels (XYZ position, ZXY rotation); arm: 3 rotations in YXZ order; then an end
// site; a second child "tool" has 6 channels with its position channels first.
const char* kSkel =
    "HIERARCHY\nROOT hip\n{\n OFFSET 1 2 3\n"
    " CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n"
    " JOINT arm\n {\n  OFFSET 0 10 0\n  CHANNELS 3 Yrotation Xrotation Zrotation\n"
    "  End Site\n  {\n   OFFSET 0 5 0\n  }\n }\n"
    " JOINT tool\n {\n  OFFSET 0 10 0\n"
    "  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n }\n}\n"
    "MOTION\nFrames: 1\nFrame Time: 0.1\n";

Motion with_frame(const std::string& values) { return parse_bvh(std::string(kSkel) + values + "\n"); }

std::string error_of(const Skeleton& s, const std::string& spec) {
  try {
    resolve_joint_set(s, spec);
  } catch (const Error& e) {
    return e.what();
  }
  return "no error";
}

fs::path write_temp(const std::string& name, const std::string& text) {
  const fs::path root = transgesture::test::scratch_root("tg_skel");
  fs::create_directories(root);
  const fs::path p = root / name;
  write_file_atomic(p, text);
  return p;
}
}  // namespace

TEST(Skeleton, FkHandComputedRootRotation) {
  // Root at (100, 0, 0) (its position channels, not OFFSET + channels), rotated 90° about Z.
  // arm = root + Rz(90)·(0,10,0) = (90, 0, 0). arm rotates 90° about X, so its end site is
  // arm + Rz(90)·Rx(90)·(0,5,0) = arm + Rz(90)·(0,0,5) = (90, 0, 5).
  // tool's position channels (0, 20, 0) replace its OFFSET: root + Rz(90)·(0,20,0) = (80, 0, 0).
  const Motion m = with_frame("100 0 0 90 0 0  0 90 0  0 20 0 0 0 0");
  ForwardKinematics fk(m.skeleton);
  fk.compute(m.Frame(0));
  EXPECT_TRUE(fk.positions()[0].isApprox(Vector3d(100, 0, 0), 1e-12));
  EXPECT_LT((fk.positions()[1] - Vector3d(90, 0, 0)).norm(), 1e-12);
  EXPECT_LT((fk.positions()[2] - Vector3d(90, 0, 5)).norm(), 1e-12);
  EXPECT_LT((fk.positions()[3] - Vector3d(80, 0, 0)).norm(), 1e-12);
}

TEST(Skeleton, FkComposesChannelsIntrinsically) {
  // Root rotation channels Z X Y = (90, 90, 0): R = Rz(90)·Rx(90) takes +Y to +Z, so arm sits
  // at (0,0,10) from the root; an extrinsic reading (Rx·Rz) would put it at (-10,0,0).
  const Motion m = with_frame("0 0 0 90 90 0  0 0 0  0 10 0 0 0 0");
  const FrameMatrix p = joint_positions(m);
  ASSERT_EQ(p.rows(), 1);
  ASSERT_EQ(p.cols(), 12);
  EXPECT_LT((p.block<1, 3>(0, 3).transpose() - Vector3d(0, 0, 10)).norm(), 1e-12);
  // The arm's own channel order Y X Z: Y=90 then X=90. End site local (0,5,0):
  // Ry(90)·Rx(90)·(0,5,0) = Ry(90)·(0,0,5) = (5,0,0); then the root's rotation: Rz(90)·Rx(90)·(5,0,0) = (0,5,0).
  const Motion m2 = with_frame("0 0 0 90 90 0  90 90 0  0 10 0 0 0 0");
  const FrameMatrix p2 = joint_positions(m2);
  EXPECT_LT((p2.block<1, 3>(0, 6).transpose() - Vector3d(0, 5, 10)).norm(), 1e-12);
}

TEST(Skeleton, GeneaRestPoseIsSumOfOffsets) {
  const Motion g = read_bvh(kGenea);
  const FrameMatrix p = joint_positions(g);
  ASSERT_EQ(p.cols(), 3 * static_cast<long>(g.skeleton.joints.size()));
  for (size_t j = 0; j < g.skeleton.joints.size(); ++j) {
    const Joint& jt = g.skeleton.joints[j];
    const Vector3d off(jt.offset[0], jt.offset[1], jt.offset[2]);
    const Vector3d parent = jt.parent < 0 ? Vector3d::Zero() : Vector3d(p.block<1, 3>(0, 3 * jt.parent).transpose());
    EXPECT_LT((p.block<1, 3>(0, 3 * j).transpose() - (parent + off)).norm(), 1e-9) << jt.name;
  }
}

TEST(Skeleton, ChannelLayoutFindsColumns) {
  const Motion m = with_frame("0 0 0 0 0 0 0 0 0 0 0 0 0 0 0");
  const ChannelLayout arm = channel_layout(m.skeleton.joints[1]);
  EXPECT_EQ(arm.num_rot, 3);
  EXPECT_EQ(arm.rot_col, (std::array<int, 3>{6, 7, 8}));
  EXPECT_EQ(arm.order, (EulerOrder{1, 0, 2}));
  EXPECT_EQ(arm.pos_col, (std::array<int, 3>{-1, -1, -1}));
  const ChannelLayout tool = channel_layout(m.skeleton.joints[3]);
  EXPECT_EQ(tool.pos_col, (std::array<int, 3>{9, 10, 11}));
  EXPECT_EQ(tool.order, (EulerOrder{2, 0, 1}));
}

TEST(Skeleton, NamedJointSetsOnGenea) {
  const Skeleton s = read_bvh(kGenea).skeleton;
  const std::vector<int> ub = resolve_joint_set(s, "upper-body");
  const char* want[] = {"b_spine0", "b_spine1", "b_spine2", "b_spine3", "b_l_shoulder", "b_l_arm",
                        "b_l_arm_twist", "b_l_forearm", "b_l_wrist_twist", "b_l_wrist", "b_r_shoulder", "b_r_arm",
                        "b_r_arm_twist", "b_r_forearm", "b_r_wrist_twist", "b_r_wrist", "b_neck0", "b_head"};
  ASSERT_EQ(ub.size(), 18u);
  for (int k = 0; k < 18; ++k) EXPECT_EQ(s.joints[ub[k]].name, want[k]);
  EXPECT_EQ(resolve_joint_set(s, "upper-body-fingers").size(), 18u + 2 * 16);
  const std::vector<int> fb = resolve_joint_set(s, "full-body");
  ASSERT_EQ(fb.size(), 24u);
  EXPECT_EQ(s.joints[fb[0]].name, "body_world");
  const std::vector<int> all = resolve_joint_set(s, "all");
  EXPECT_EQ(all.size(), 83u);
  for (int i : all) EXPECT_FALSE(s.joints[i].end_site);
}

TEST(Skeleton, JointSetFromFile) {
  const Skeleton s = read_bvh(kGenea).skeleton;
  const fs::path ok = write_temp("ok.txt", "# my set\nb_head\r\n\n  b_l_wrist \n");
  const std::vector<int> idx = resolve_joint_set(s, ok.string());
  ASSERT_EQ(idx.size(), 2u);
  EXPECT_EQ(s.joints[idx[0]].name, "b_head");
  EXPECT_EQ(s.joints[idx[1]].name, "b_l_wrist");
  fs::remove(ok);
}

TEST(Skeleton, JointSetErrors) {
  const Skeleton s = read_bvh(kGenea).skeleton;
  // A typo: the message lists the nearest real names.
  const fs::path typo = write_temp("typo.txt", "b_head\nb_l_wirst\n");
  const std::string e = error_of(s, typo.string());
  EXPECT_NE(e.find("no joint named 'b_l_wirst'"), std::string::npos) << e;
  EXPECT_NE(e.find("b_l_wrist"), std::string::npos) << e;
  EXPECT_NE(e.find(typo.string()), std::string::npos) << e;
  // No substring matching.
  const fs::path sub = write_temp("sub.txt", "spine0\n");
  EXPECT_NE(error_of(s, sub.string()).find("no joint named 'spine0'"), std::string::npos);
  const fs::path dup = write_temp("dup.txt", "b_head\nb_head\n");
  EXPECT_NE(error_of(s, dup.string()).find("listed twice"), std::string::npos);
  const fs::path nub = write_temp("nub.txt", "b_head_null_Nub\n");
  EXPECT_NE(error_of(s, nub.string()).find("end site"), std::string::npos);
  const fs::path empty = write_temp("empty.txt", "# nothing\n");
  EXPECT_NE(error_of(s, empty.string()).find("empty"), std::string::npos);
  EXPECT_NE(error_of(s, "upper-bdy").find("neither a named set"), std::string::npos);
  // A GENEA skeleton with a required joint renamed: the message names it.
  Skeleton g = s;
  g.joints[g.Require("b_l_forearm")].name = "b_l_forarm";
  EXPECT_NE(error_of(g, "upper-body").find("no joint named 'b_l_forearm'"), std::string::npos) << error_of(g, "upper-body");
  for (const fs::path& p : {typo, sub, dup, nub, empty}) fs::remove(p);
}

TEST(Skeleton, EditDistance) {
  EXPECT_EQ(edit_distance("kitten", "sitting"), 3);
  EXPECT_EQ(edit_distance("", "abc"), 3);
  EXPECT_EQ(edit_distance("b_l_wrist", "b_l_wrist"), 0);
  EXPECT_EQ(edit_distance("b_l_wirst", "b_l_wrist"), 2);
}
